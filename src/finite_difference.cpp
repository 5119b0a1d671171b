#include "rotorsens/finite_difference.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <tuple>
#include <utility>

#include <Eigen/Eigenvalues>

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
};

// A time-invariant system's exponents are the eigenvalues of its A, which Φ(T) = e^{AT} folds
// modulo i (per rev). Two of them nearly congruent modulo i were matched across a step that
// moved them further apart than that: the multiblade hover rotor at ν_β = 1.878 has
// −0.1976 ± 1.50006i, 1.2e-4 apart modulo i, and dλ/dν_β came out 0.33i for 1.20i. Each mode's
// exponent is moved by the multiple of i that makes it an eigenvalue of A (within one analysis
// the multipliers resolve such pairs), and the modes are matched on those without folding.
// Eigenvalues equal modulo i (a repeated multiplier: the multiblade rotor's collective and cyclic
// roots at ν_β = 1, λ, λ ± i) are all as near modulo i: there the nearest without folding decides,
// which keeps exponents already on their eigenvalues (the dominant branch) where they are.
std::vector<Complex> unfoldedExponents(const PeriodicSystem& system, const FloquetAnalysis& analysis) {
  const int n = analysis.dimension;
  Matrix A(n, n);
  system.systemMatrix(0.0, A);
  const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(A, false).eigenvalues();
  const auto match = matchNearest(n, [&](int k, int j) {
    const Complex lambda = analysis.modes[k].exponent;
    const double tie = 1e-9 * std::max(1.0, std::abs(lambda));  // far below any split the steps make
    return std::make_pair(std::floor(distanceModuloHarmonics(eigenvalues(j), lambda, analysis.period) / tie),
                          std::abs(eigenvalues(j) - lambda));
  });
  std::vector<Complex> out(n);
  for (int k = 0; k < n; ++k) {
    int harmonic = 0;
    distanceModuloHarmonics(eigenvalues(match[k]), analysis.modes[k].exponent, analysis.period, &harmonic);
    out[k] = analysis.modes[k].exponent + kI * (harmonic * kTwoPi / analysis.period);
  }
  return out;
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
// `cluster_of[a]`: the base modes of a's repeated multiplier ({a} if none).
template <class Distance>
std::vector<int> matchWeighted(const FloquetAnalysis& base, const ComplexMatrix& base_left,
                               const std::vector<std::vector<int>>& cluster_of, const FloquetAnalysis& other,
                               Distance&& distance) {
  const ComplexMatrix overlap = base_left * other.eigenvectors;
  return matchNearest(base.dimension, [&](int a, int b) {
    // A floor of round-off: roots that do not move (the free body's zeros) still rank by q.
    const double floor = 1e-14 * (1.0 + std::abs(base.modes[a].exponent));
    double component = 0;
    for (int c : cluster_of[a]) component += std::norm(overlap(c, b));
    const double q = std::min(1.0, std::sqrt(component));
    return (distance(a, b) + floor) / std::max(q, 1e-300);
  });
}

// `unfolded_base`: the base's unfolded exponents for a time-invariant system, else empty;
// `base_left`: S⁻¹ of the base; `cluster_of`: as matchWeighted's.
Perturbed perturbedAnalysis(const PeriodicSystem& system, const std::string& name, double value,
                            const FloquetAnalysis& base, const std::vector<Complex>& unfolded_base,
                            const ComplexMatrix& base_left, const std::vector<std::vector<int>>& cluster_of,
                            const FloquetOptions& options) {
  auto copy = system.clone();
  copy->setParameter(name, value);
  Perturbed out{analyzeFloquet(*copy, options), {}, {}};
  if (unfolded_base.empty()) {
    out.match = matchWeighted(base, base_left, cluster_of, out.analysis, [&](int a, int b) {
      return distanceModuloHarmonics(out.analysis.modes[b].exponent, base.modes[a].exponent, base.period);
    });
    for (const auto& mode : out.analysis.modes) out.exponent.push_back(mode.exponent);
  } else {
    out.exponent = unfoldedExponents(*copy, out.analysis);
    out.match = matchWeighted(base, base_left, cluster_of, out.analysis, [&](int a, int b) { return std::abs(out.exponent[b] - unfolded_base[a]); });
  }
  return out;
}

// Perturbed exponent of base mode k, moved to the base's branch.
Complex exponentOnBaseBranch(const Perturbed& p, const FloquetAnalysis& base, int k) {
  const Complex other = p.exponent[p.match[k]];
  int harmonic = 0;
  distanceModuloHarmonics(other, base.modes[k].exponent, base.period, &harmonic);
  return other - kI * (harmonic * kTwoPi / base.period);
}

// Normalized u_k of the perturbed analysis on the base branch, sign aligned with the base.
std::vector<ComplexVector> eigenvectorOnBaseBranch(const Perturbed& p, const FloquetAnalysis& base,
                                                   int k) {
  const int N = static_cast<int>(base.azimuths.size());
  auto u = normalizedPeriodicEigenvector(p.analysis, p.match[k], exponentOnBaseBranch(p, base, k), N, N,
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
  std::vector<std::vector<int>> cluster_of(n);
  for (int k = 0; k < n; ++k) cluster_of[k] = {k};
  for (const auto& cluster : clusters)
    for (int k : cluster) cluster_of[k] = cluster;
  // Central difference of every mode (and eigenvector) at step h: D(h).
  auto centralDifference = [&](const std::string& name, double value, double h,
                               ComplexVector* d_exponent, std::vector<ComplexMatrix>* dU) {
    const Perturbed plus = perturbedAnalysis(system, name, value + h, base, unfolded_base, base_left, cluster_of, perturbed_options);
    out.rhs_evaluations += plus.analysis.diagnostics.rhs_evaluations;
    Perturbed minus;
    if (central) {
      minus = perturbedAnalysis(system, name, value - h, base, unfolded_base, base_left, cluster_of, perturbed_options);
      out.rhs_evaluations += minus.analysis.diagnostics.rhs_evaluations;
    }
    const double span = central ? 2.0 * h : h;
    // Within a repeated-multiplier cluster every perturbed root is as near each base mode (modulo
    // i), so matching each side to the base paired one root at +h with another at −h: the hover
    // rotor's triple blade root at ν_β = 1 (multiblade form) gave the mean of two split roots'
    // derivatives, 1.40 + 0.59i, for 0.07 + 1.03i and 2.73 + 0.15i. Pair the sides with each
    // other instead: a root at λ + d h has its partner at λ − d h.
    std::vector<int> minus_of(n);
    for (int k = 0; k < n; ++k) minus_of[k] = k;
    if (central)
      for (const auto& cluster : clusters)
        pairWithinCluster(cluster, [&](int a, int b) {
          return std::abs(exponentOnBaseBranch(plus, base, a) - base.modes[a].exponent +
                          exponentOnBaseBranch(minus, base, b) - base.modes[b].exponent);
        }, minus_of);
    for (int k = 0; k < n; ++k) {
      const int j = minus_of[k];
      const Complex low = central ? exponentOnBaseBranch(minus, base, j) - base.modes[j].exponent + base.modes[k].exponent
                                  : base.modes[k].exponent;
      (*d_exponent)(k) = (exponentOnBaseBranch(plus, base, k) - low) / span;
      if (dU) {
        const auto up = eigenvectorOnBaseBranch(plus, base, k);
        std::vector<ComplexVector> down;
        if (central) down = eigenvectorOnBaseBranch(minus, base, k);
        for (int j = 0; j < N; ++j)
          (*dU)[j].col(k) = (up[j] - (central ? down[j] : base.U[j].col(k))) / span;
      }
    }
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
    ComplexVector d(n);
    std::vector<ComplexMatrix>* dU = eigenvectors ? &eigenvectors->dU[i] : nullptr;
    centralDifference(name, value, h, &d, dU);
    // Relative to the parameter's largest derivative, or, for a parameter whose derivatives
    // vanish (by symmetry), to one that would move the exponents by 0.1% over its magnitude.
    double exponent_size = 0;
    for (int k = 0; k < n; ++k) exponent_size = std::max(exponent_size, std::abs(base.modes[k].exponent));
    auto sizeOf = [&](const ComplexVector& derivatives) {
      return std::max({derivatives.cwiseAbs().maxCoeff(),
                       1e-3 * exponent_size / std::max(std::abs(value), system.parameterScale(name)), 1e-300});
    };
    const bool richardson = fd.scheme == FiniteDifferenceOptions::Scheme::Richardson;
    ComplexVector d_half;
    std::vector<ComplexMatrix> dU_half;
    if (richardson || !defective.empty()) {
      d_half.resize(n);
      if (richardson && dU) dU_half.assign(N, ComplexMatrix(n, n));
      centralDifference(name, value, 0.5 * h, &d_half, richardson && dU ? &dU_half : nullptr);
      // A cluster's split roots may reach its modes in another order at h/2: pair them with D(h)'s.
      for (const auto& cluster : clusters) {
        std::vector<int> half_of(n);
        for (int k = 0; k < n; ++k) half_of[k] = k;
        pairWithinCluster(cluster, [&](int a, int b) { return std::abs(d(a) - d_half(b)); }, half_of);
        const ComplexVector unordered = d_half;
        for (int a : cluster) d_half(a) = unordered(half_of[a]);
      }
      for (size_t c = 0; c < defective.size(); ++c) {
        std::vector<int> half_of(n);
        pairWithinCluster(defective[c], [&](int a, int b) { return std::abs(d(a) - d_half(b)); }, half_of);
        double worst = 0;
        for (int a : defective[c]) worst = std::max(worst, std::abs(d(a) - d_half(half_of[a])));
        moves_linearly[c][i] = worst <= kLinear * sizeOf(d_half);
      }
    }
    if (richardson) {
      const double size = sizeOf(d_half);
      const double truncation = (d_half - d).cwiseAbs().maxCoeff() / 3.0 / size;
      out.truncation_error = i == 0 ? truncation : std::max(out.truncation_error, truncation);
      d = (4.0 * d_half - d) / 3.0;
      if (dU)
        for (int j = 0; j < N; ++j) (*dU)[j] = (4.0 * dU_half[j] - (*dU)[j]) / 3.0;
    }
    out.d_exponent.col(i) = d;
  }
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
  markIllConditionedModes(base, out);
  if (eigenvectors) {
    // A repeated root's eigenvectors on either side are whichever basis of its eigenspace the
    // perturbed eigensolver returned: their difference over 2h was written as a derivative (the
    // rotating hover rotor at ν_β = 1: |dU/dν_β| 3e8), where the adjoint says unavailable.
    markUnavailableEigenvectors(base, *eigenvectors);
    for (int k : out.undefined_modes)  // an ill-conditioned mode's eigenvectors are as inaccurate
      if (eigenvectors->available[k]) {
        eigenvectors->available[k] = false;
        eigenvectors->unavailable_reason[k] = "eigenvector range above " +
                                               std::to_string(static_cast<long>(kPeriodicConditionLimit)) +
                                               " (docs/models.md N-8): its exponent and eigenvectors are not accurate enough to difference";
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
