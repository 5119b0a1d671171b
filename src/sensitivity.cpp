#include "rotorsens/sensitivity.hpp"

#include "rotorsens/nearest_matching.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <utility>

#include <Eigen/SVD>

namespace rotorsens {

const char* methodName(SensitivityMethod method) {
  switch (method) {
    case SensitivityMethod::Adjoint: return "adjoint";
    case SensitivityMethod::ChainRule: return "chain_rule";
    case SensitivityMethod::FiniteDifference: return "finite_difference";
  }
  return "?";
}

bool parseMethod(const std::string& name, SensitivityMethod* method) {
  for (auto m : {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule,
                 SensitivityMethod::FiniteDifference})
    if (name == methodName(m)) {
      *method = m;
      return true;
    }
  return false;
}

namespace {

// The groups (two or more modes) that the links (a, b) join, each in increasing mode order.
std::vector<std::vector<int>> linkedGroups(int n, const std::vector<std::pair<int, int>>& links) {
  std::vector<int> group(n);
  for (int k = 0; k < n; ++k) group[k] = k;
  auto root = [&](int k) {
    while (group[k] != k) k = group[k] = group[group[k]];
    return k;
  };
  for (const auto& [a, b] : links) group[root(a)] = root(b);
  std::vector<std::vector<int>> groups;
  for (int r = 0; r < n; ++r) {
    std::vector<int> members;
    for (int k = 0; k < n; ++k)
      if (root(k) == r) members.push_back(k);
    if (members.size() > 1) groups.push_back(members);
  }
  return groups;
}

}  // namespace

// Whether modes a and b of a time-invariant system are eigenvectors of distinct eigenvalues of A
// (FloquetMode::system_eigenvalue), congruent modulo i·2π/T: one multiplier, but two modes of A,
// each with its own derivative w_kᵀ(∂A/∂p)s_k, which the cluster block has on its diagonal (its
// off-diagonal entries (1/T)∫e^{(λ_b−λ_a)ψ}dψ w_aᵀA′s_b vanish). A degenerate block would mix
// them: the multiblade hover rotor's −0.1976 ± 1.5i at ν_β = 1.87792 took each other's
// dλ/dγ by the adjoint (−0.0408 + 0.0062i for −0.0408 − 0.0062i at +1.5i) and dλ/dν_β by the
// chain rule (−0.0427 − 1.1956i for −0.0427 + 1.1956i).
bool distinctSystemEigenvalues(const FloquetAnalysis& analysis, int a, int b) {
  const Complex x = analysis.modes[a].system_eigenvalue, y = analysis.modes[b].system_eigenvalue;
  return std::isfinite(x.real()) && std::isfinite(y.real()) && std::abs(x - y) > 0.5 * kTwoPi / analysis.period;
}

std::vector<std::vector<int>> repeatedMultiplierClusters(const FloquetAnalysis& analysis) {
  // Degenerate perturbation theory is right only for a multiplier repeated to the integration's
  // accuracy: for two distinct roots the derivatives are the diagonal of the cluster block, not
  // its eigenvalues. `floquet.lock_tolerance` (up to 0.01) widens the locked pairs, whose
  // eigenvector derivatives are withheld; it must not widen this. With lock_tolerance 0.01 the
  // flapping blade's pair 0.017 apart (k_β = 0.202, μ = 0.3) got dλ/dμ = −0.12 (real, adjoint)
  // and +0.12 (chain rule) for the −0.49i both give as distinct roots.
  const double kRepeated = FloquetOptions().lock_tolerance;  // the default: round-off of Φ(T)
  std::vector<std::pair<int, int>> links;
  for (const auto& pair : analysis.locked_pairs)
    if (pair.distance <= kRepeated * (1.0 + std::abs(analysis.modes[pair.first].exponent)) &&
        !distinctSystemEigenvalues(analysis, pair.first, pair.second))
      links.emplace_back(pair.first, pair.second);
  return linkedGroups(static_cast<int>(analysis.modes.size()), links);
}

void applyDegenerateBlock(const std::vector<int>& cluster, const ComplexMatrix& block,
                          ComplexMatrix& d_exponent, int parameter) {
  const int m = static_cast<int>(cluster.size());
  auto undefined = [&] {
    for (int a = 0; a < m; ++a) d_exponent(cluster[a], parameter) = Complex(NAN, NAN);
  };
  // A block with non-finite entries has no eigenvalues, and Eigen's Schur iteration must not see
  // it: on NaN its deflation tests fail and it reads outside the matrix (valgrind), besides
  // leaving the eigenvalues uninitialised.
  if (!block.allFinite()) return undefined();
  const Eigen::ComplexEigenSolver<ComplexMatrix> solver(block, true);
  if (solver.info() != Eigen::Success) return undefined();  // uninitialised eigenvalues: no derivative
  const ComplexVector split = solver.eigenvalues();
  // Split root b leaves along Σ_a y_b(a) s_a (y_b: the block's unit eigenvector, in the cluster's
  // basis): it continues the mode it has most of, |y_b(a)|, the rule finite differences follow
  // with the perturbed eigenvectors (assignWithinClusters). Nearest the diagonal entry instead,
  // the free body's pitch-stiffness split went to body pitch here and to body roll in finite
  // differences, whose split roots both start at 0.
  const auto match = assignSplitRoots(solver.eigenvectors().cwiseAbs(), split);
  for (int a = 0; a < m; ++a) d_exponent(cluster[a], parameter) = split(match[a]);
}

std::vector<int> assignSplitRoots(const Matrix& share, const ComplexVector& split, double tie) {
  const int m = static_cast<int>(split.size());
  std::vector<int> rank(m);
  {
    std::vector<int> order(m);
    for (int j = 0; j < m; ++j) order[j] = j;
    const double scale = split.cwiseAbs().maxCoeff();
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      const Complex x = split(a), y = split(b);
      const double tol = tie * scale;  // the split values' own accuracy
      if (std::abs(std::abs(x.imag()) - std::abs(y.imag())) > tol) return std::abs(x.imag()) > std::abs(y.imag());
      if (std::abs(x.imag() - y.imag()) > tol) return x.imag() > y.imag();
      return x.real() > y.real() + tol;
    });
    for (int r = 0; r < m; ++r) rank[order[r]] = r;
  }
  constexpr double kShareResolution = 0.01;
  return matchNearest(m, [&](int i, int j) {
    return std::make_pair(-std::round(share(i, j) / kShareResolution), std::abs(rank[j] - i));
  });
}

