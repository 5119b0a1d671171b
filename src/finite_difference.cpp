#include "rotorsens/finite_difference.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <tuple>
#include <utility>

#include <Eigen/Eigenvalues>

#include "rotorsens/defective_root.hpp"
#include "rotorsens/nearest_matching.hpp"

namespace rotorsens {
namespace {

// Pairs each mode a of `cluster` with a distinct mode b, cheapest cost(a, b) first:
// `partner[a] = b` for the cluster's modes, the rest of `partner` untouched.
template <class Cost>
void pairWithinCluster(const std::vector<int>& cluster, Cost&& cost, std::vector<int>& partner) {
  const auto match = matchNearest(static_cast<int>(cluster.size()), [&](int i, int j) { return cost(cluster[i], cluster[j]); });
  for (size_t i = 0; i < cluster.size(); ++i) partner[cluster[i]] = cluster[match[i]];
}

const Complex kI(0.0, 1.0);

struct Perturbed {
  FloquetAnalysis analysis;
  std::vector<int> match;         // base mode k -> perturbed mode match[k]
  std::vector<Complex> exponent;  // the perturbed modes' exponents (unfolded: time-invariant)
  double definition = 0;          // the perturbed system's definitionAccuracy
};

// A time-invariant system's exponents are the eigenvalues of its A, which Φ(T) = e^{AT} folds
// modulo i (per rev). Two of them nearly congruent modulo i were matched across a step that
// moved them further apart than that: the multiblade hover rotor at ν_β = 1.878 has
// −0.1976 ± 1.50006i, 1.2e-4 apart modulo i, and dλ/dν_β came out 0.33i for 1.20i. Each mode's
// exponent is moved by the multiple of i that makes it an eigenvalue of A (within one analysis
// the multipliers resolve such pairs), and the modes are matched on those without folding.
// Eigenvalues equal modulo i (a repeated multiplier: the multiblade rotor's collective and cyclic
// roots at ν_β = 1, λ, λ ± i) are all as near modulo i: there the nearest without folding to the
// mode's own eigenvalue of A (FloquetMode::system_eigenvalue, from its eigenvector) decides, on
// either branch (on the principal one the conjugate pair −0.1976 ± 1.5i at ν_β = 1.87792 is
// −0.1976 ± 0.5i, as near +1.5i as −1.5i modulo i).
std::vector<Complex> unfoldedExponents(const PeriodicSystem& system, const FloquetAnalysis& analysis) {
  const int n = analysis.dimension;
  Matrix A(n, n);
  system.systemMatrix(0.0, A);
  const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(A, false).eigenvalues();
  const auto match = matchNearest(n, [&](int k, int j) {
    const Complex lambda = analysis.modes[k].exponent, own = analysis.modes[k].system_eigenvalue;
    const double tie = 1e-9 * std::max(1.0, std::abs(lambda));  // far below any split the steps make
    return std::make_pair(std::floor(distanceModuloHarmonics(eigenvalues(j), lambda, analysis.period) / tie),
                          std::abs(eigenvalues(j) - (std::isfinite(own.real()) ? own : lambda)));
  });
  std::vector<Complex> out(n);
  for (int k = 0; k < n; ++k) {
    int harmonic = 0;
    distanceModuloHarmonics(eigenvalues(match[k]), analysis.modes[k].exponent, analysis.period, &harmonic);
    out[k] = analysis.modes[k].exponent + kI * (harmonic * kTwoPi / analysis.period);
  }
  return out;
}

// Within a repeated multiplier's cluster the perturbed roots matched to it go each to the base
// mode it has most of, |w_a s'_b| / ‖W_c s'_b‖ (largest first): as the step shrinks s'_b tends to
// Σ_a y(a) s_a, y an eigenvector of the cluster's perturbation block, and applyDegenerateBlock
// assigns the block's eigenvalues by |y(a)|, so all three methods put a split root on one mode.
// By the exponents, which both start from the same root, the free body's pitch-stiffness split
// −3.9948 went to body roll here and to body pitch in the adjoint and the chain rule.
// Not for a cluster with a defective member (`semisimple` false), whose base eigenvectors
// coincide and tell nothing apart.
template <class Offset>
void assignWithinClusters(const std::vector<std::vector<int>>& cluster_of, const std::vector<bool>& semisimple,
                          const ComplexMatrix& overlap, Offset&& offset, std::vector<int>& match) {
  for (size_t a = 0; a < cluster_of.size(); ++a) {
    const std::vector<int>& cluster = cluster_of[a];
    if (cluster.size() < 2 || cluster.front() != static_cast<int>(a)) continue;  // each cluster once
    if (std::any_of(cluster.begin(), cluster.end(), [&](int k) { return !semisimple[k]; })) continue;
    const int m = static_cast<int>(cluster.size());
    std::vector<int> roots(m);
    for (int i = 0; i < m; ++i) roots[i] = match[cluster[i]];
    Matrix share(m, m);  // base mode cluster[i] in perturbed root roots[j]
    ComplexVector split(m);
    for (int j = 0; j < m; ++j) {
      double total = 0;
      for (int c : cluster) total += std::norm(overlap(c, roots[j]));
      for (int i = 0; i < m; ++i) share(i, j) = std::abs(overlap(cluster[i], roots[j])) / std::max(std::sqrt(total), 1e-300);
      split(j) = offset(cluster.front(), roots[j]);
    }
    const auto within = assignSplitRoots(share, split);
    for (int i = 0; i < m; ++i) match[cluster[i]] = roots[within[i]];
  }
}

// The weight of matching perturbed mode b to base mode a, q(a, b) = min(1, |w_a s'_b|): w_a row a
// of the base's S⁻¹ (w_a s_a = 1), s'_b the perturbed unit eigenvector of Φ(T). Near 1 for the
// root s_a continues to, O(step) for any other, however near its exponent. Capped at 1: a nearly
// defective root's w_a is huge and its q says nothing (the exponents decide). For a repeated
// multiplier, whose eigenvectors are any basis of its eigenspace, q is the norm of s'_b's
// components on the whole cluster (‖W_c s'_b‖): within the cluster the exponents decide, as
// before, and its sides are paired with each other afterwards (centralDifference).
//
// Matched by exponent alone, modulo i, the rotating hover rotor at ν_β = 1.878 swapped its cyclic
// roots −0.1976 ± 1.50006i (conjugate multipliers 1.2e-4 apart modulo i, moved 1e-4 through each
// other by the step; dλ/dν_β 0.33i for 1.20i). And by A's eigenvalues without folding, a step
// across ν_β = 1 (from 1.00001, h = 1e-4) swapped the body pair λ ≈ (−2.80 ± 0.77i)(ν_β − 1),
// which meets at 0 there: each root at ν_β − h is nearer its conjugate's base value than its own
// (dλ/dν_β −2.800 ± 0.078i for ± 0.768i). The distance is divided by q.
// `cluster_of[a]`: the base modes of a's repeated multiplier ({a} if none); `semisimple[a]`: a is
// not a member of a defective cluster.
// `offset(a, b)`: perturbed root b less base root a (modulo i, or unfolded).
template <class Offset>
std::vector<int> matchWeighted(const FloquetAnalysis& base, const ComplexMatrix& base_left,
                               const std::vector<std::vector<int>>& cluster_of, const std::vector<bool>& semisimple,
                               const FloquetAnalysis& other, Offset&& offset) {
  const ComplexMatrix overlap = base_left * other.eigenvectors;
  auto match = matchNearest(base.dimension, [&](int a, int b) {
    // A floor of round-off: roots that do not move (the free body's zeros) still rank by q.
    const double floor = 1e-14 * (1.0 + std::abs(base.modes[a].exponent));
    double component = 0;
    for (int c : cluster_of[a]) component += std::norm(overlap(c, b));
    const double q = std::min(1.0, std::sqrt(component));
    return (std::abs(offset(a, b)) + floor) / std::max(q, 1e-300);
  });
  assignWithinClusters(cluster_of, semisimple, overlap, offset, match);
  return match;
}

// `unfolded_base`: the base's unfolded exponents for a time-invariant system, else empty;
// `base_left`: S⁻¹ of the base; `cluster_of`, `semisimple`: as matchWeighted's.
Perturbed perturbedAnalysis(const PeriodicSystem& system, const std::string& name, double value,
                            const FloquetAnalysis& base, const std::vector<Complex>& unfolded_base,
                            const ComplexMatrix& base_left, const std::vector<std::vector<int>>& cluster_of,
                            const std::vector<bool>& semisimple, const FloquetOptions& options) {
  auto copy = system.clone();
  copy->setParameter(name, value);
  Perturbed out{analyzeFloquet(*copy, options), {}, {}, copy->definitionAccuracy()};
  if (unfolded_base.empty()) {
    out.match = matchWeighted(base, base_left, cluster_of, semisimple, out.analysis, [&](int a, int b) {
      int harmonic = 0;
      distanceModuloHarmonics(out.analysis.modes[b].exponent, base.modes[a].exponent, base.period, &harmonic);
      return out.analysis.modes[b].exponent - kI * (harmonic * kTwoPi / base.period) - base.modes[a].exponent;
    });
    for (const auto& mode : out.analysis.modes) out.exponent.push_back(mode.exponent);
  } else {
    out.exponent = unfoldedExponents(*copy, out.analysis);
    out.match = matchWeighted(base, base_left, cluster_of, semisimple, out.analysis, [&](int a, int b) { return out.exponent[b] - unfolded_base[a]; });
  }
  return out;
}

// Perturbed exponent of base mode k, moved to the base's branch. A time-invariant system's
// (`unfolded_base` not empty) is the base exponent plus the move of its eigenvalue of A, unfolded
// on both sides: folded modulo i onto the base exponent, a step that moved a root by more than
// half a harmonic was wrapped, silently (the multiblade hover rotor at γ = 50, ν_β = 10,
// I_p = 0.01, I_q = 100: dλ/dI_p = −2.0064 ∓ 6072.95i, whose root moves 0.61/rev over the central
// step h = 1e-4; both one-sided differences wrapped alike, and −2.0064 ± 3926.66i was written).
Complex exponentOnBaseBranch(const Perturbed& p, const FloquetAnalysis& base, const std::vector<Complex>& unfolded_base,
                             int k) {
  const Complex other = p.exponent[p.match[k]];
  if (!unfolded_base.empty()) return base.modes[k].exponent + (other - unfolded_base[k]);
  int harmonic = 0;
  distanceModuloHarmonics(other, base.modes[k].exponent, base.period, &harmonic);
  return other - kI * (harmonic * kTwoPi / base.period);
}

// Normalized u_k of the perturbed analysis on the base branch, sign aligned with the base.
std::vector<ComplexVector> eigenvectorOnBaseBranch(const Perturbed& p, const FloquetAnalysis& base,
                                                   const std::vector<Complex>& unfolded_base, int k) {
  const int N = static_cast<int>(base.azimuths.size());
  auto u = normalizedPeriodicEigenvector(p.analysis, p.match[k], exponentOnBaseBranch(p, base, unfolded_base, k), N, N,
                                         base.modes[k].normalization);
  double plus = 0, minus = 0;
  for (size_t j = 0; j < u.size(); ++j) {
    plus += (u[j] - base.U[j].col(k)).squaredNorm();
    minus += (u[j] + base.U[j].col(k)).squaredNorm();
  }
  if (minus < plus)
    for (auto& column : u) column = -column;
  return u;
}

}  // namespace

double finiteDifferenceStep(double value, double scale, const FiniteDifferenceOptions& fd,
                            const IntegratorOptions& integrator) {
  double delta = fd.relative_step;
  if (delta <= 0) {
    const double eps = std::max(integrator.relative_tolerance, 1e-15);
    delta = fd.scheme == FiniteDifferenceOptions::Scheme::Forward ? std::sqrt(eps) : std::cbrt(eps);
  }
  return delta * std::max(std::abs(value), scale);
}

ExponentSensitivity finiteDifferenceExponentSensitivity(const PeriodicSystem& system,
                                                        const FloquetAnalysis& base,
                                                        const ParameterSelection& parameters,
                                                        const FloquetOptions& options,
                                                        const FiniteDifferenceOptions& fd,
                                                        EigenvectorSensitivity* eigenvectors) {
  const auto start = std::chrono::steady_clock::now();
  const bool central = fd.scheme != FiniteDifferenceOptions::Scheme::Forward;
  const int n = base.dimension;
  const int N = static_cast<int>(base.azimuths.size());
  FloquetOptions perturbed_options = options;
  perturbed_options.modal_matrices = false;  // Φ history suffices; U is rebuilt on base branches
  perturbed_options.periodic_conditioning = false;  // the base analysis's decide (markIllConditionedModes)
  perturbed_options.branch = BranchRule::Principal;
  perturbed_options.azimuth_steps = eigenvectors ? N : 1;

  ExponentSensitivity out;
  out.method = SensitivityMethod::FiniteDifference;
  out.parameters = parameters.names;
  out.d_exponent.resize(n, parameters.size());
  if (eigenvectors) {
    eigenvectors->method = SensitivityMethod::FiniteDifference;
    eigenvectors->parameters = parameters.names;
    eigenvectors->dU.assign(parameters.size(), std::vector<ComplexMatrix>(N, ComplexMatrix(n, n)));
    eigenvectors->available.assign(n, true);
    eigenvectors->unavailable_reason.assign(n, "");
  }

  const auto clusters = repeatedMultiplierClusters(base);
  const std::vector<Complex> unfolded_base = system.isTimeInvariant() ? unfoldedExponents(system, base) : std::vector<Complex>{};
  const ComplexMatrix base_left = base.eigenvectors.inverse();
  std::vector<std::vector<int>> cluster_members(n);  // matchWeighted's cluster_of
  for (int k = 0; k < n; ++k) cluster_members[k] = {k};
  for (const auto& cluster : clusters)
    for (int k : cluster) cluster_members[k] = cluster;
  std::vector<bool> semisimple(n, true);
  for (const auto& cluster : defectiveClusters(base))
    for (int k : cluster) semisimple[k] = false;
  double exponent_size = 0;
  for (int k = 0; k < n; ++k) exponent_size = std::max(exponent_size, std::abs(base.modes[k].exponent));
  // The size a parameter's differences are judged against: its largest derivative, or, for a
  // parameter whose derivatives vanish (by symmetry), one that would move the exponents by 0.1%
  // over its magnitude.
  auto derivativeSize = [&](const ComplexVector& d, const std::string& name, double value) {
    return std::max({d.cwiseAbs().maxCoeff(), 1e-3 * exponent_size / std::max(std::abs(value), system.parameterScale(name)),
                     1e-300});
  };
  // Modes whose derivatives are written null anyway (markDefectiveRoots, markIllConditionedModes):
  // not checked for smoothness below.
  std::vector<bool> unchecked(n, false);
  for (const auto& cluster : defectiveClusters(base))
    for (int k : cluster) unchecked[k] = true;
  for (int k : illConditionedModes(base)) unchecked[k] = true;
  // Allowances for the absolute error of an exponent from the integration (a hundred times the
  // relative tolerance of Φ, relative to |λ| or 1 per rev: CVODES's global error is some multiple
  // of its local tolerance) and from the system's own definition (a trim's residual:
  // definitionAccuracy, ten times its max-norm): generous, so that only a disagreement far above
  // noise makes a mode rough.
  const double eps = std::max(options.integrator.relative_tolerance, 1e-15);
  auto exponentError = [&](int k, double definition) {
    return kFiniteDifferenceIntegrationNoise * eps * std::max(std::abs(base.modes[k].exponent), 1.0) +
           kFiniteDifferenceDefinitionNoise * definition;
  };
  const double base_definition = system.definitionAccuracy();
  double largest_exponent = 1.0;  // per rev, at least 1: what the integration's ε is relative to
  for (const auto& mode : base.modes) largest_exponent = std::max(largest_exponent, std::abs(mode.exponent));

  // One scheme's differences at step h: D, dU, and per mode how far the two one-sided differences
  // (f(p+h) − f(p))/h and (f(p) − f(p−h))/h disagree beyond what a smooth root gives
  // (`rough` > 1: not smooth within ±h), NaN for the forward scheme (no f(p−h) to compare).
  struct Level {
    ComplexVector d;
    std::vector<ComplexMatrix> dU;
    Eigen::VectorXd rough;    // the disagreement over its threshold, per mode
    Eigen::VectorXd spread;   // |D+ − D−|, per mode
    double step = 0;
  };
  // Central difference of every mode (and eigenvector) at step h: D(h), with the one-sided
  // differences' disagreement |D+ − D−| (= h|λ''| + O(h³) for a smooth root).
  auto centralDifference = [&](const std::string& name, double value, double h, ComplexVector* d_exponent,
                               std::vector<ComplexMatrix>* dU, Eigen::VectorXd* spread, Eigen::VectorXd* rough) {
    Perturbed plus = perturbedAnalysis(system, name, value + h, base, unfolded_base, base_left, cluster_members, semisimple, perturbed_options);
    out.rhs_evaluations += plus.analysis.diagnostics.rhs_evaluations;
    Perturbed minus;
    if (central) {
      minus = perturbedAnalysis(system, name, value - h, base, unfolded_base, base_left, cluster_members, semisimple, perturbed_options);
      out.rhs_evaluations += minus.analysis.diagnostics.rhs_evaluations;
    }
    const double span = central ? 2.0 * h : h;
    // Within a repeated-multiplier cluster every perturbed root is as near each base mode (modulo
    // i), so matching each side to the base alone paired one root at +h with another at −h: the
    // hover rotor's triple blade root at ν_β = 1 gave the mean of two split roots' derivatives,
    // 1.40 + 0.59i, for 0.07 + 1.03i and 2.73 + 0.15i. The sides are paired with each other.
    // The split roots of a semi-simple cluster leave along the same directions on both sides (to
    // first order the eigenvectors of the perturbation block, the same for ±h): paired by their
    // eigenvectors' overlap. By λ(p+h) − λ ≈ −(λ(p−h) − λ), as a defective cluster's still are,
    // a split even in the parameter (two oscillators locked modulo i, λ even in their coupling κ)
    // paired a root with the other's mirror: dλ/dκ ±2.1e-5i, O(h), for 0.
    std::vector<int> minus_of(n);
    for (int k = 0; k < n; ++k) minus_of[k] = k;
    if (central)
      for (const auto& cluster : clusters) {
        if (std::all_of(cluster.begin(), cluster.end(), [&](int k) { return semisimple[k]; })) {
          pairWithinCluster(cluster, [&](int a, int b) {
            return -std::abs(plus.analysis.eigenvectors.col(plus.match[a]).normalized().dot(
                minus.analysis.eigenvectors.col(minus.match[b]).normalized()));
          }, minus_of);
          continue;
        }
        pairWithinCluster(cluster, [&](int a, int b) {
          return std::abs(exponentOnBaseBranch(plus, base, unfolded_base, a) - base.modes[a].exponent +
                          exponentOnBaseBranch(minus, base, unfolded_base, b) - base.modes[b].exponent);
        }, minus_of);
      }
    // A semi-simple cluster's split roots go to its modes by assignSplitRoots (as the adjoint's and the
    // chain rule's block eigenvalues do: applyDegenerateBlock), its ties by the split values' order.
    // Those values are the differences, not the +h side's offsets (matchWeighted): an offset also
    // holds the curvature h·λ''/2, common to the split roots, which decides |Im| descending where the
    // derivatives tie. Two identical oscillators' coupling splits ±0.3866i at −0.13 + 1.2935i
    // (shares 1/√2 each) differ in |Im| of their offsets by 1.2e-9 at h = 1e-4, beyond the tie's
    // 1e-6 of the split; mode 0 took −0.3866i where the adjoint and the chain rule give +0.3866i.
    const ComplexMatrix overlap = clusters.empty() ? ComplexMatrix() : ComplexMatrix(base_left * plus.analysis.eigenvectors);
    for (const auto& cluster : clusters) {
      if (!std::all_of(cluster.begin(), cluster.end(), [&](int k) { return semisimple[k]; })) continue;
      const int m = static_cast<int>(cluster.size());
      Matrix share(m, m);  // base mode cluster[i] in the root now taken by cluster[j] (matchWeighted's)
      ComplexVector split(m);
      for (int j = 0; j < m; ++j) {
        const int k = cluster[j];
        double total = 0;
        for (int c : cluster) total += std::norm(overlap(c, plus.match[k]));
        for (int i = 0; i < m; ++i)
          share(i, j) = std::abs(overlap(cluster[i], plus.match[k])) / std::max(std::sqrt(total), 1e-300);
        const Complex up = exponentOnBaseBranch(plus, base, unfolded_base, k) - base.modes[k].exponent;
        const Complex down = central ? base.modes[minus_of[k]].exponent -
                                           exponentOnBaseBranch(minus, base, unfolded_base, minus_of[k])
                                     : Complex(0);
        split(j) = (up + down) / span;
      }
      const auto within = assignSplitRoots(share, split, central ? 1e-6 : 1e-3);
      std::vector<int> plus_match(m), minus_partner(m);
      for (int i = 0; i < m; ++i) {
        plus_match[i] = plus.match[cluster[within[i]]];
        minus_partner[i] = minus_of[cluster[within[i]]];
      }
      for (int i = 0; i < m; ++i) {
        plus.match[cluster[i]] = plus_match[i];
        minus_of[cluster[i]] = minus_partner[i];
      }
    }
    spread->setConstant(n, NAN);
    rough->setConstant(n, NAN);
    for (int k = 0; k < n; ++k) {
      const int j = minus_of[k];
      const Complex up = exponentOnBaseBranch(plus, base, unfolded_base, k) - base.modes[k].exponent;  // h·D+
      const Complex down = central ? base.modes[j].exponent - exponentOnBaseBranch(minus, base, unfolded_base, j) : Complex(0);  // h·D−
      (*d_exponent)(k) = central ? (up + down) / span : up / span;
      if (central) (*spread)(k) = std::abs(up - down) / h;
      if (dU) {
        const auto up_u = eigenvectorOnBaseBranch(plus, base, unfolded_base, k);
        std::vector<ComplexVector> down_u;
        if (central) down_u = eigenvectorOnBaseBranch(minus, base, unfolded_base, k);
        for (int s = 0; s < N; ++s)
          (*dU)[s].col(k) = (up_u[s] - (central ? down_u[s] : base.U[s].col(k))) / span;
      }
    }
    if (!central) return;
    // A smooth root's one-sided differences differ by h|λ''|: at the step rule's h = δ·max(|p|, s)
    // (δ = ∛ε, 1e-4 to 5e-3) a tenth of the parameter's derivatives would need a root that bends
    // on 1/(10δ) of the parameter's scale, i.e. a branch point within a few h, where the central
    // difference is off too ((h/d)²/8 at distance d). A step that crosses a point where the roots
    // are not smooth (a frequency lock, the hover rotor's ν_β = 1) makes them differ by the jump of
    // the derivative: dλ/dν_β at ν_β = 1.0001, h = 4.6e-4 was −25.2 for −11.2. Below: the
    // integration's and the definition's error of f(p+h) + f(p−h) − 2f(p), over h.
    const double definition = base_definition + plus.definition + minus.definition;
    const double size = derivativeSize(*d_exponent, name, value);
    for (int k = 0; k < n; ++k) {
      const double threshold = kFiniteDifferenceSmoothness * std::max(std::abs((*d_exponent)(k)), size) +
                               (4.0 * exponentError(k, 0.0) + kFiniteDifferenceDefinitionNoise * definition) / h;
      (*rough)(k) = (*spread)(k) / threshold;
    }
  };

  // The scheme's derivative at step h (central: D(h); Richardson: (4D(h/2) − D(h))/3; forward).
  auto schemeDifference = [&](int i, const std::string& name, double value, double h) {
    Level level;
    level.step = h;
    level.d.resize(n);
    if (eigenvectors) level.dU.assign(N, ComplexMatrix(n, n));
    centralDifference(name, value, h, &level.d, eigenvectors ? &level.dU : nullptr, &level.spread, &level.rough);
    if (fd.scheme == FiniteDifferenceOptions::Scheme::Richardson) {
      ComplexVector d_half(n);
      std::vector<ComplexMatrix> dU_half(N, ComplexMatrix(n, n));
      Eigen::VectorXd spread_half, rough_half;
      centralDifference(name, value, 0.5 * h, &d_half, eigenvectors ? &dU_half : nullptr, &spread_half, &rough_half);
      ComplexVector& d = level.d;
      // A cluster's split roots may reach its modes in another order at h/2: pair them with D(h)'s.
      for (const auto& cluster : clusters) {
        std::vector<int> half_of(n);
        for (int k = 0; k < n; ++k) half_of[k] = k;
        pairWithinCluster(cluster, [&](int a, int b) { return std::abs(d(a) - d_half(b)); }, half_of);
        const ComplexVector unordered = d_half;
        for (int a : cluster) d_half(a) = unordered(half_of[a]);
      }
      const double size = derivativeSize(d_half, name, value);
      const double truncation = (d_half - d).cwiseAbs().maxCoeff() / 3.0 / size;
      out.truncation_error = i == 0 ? truncation : std::max(out.truncation_error, truncation);
      d = (4.0 * d_half - d) / 3.0;
      if (eigenvectors)
        for (int j = 0; j < N; ++j) level.dU[j] = (4.0 * dU_half[j] - level.dU[j]) / 3.0;
      level.rough = level.rough.cwiseMax(rough_half);
    }
    return level;
  };

  auto describeMode = [&](int k) {
    std::ostringstream text;
    const Complex lambda = base.modes[k].exponent;
    text << "mode " << k << " (" << base.modes[k].label << ", λ = " << lambda.real() << (lambda.imag() < 0 ? " - " : " + ")
         << std::abs(lambda.imag()) << "i)";
    return text.str();
  };
  auto complexText = [](Complex z) {
    std::ostringstream text;
    text << std::setprecision(4) << z.real() << (z.imag() < 0 ? " - " : " + ") << std::abs(z.imag()) << "i";
    return text.str();
  };
  std::vector<bool> unresolved(n, false);
  // Another mode (not k's conjugate, nor in its repeated-multiplier cluster) nearer k, modulo i
  // (time-invariant: unfolded), than twice what the level's step moves either; −1 if none.
  std::vector<int> cluster_of(n, -1);
  for (size_t c = 0; c < clusters.size(); ++c)
    for (int k : clusters[c]) cluster_of[k] = static_cast<int>(c);
  auto separation = [&](int k, int j) {
    return unfolded_base.empty() ? distanceModuloHarmonics(base.modes[j].exponent, base.modes[k].exponent, base.period)
                                 : std::abs(unfolded_base[j] - unfolded_base[k]);
  };
  auto nearerThanTheStepMoves = [&](const Level& level, int k) {
    const Complex lambda = base.modes[k].exponent;
    for (int j = 0; j < n; ++j) {
      if (j == k || (cluster_of[k] >= 0 && cluster_of[j] == cluster_of[k])) continue;
      const Complex other = base.modes[j].exponent;
      if (std::abs(other - std::conj(lambda)) <= 1e-9 * std::max(1.0, std::abs(lambda))) continue;  // its conjugate
      const double distance = separation(k, j);
      const double motion = level.step * std::max(std::abs(level.d(k)), std::abs(level.d(j)));
      if (2.0 * motion > distance) return j;
    }
    return -1;
  };

  // A defective root (coinciding eigenvectors) is a square-root branch point unless the parameter's
  // perturbation leaves its Jordan structure's coupling at zero: then the roots move linearly,
  // like the free body's zero roots of the hover rotor at ν_β = 1 (two stay at 0, two leave at
  // dλ/dν_β = −2.80 ± 0.77i on both sides; exactly 0 for the other parameters). A central
  // difference of a √ root grows like h^(−1/2): D(h/2) = √2 D(h), where a linear root's agree.
  // Its differences are kept for the parameters where D(h) and D(h/2) agree, null elsewhere.
  const auto defective = defectiveClusters(base);
  std::vector<std::vector<bool>> moves_linearly(defective.size(), std::vector<bool>(parameters.size(), false));
  constexpr double kLinear = 1e-3;  // |D(h/2) − D(h)| relative: a √ root's differ by 0.41

  for (int i = 0; i < parameters.size(); ++i) {
    const std::string& name = parameters.names[i];
    const double value = system.parameter(name);
    const double h = finiteDifferenceStep(value, system.parameterScale(name), fd, options.integrator);
    Level level = schemeDifference(i, name, value, h);
    if (!defective.empty()) {
      const Level half = schemeDifference(i, name, value, 0.5 * h);
      const double size = derivativeSize(half.d, name, value);
      for (size_t c = 0; c < defective.size(); ++c) {
        std::vector<int> half_of(n);
        pairWithinCluster(defective[c], [&](int a, int b) { return std::abs(level.d(a) - half.d(b)); }, half_of);
        double worst = 0;
        for (int a : defective[c]) worst = std::max(worst, std::abs(level.d(a) - half.d(half_of[a])));
        moves_linearly[c][i] = worst <= kLinear * size;
      }
    }
    // Modes whose one-sided differences disagree, or that have another root (not their own
    // conjugate or cluster) nearer than twice what the step moves either (the matching to the base
    // is then a guess: the rotating hover rotor at ν_β = 1.0001 has two flap roots 7e-6 apart that
    // h·|dλ/dν_β| = 5e-4 moves past each other), are differenced again at h/8, with their cluster
    // (its roots are paired across the sides). That no longer crosses a point as near as h/8 to p;
    // where the sides still disagree there is no number to give. Two (Richardson: four) more
    // analyses of this parameter, none where every mode passes.
    std::vector<int> rough;
    std::vector<int> near_at_h(n, -1);
    for (int k = 0; k < n; ++k) {
      if (unchecked[k]) continue;
      near_at_h[k] = nearerThanTheStepMoves(level, k);
      if (level.rough(k) > 1.0 || near_at_h[k] >= 0) rough.push_back(k);
    }
    if (!rough.empty()) {
      std::vector<bool> retry(n, false);
      for (int k : rough) retry[k] = true;
      for (const auto& cluster : clusters)
        if (std::any_of(cluster.begin(), cluster.end(), [&](int k) { return retry[k]; }))
          for (int k : cluster) retry[k] = true;
      const Level fine = schemeDifference(i, name, value, h / 8.0);
      for (int k = 0; k < n; ++k) {
        if (!retry[k] || unchecked[k]) continue;
        const bool rough_at_h = level.rough(k) > 1.0;
        // A smooth root that bends sharply within ±h, not a lock or a crossing: its one-sided
        // differences disagree by h|λ''|, 8× less at h/8, where a jump of the derivative keeps
        // the disagreement. The blade at γ = 16.0001, k_β = 0, μ = 0 (dλ/dμ = 0 by symmetry,
        // λ'' ≈ 1e3) disagreed by 0.101 at h and 0.0126 at h/8, and was written null. Its central
        // differences at h and h/8 share the h² error term: extrapolated, (64 D(h/8) − D(h))/63.
        const bool bends = rough_at_h && std::abs(8.0 * fine.spread(k) / level.spread(k) - 1.0) <= kBendingShrink;
        const bool extrapolate = bends && fd.scheme == FiniteDifferenceOptions::Scheme::Central;
        const bool smooth = !(fine.rough(k) > 1.0) || bends;
        const int near_at_fine = nearerThanTheStepMoves(fine, k);
        const Complex central_at_h = level.d(k);  // the note quotes it; level.d(k) may take h/8's below
        if (smooth && near_at_fine < 0) {
          level.d(k) = extrapolate ? (64.0 * fine.d(k) - central_at_h) / 63.0 : fine.d(k);
          if (eigenvectors)
            for (int s = 0; s < N; ++s)
              level.dU[s].col(k) = extrapolate ? ComplexVector((64.0 * fine.dU[s].col(k) - level.dU[s].col(k)) / 63.0)
                                               : ComplexVector(fine.dU[s].col(k));
          if (!rough_at_h && near_at_h[k] < 0) continue;  // a member of a retried cluster: its pairing moved
        }
        std::ostringstream note;
        note << describeMode(k) << ", parameter " << name << ": " << std::setprecision(3);
        if (rough_at_h)
          note << "the one-sided differences at step h = " << h << " disagree by " << level.spread(k)
               << " (central difference " << complexText(central_at_h) << "): the root is not smooth within ±h (a "
               << "frequency lock, a branch point or a crossing of roots nearby); ";
        else
          note << "mode " << near_at_h[k] << " is " << std::setprecision(3)
               << separation(k, near_at_h[k]) << " away" << (unfolded_base.empty() ? " (modulo i)" : "") << ", within twice what the step h = " << h << " moves them; ";
        if (!smooth) {
          note << "at h/8 the one-sided differences disagree (by " << std::setprecision(3) << fine.spread(k)
               << "): no finite difference resolves dλ/dp here, written null";
          level.d(k) = Complex(NAN, NAN);
          unresolved[k] = true;
          if (eigenvectors)
            for (int s = 0; s < N; ++s) level.dU[s].col(k).setConstant(Complex(NAN, NAN));
        } else if (near_at_fine >= 0) {
          note << "at h/8 mode " << near_at_fine << " is still that near: the differences, " << complexText(fine.d(k))
               << " (at h/8, reported), may belong to the other root (compare the adjoint)";
          level.d(k) = fine.d(k);
          if (eigenvectors)
            for (int s = 0; s < N; ++s) level.dU[s].col(k) = fine.dU[s].col(k);
        } else if (bends) {
          note << "at h/8 they disagree 8 times less (by " << std::setprecision(3) << fine.spread(k)
               << "): the root is smooth and bends within ±h, and "
               << (extrapolate ? "the central differences at h and h/8, extrapolated (Richardson), give "
                               : "its difference at h/8 is ")
               << complexText(level.d(k)) << " (reported)";
        } else {
          note << "at h/8 that is resolved, and its central difference there, " << complexText(fine.d(k)) << ", is reported";
        }
        out.notes.push_back(note.str());
      }
    }
    // The forward scheme differences against the base itself: a base system defined only to a
    // trim's residual r (its tolerance, up to 1e-3) is off by about r/h in every derivative,
    // where the perturbed trims are converged tighter (TrimmedBladeSystem::setParameter).
    if (!central && base_definition > 0) {
      const double size = derivativeSize(level.d, name, value);
      const double error = kFiniteDifferenceDefinitionNoise * base_definition / h;
      if (error > 1e-3 * size) {
        std::ostringstream note;
        note << "parameter " << name << ": forward differences against a base trimmed to a residual of "
             << std::setprecision(3) << base_definition << " are uncertain by about " << error << " at h = " << h
             << " (" << 100.0 * error / size << "% of its largest derivative): use the central scheme, or a tighter "
             << "trim.tolerance";
        out.notes.push_back(note.str());
      }
    }
    // A step the integration does not resolve: each analysis's exponents carry an error of about
    // ε·max(|λ|, 1) (ε its relative tolerance), which the difference divides by h. The default
    // steps (∛ε, √ε forward) keep it far below the derivatives; a user's relative_step of 1e-13
    // at ε = 1e-12 made them 3% (central) to 14× (Richardson) off, without a word.
    {
      const double size = derivativeSize(level.d, name, value);
      const double error = eps * largest_exponent / h;
      if (error > 1e-3 * size) {
        std::ostringstream note;
        note << "parameter " << name << ": the step h = " << std::setprecision(3) << h
             << " is too small for the integration (relative tolerance " << eps << ", exponents up to " << largest_exponent
             << "): its error over h may reach about " << error << " (" << 100.0 * error / size
             << "% of the largest derivative); a larger finite_difference.relative_step (0: the default, "
             << (central ? "the cube root" : "the square root") << " of the relative tolerance) avoids it";
        out.notes.push_back(note.str());
      }
    }
    out.d_exponent.col(i) = level.d;
    if (eigenvectors) eigenvectors->dU[i] = std::move(level.dU);
  }
  for (int k = 0; k < n; ++k)
    if (unresolved[k]) out.undefined_modes.push_back(k);
  const ComplexMatrix differences = out.d_exponent;
  markDefectiveRoots(base, out);
  for (size_t c = 0; c < defective.size(); ++c) {
    bool any = false, all = true;
    for (int i = 0; i < parameters.size(); ++i) {
      if (!moves_linearly[c][i]) {
        all = false;
        continue;
      }
      any = true;
      for (int k : defective[c]) out.d_exponent(k, i) = differences(k, i);
    }
    if (!any) continue;
    std::ostringstream modes, moving;
    for (int k : defective[c]) modes << ' ' << k;
    for (int i = 0; i < parameters.size(); ++i)
      if (moves_linearly[c][i]) moving << (moving.tellp() > 0 ? ", " : "") << parameters.names[i];
    auto& undefined = out.undefined_modes;
    if (all)
      for (int k : defective[c]) undefined.erase(std::remove(undefined.begin(), undefined.end(), k), undefined.end());
    const std::string prefix = "modes" + modes.str() + " are a defective repeated root";
    for (auto& note : out.notes)
      if (note.rfind(prefix, 0) == 0)
        note = prefix + " (their eigenvectors coincide), but their roots move linearly with " + moving.str() +
               " (central differences at h and h/2 agree): those derivatives exist and are written" +
               (all ? "" : "; for the others they do not (a square-root branch point, or roots the integration does not resolve) and are null");
  }
  // The analytic methods write a defective group's rates in one canonical order
  // (orderDefectiveRates); these differences paired the perturbed roots with the base modes by
  // eigenvectors that coincide, which puts them on arbitrary members of the group. Not where the
  // group's roots are distinct (docs/models.md D-11): each difference is then its own root's, and
  // the canonical order gave the hover rotor's leaving roots at ν_β = 1 − 1e-6 their conjugates'
  // rates (−2.8 + 0.768i on the root at +0.768e-6i, whose rate is −2.8 − 0.768i).
  for (const auto& group : defectiveMultiplierGroups(base)) {
    if (closeDistinctRoots(base, group).distinct) continue;
    for (int i = 0; i < parameters.size(); ++i) {
      std::vector<Complex> rates;
      for (int k : group) rates.push_back(out.d_exponent(k, i));
      if (!std::all_of(rates.begin(), rates.end(), [](const Complex& z) { return std::isfinite(z.real()); })) continue;
      orderDefectiveRates(rates);
      for (size_t a = 0; a < group.size(); ++a) out.d_exponent(group[a], i) = rates[a];
    }
  }
  markIllConditionedModes(base, out);
  if (eigenvectors) {
    // A repeated root's eigenvectors on either side are whichever basis of its eigenspace the
    // perturbed eigensolver returned: their difference over 2h was written as a derivative (the
    // rotating hover rotor at ν_β = 1: |dU/dν_β| 3e8), where the adjoint says unavailable.
    markUnavailableEigenvectors(base, *eigenvectors);
    // An ill-conditioned mode's eigenvectors are as inaccurate as its exponent (N-8); a mode whose
    // exponent no difference resolved (its one-sided differences disagree at h and at h/8: a lock,
    // a branch point or a crossing within ±h) has eigenvectors differenced across the same point.
    // Each is named by its own reason: the flapping blade 2e-5 from its 1/rev lock (eigenvector
    // range 1.3) was said to have a range above the limit.
    const std::vector<int> ill = illConditionedModes(base);
    for (int k : out.undefined_modes)
      if (eigenvectors->available[k]) {
        eigenvectors->available[k] = false;
        const bool ill_conditioned = std::find(ill.begin(), ill.end(), k) != ill.end();
        eigenvectors->unavailable_reason[k] =
            ill_conditioned || !unresolved[k]
                ? "eigenvector range above " + std::to_string(static_cast<long>(kPeriodicConditionLimit)) +
                      " (docs/models.md N-8): its exponent and eigenvectors are not accurate enough to difference"
                : std::string("no finite difference resolves its exponent (the one-sided differences disagree at h and "
                              "at h/8: the root is not smooth within ±h, see the notes), and its eigenvectors would be "
                              "differenced across the same point");
        for (auto& parameter : eigenvectors->dU)
          for (auto& sample : parameter) sample.col(k).setConstant(Complex(NAN, NAN));
      }
  }
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (eigenvectors) {
    eigenvectors->wall_seconds = out.wall_seconds;
    eigenvectors->rhs_evaluations = out.rhs_evaluations;
  }
  return out;
}

}  // namespace rotorsens