std::string degenerateClusterNote(const std::vector<int>& cluster) {
  std::ostringstream note;
  note << "modes";
  for (int k : cluster) note << ' ' << k;
  note << " have a repeated multiplier: their derivatives are the eigenvalues of the perturbation "
          "restricted to that eigenspace (directional derivatives of the split roots)";
  return note.str();
}

std::vector<std::vector<int>> defectiveClusters(const FloquetAnalysis& analysis) {
  // Two modes whose unit eigenvectors span less than this are one defective root to the
  // integration's accuracy: a Jordan block perturbed by ε (Φ(T)'s error, ~rtol) splits into roots
  // and eigenvectors √ε apart, so below ~10√rtol the split is the integration's, not the model's
  // (the critically damped blade at γ = 17.6: roots 1.1e-6 apart, more than lock_tolerance, with
  // "derivatives" of 1.2e5 in place of ∞). Above it a near-coalescing pair keeps its large but
  // genuine derivatives.
  // Capped at 1e-2 (a multiplier condition number of about 100): at a loose tolerance (rtol 2e-3,
  // allowed) 10√rtol is 0.45, and the flapping blade's flap pair −0.375 ± 1.017i, 2.0 apart with
  // condition number 2.1, was called one defective root and written null by every method.
  const double rtol = std::max(analysis.integrator.relative_tolerance, 1e-16);
  const double independent = std::clamp(10 * std::sqrt(rtol), 1e-6, 1e-2);
  const int n = analysis.dimension;
  auto smallestSingularValue = [&](const std::vector<int>& modes) {
    ComplexMatrix unit(n, modes.size());
    for (size_t c = 0; c < modes.size(); ++c) unit.col(c) = analysis.eigenvectors.col(modes[c]).normalized();
    const Vector sigma = Eigen::JacobiSVD<ComplexMatrix>(unit).singularValues();
    return sigma(sigma.size() - 1);
  };
  // Of two unit vectors, the smallest singular value of [s_a s_b] in closed form (the Gram
  // matrix's eigenvalues are 1 ± |s_bᴴs_a|): √(1 − cos θ) = sin θ / √(1 + cos θ), with sin θ the
  // distance of s_a from s_b's line, accurate where they nearly coincide. (An SVD per pair was
  // most of the adjoint derivative's time on the 10-state hover rotor, called for every mark.)
  std::vector<ComplexVector> unit(n);
  for (int k = 0; k < n; ++k) unit[k] = analysis.eigenvectors.col(k).normalized();
  auto pairSingularValue = [&](int a, int b) {
    const Complex overlap = unit[b].dot(unit[a]);
    const double sine = (unit[a] - overlap * unit[b]).norm();
    return sine / std::sqrt(1.0 + std::min(1.0, std::abs(overlap)));
  };
  std::vector<std::pair<int, int>> links, near;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      if (pairSingularValue(a, b) < independent) links.emplace_back(a, b);
      const Complex lambda = analysis.modes[a].exponent;
      if (distanceModuloHarmonics(analysis.modes[b].exponent, lambda, analysis.period) <= independent * (1.0 + std::abs(lambda)))
        near.emplace_back(a, b);
    }
  // Roots that coincide to that accuracy and whose eigenvectors together span fewer dimensions
  // than there are of them, though no two coincide: the multiblade hover rotor at ν_β = 1 with
  // I_p = 2, I_q = 6 (roll_inertia, pitch_inertia) has four zero roots of which one pair's
  // eigenvectors coincide and the other's overlap 0.9997 (condition numbers 5.7e16): that pair got adjoint derivatives 0 and −1.5 where
  // the roots move at −2.5 and −1.5.
  for (const auto& group : linkedGroups(n, near))
    if (group.size() > 2 && smallestSingularValue(group) < independent)
      for (size_t c = 1; c < group.size(); ++c) links.emplace_back(group[0], group[c]);
  return linkedGroups(n, links);
}

void markDefectiveRoots(const FloquetAnalysis& analysis, ExponentSensitivity& sensitivity) {
  // The other modes' left eigenvectors, which S⁻¹ gives inaccurately when S holds a defective
  // cluster's coinciding columns, are the analytic methods' (adaptedLeftEigenvectors, D-10).
  const auto clusters = defectiveClusters(analysis);
  for (const auto& cluster : clusters) {
    std::ostringstream note;
    note << "modes";
    for (int k : cluster) {
      note << ' ' << k;
      sensitivity.d_exponent.row(k).setConstant(Complex(NAN, NAN));
      sensitivity.undefined_modes.push_back(k);
    }
    // Not every defective root is a branch point: the hover rotor's free-body zeros at ν_β = 1 move
    // linearly (the analytic methods show which in a Jordan basis, defective_root.hpp; finite
    // differences by D(h) against D(h/2)), and each method then writes them with its own note.
    note << " are a defective repeated root (their eigenvectors coincide: critically damped, at the "
            "edge of a frequency lock, or a free body without stiffness): at a square-root branch point "
            "dλ/dp does not exist; written null except for the parameters a further note names, for "
            "which the roots move linearly";
    // Degenerate perturbation theory does not apply to them: its note goes.
    auto& notes = sensitivity.notes;
    notes.erase(std::remove(notes.begin(), notes.end(), degenerateClusterNote(cluster)), notes.end());
    notes.push_back(note.str());
  }
}

void markUnavailableEigenvectors(const FloquetAnalysis& analysis, EigenvectorSensitivity& eigenvectors) {
  const int n = static_cast<int>(analysis.modes.size());
  eigenvectors.available.resize(n, true);
  eigenvectors.unavailable_reason.resize(n);
  auto mark = [&](int mode, const std::string& why) {
    if (!eigenvectors.available[mode]) return;  // the first reason stays
    eigenvectors.available[mode] = false;
    eigenvectors.unavailable_reason[mode] = why;
    for (auto& parameter : eigenvectors.dU)
      for (auto& sample : parameter)
        if (mode < sample.cols()) sample.col(mode).setConstant(Complex(NAN, NAN));
  };
  for (const auto& pair : analysis.locked_pairs) {
    const bool congruent_in_A = distinctSystemEigenvalues(analysis, pair.first, pair.second);
    if (congruent_in_A && eigenvectors.method == SensitivityMethod::Adjoint) continue;
    for (int mode : {pair.first, pair.second}) {
      const int other = mode == pair.first ? pair.second : pair.first;
      std::ostringstream why;
      if (congruent_in_A)
        why << "congruent modulo i with mode " << other << " (distinct eigenvalues of A, one multiplier): "
            << "a step splits the multiplier by O(h), and the eigenvectors either side are not accurate "
               "enough to difference (the adjoint gives them)";
      else
        why << (pair.harmonic == 0 ? "repeated root with mode " : "frequency-locked with mode ")
            << other << " (exponents differ by " << pair.harmonic << "i per rev, to "
            << pair.distance << "): Eq. 27a has no unique periodic solution";
      mark(mode, why.str());
    }
  }
  for (const auto& cluster : defectiveClusters(analysis))
    for (int mode : cluster)
      mark(mode, "a defective repeated root (its eigenvectors coincide with another mode's): no eigenvector derivative");
}

namespace {
// Per mode, whether it belongs to a defective cluster (markDefectiveRoots' to handle).
std::vector<bool> defectiveModes(const FloquetAnalysis& analysis) {
  std::vector<bool> defective(analysis.modes.size(), false);
  for (const auto& cluster : defectiveClusters(analysis))
    for (int k : cluster) defective[k] = true;
  return defective;
}
}  // namespace

// A defective cluster's modes have unbounded κ by nature (their eigenvectors coalesce); they are
// markDefectiveRoots' to mark, and the other modes' left vectors do not depend on how the pair's
// two are split within their span.
std::vector<int> illConditionedModes(const FloquetAnalysis& analysis) {
  const std::vector<bool> defective = defectiveModes(analysis);
  std::vector<int> modes;
  for (size_t k = 0; k < analysis.modes.size(); ++k)
    if (!defective[k] && !(analysis.modes[k].eigenvector_range <= kPeriodicConditionLimit))
      modes.push_back(static_cast<int>(k));
  return modes;
}

namespace {
std::string describeModes(const FloquetAnalysis& analysis, const std::vector<int>& modes) {
  std::ostringstream list;
  for (int k : modes) {
    const FloquetMode& mode = analysis.modes[k];
    list << (list.tellp() > 0 ? ", " : "") << "mode " << k << " (" << mode.label << ", λ = " << mode.exponent.real()
         << (mode.exponent.imag() < 0 ? " - " : " + ") << std::abs(mode.exponent.imag()) << "i) "
         << std::setprecision(2) << mode.eigenvector_range << std::setprecision(6);
  }
  return list.str();
}
}  // namespace

void requireWellConditionedModes(const FloquetAnalysis& analysis, const char* method) {
  const std::vector<int> ill = illConditionedModes(analysis);
  if (ill.empty()) return;
  const std::string modes = describeModes(analysis, ill);
  std::ostringstream message;
  message << method << " derivatives refused: the eigenvector range of " << modes
          << " exceeds " << kPeriodicConditionLimit
          << " (the product of its right and left eigenvectors' largest magnitudes over the period, over the largest at any one azimuth, docs/models.md N-8); the modal "
             "matrices every mode's derivative is built from cannot be formed that accurately, and the "
             "derivatives would be off by about 1e-13 of that number. Finite differences give the other "
             "modes' derivatives";
  throw IllConditionedModesError(message.str());
}

void noteEigenvectorRangeAccuracy(const FloquetAnalysis& analysis, std::vector<std::string>& notes) {
  const std::vector<bool> defective = defectiveModes(analysis);
  int worst = -1;
  for (size_t k = 0; k < analysis.modes.size(); ++k) {
    const double range = analysis.modes[k].eigenvector_range;
    if (defective[k] || !(range > kEigenvectorRangeNote) || !(range <= kPeriodicConditionLimit)) continue;
    if (worst < 0 || range > analysis.modes[worst].eigenvector_range) worst = static_cast<int>(k);
  }
  if (worst < 0) return;
  // Measured on the forward-flight blade as chord grows (R from 3e3 to 9.6e5): the adjoint's
  // largest departure from the chain rule was 1.3e-13 to 2.0e-12 of R, relative to each
  // parameter's largest derivative; the note states a bound above those.
  constexpr double kRelativeErrorPerRange = 5e-12;
  const FloquetMode& mode = analysis.modes[worst];
  std::ostringstream note;
  note << "mode " << worst << " (" << mode.label << ", λ = " << mode.exponent.real()
       << (mode.exponent.imag() < 0 ? " - " : " + ") << std::abs(mode.exponent.imag()) << "i) has eigenvector range "
       << std::setprecision(2) << mode.eigenvector_range
       << " (docs/models.md N-8): its round-off reaches the left vectors V = U⁻ᵀ of every mode, and the adjoint "
          "derivatives are accurate only to about "
       << std::setprecision(1) << std::scientific << kRelativeErrorPerRange * mode.eigenvector_range
       << " of each parameter's largest derivative (the chain rule does not lose this)";
  notes.push_back(note.str());
}

void markIllConditionedModes(const FloquetAnalysis& analysis, ExponentSensitivity& sensitivity) {
  const std::vector<int> modes = illConditionedModes(analysis);
  if (modes.empty()) return;
  const std::string list = describeModes(analysis, modes);
  for (int k : modes) {
    sensitivity.d_exponent.row(k).setConstant(Complex(NAN, NAN));
    sensitivity.undefined_modes.push_back(k);
  }
  sensitivity.notes.push_back("eigenvector range above " + std::to_string(static_cast<long>(kPeriodicConditionLimit)) +
                              " for " + list + " (docs/models.md N-8): that exponent is accurate only to about "
                              "1e-16 of the number, and its differences are written null");
}

}  // namespace rotorsens
