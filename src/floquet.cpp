#include "rotorsens/floquet.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <unsupported/Eigen/FFT>

namespace rotorsens {
namespace {

const Complex kI(0.0, 1.0);

// The samples of one periodic eigenvector: column j is u(ψ_j) (n × samples).
using Samples = ComplexMatrix;

// Harmonic m (of the N-point DFT) with the largest vector magnitude in u(ψ_j), j < N:
// the dominant frequency of x(t) = u(t)e^{λt} = Σ u_m e^{(λ + i m ω)t} (Table 4 discussion).
int dominantHarmonic(const Samples& u, int N, double* fraction) {
  const int n = static_cast<int>(u.rows());
  Eigen::FFT<double> fft;
  std::vector<double> power(N, 0.0);
  std::vector<Complex> series(N), spectrum(N);
  for (int state = 0; state < n; ++state) {
    for (int j = 0; j < N; ++j) series[j] = u(state, j);
    fft.fwd(spectrum, series);
    for (int k = 0; k < N; ++k) power[k] += std::norm(spectrum[k]);
  }
  int best = 0;
  double total = 0.0;
  for (int k = 0; k < N; ++k) {
    total += std::sqrt(power[k]);
    const int m = k < (N + 1) / 2 ? k : k - N;
    const int best_m = best < (N + 1) / 2 ? best : best - N;
    // Ties (to round-off) go to the lower |m|: the principal branch unless another is clearly larger.
    if (power[k] > power[best] * (1.0 + 1e-12) ||
        (std::abs(power[k] - power[best]) <= 1e-12 * power[best] && std::abs(m) < std::abs(best_m)))
      best = k;
  }
  if (fraction) *fraction = total > 0 ? std::sqrt(power[best]) / total : 1.0;
  return best < (N + 1) / 2 ? best : best - N;
}

Samples periodicEigenvector(const std::vector<Matrix>& phi, const std::vector<double>& azimuths,
                            const ComplexVector& s, Complex exponent) {
  const int N = static_cast<int>(azimuths.size());
  const Matrix s_re = s.real(), s_im = s.imag();
  Samples u(s.size(), N);
  for (int j = 0; j < N; ++j) {
    u.col(j).real() = phi[j] * s_re;
    u.col(j).imag() = phi[j] * s_im;
    u.col(j) *= std::exp(-exponent * azimuths[j]);
  }
  return u;
}

// (1/M) Σ u_jᵀ u_j over the `stride`-spaced nodes among the first `count`: the periodic
// trapezoid rule for (1/T)∫uᵀu.
Complex meanSquare(const Samples& u, int count, int stride) {
  Complex sum = 0.0;
  int used = 0;
  for (int j = 0; j < count; j += stride, ++used) sum += u.col(j).cwiseProduct(u.col(j)).sum();
  return sum / double(used);
}

// Scales u (samples over one period in its first `period_nodes` columns) by `normalization`;
// returns the scale factor.
Complex normalizeEigenvector(Samples& u, double period, int period_nodes, const EigenvectorNormalization& normalization) {
  Complex scale;
  if (normalization.kind == EigenvectorNormalization::Kind::Transpose) {
    scale = 1.0 / std::sqrt(period * meanSquare(u, period_nodes, 1));  // Eq. 28: T·mean(uᵀu) = 1
  } else {
    const auto nodes = u.leftCols(period_nodes);
    const double power = nodes.squaredNorm();
    const Complex mean = nodes.row(normalization.phase_state).sum();
    scale = std::polar(1.0 / std::sqrt(period * power / period_nodes), -std::arg(mean));
  }
  u *= scale;
  return scale;
}

// Eq. 28 unless degenerate (∫uᵀu ≈ 0 while ∫uᴴu is not), else ∫uᴴu = 1 with the phase fixed by
// the state whose mean is largest (the dominant harmonic makes that mean non-zero).
EigenvectorNormalization chooseNormalization(const Samples& u, int N, NormalizationRule rule) {
  EigenvectorNormalization normalization;
  const auto nodes = u.leftCols(N);
  const double power = nodes.squaredNorm();
  const ComplexVector mean = nodes.rowwise().sum();
  const bool degenerate = std::abs(meanSquare(u, N, 1)) * N < 1e-6 * power;
  if (rule == NormalizationRule::Hermitian || (rule == NormalizationRule::Automatic && degenerate)) {
    normalization.kind = EigenvectorNormalization::Kind::Hermitian;
    Eigen::Index state = 0;
    mean.cwiseAbs().maxCoeff(&state);
    normalization.phase_state = static_cast<int>(state);
  }
  return normalization;
}

constexpr double kRepeatedMultiplier = 1e-9;  // relative distance of equal multipliers (round-off of Φ(T))

bool repeatedMultiplier(Complex a, Complex b) {
  return std::abs(a - b) <= kRepeatedMultiplier * std::max(1.0, std::abs(a));
}

ComplexMatrix unitColumns(const ComplexMatrix& S, const std::vector<int>& columns) {
  ComplexMatrix block(S.rows(), columns.size());
  for (size_t c = 0; c < columns.size(); ++c) block.col(c) = S.col(columns[c]).normalized();
  return block;
}

// Whether unit eigenvectors of a repeated multiplier span as many dimensions as there are of them
// (a semi-simple eigenvalue), rather than collapsing onto one (defective: the coalescence of a
// frequency-locked pair).
bool independent(const ComplexMatrix& unit_columns) {
  constexpr double kIndependent = 1e-6;  // smallest singular value of the unit columns
  Eigen::JacobiSVD<ComplexMatrix> svd(unit_columns);
  return svd.singularValues()(unit_columns.cols() - 1) >= kIndependent;
}

// A multiplier repeated to round-off with an eigenspace of as many dimensions (semi-simple), e.g.
// the free body's roll and pitch angles (both λ = 0): every basis of that eigenspace is a valid
// set of eigenvectors, and the eigensolver's is an arbitrary mixture, which would label both modes
// by whichever state happens to dominate the mixture. Take instead the basis concentrated on
// distinct states: pivoted QR of the cluster's rows picks m well-separated states, and S_c R⁻¹
// (R: those rows) is unit at one picked state and zero at the others. Defective or merely
// near-repeated clusters keep the solver's vectors (only a true eigenspace may be re-based).
void alignRepeatedEigenvectors(const ComplexVector& multipliers, ComplexMatrix& S) {
  const int n = static_cast<int>(multipliers.size());
  std::vector<bool> used(n, false);
  for (int a = 0; a < n; ++a) {
    if (used[a]) continue;
    std::vector<int> cluster{a};
    for (int b = a + 1; b < n; ++b)
      if (!used[b] && repeatedMultiplier(multipliers(a), multipliers(b))) cluster.push_back(b);
    for (int k : cluster) used[k] = true;
    const int m = static_cast<int>(cluster.size());
    if (m < 2) continue;
    const ComplexMatrix block = unitColumns(S, cluster);
    if (!independent(block)) continue;
    Eigen::ColPivHouseholderQR<ComplexMatrix> qr(block.transpose());
    ComplexMatrix rows(m, m);
    for (int c = 0; c < m; ++c) rows.row(c) = block.row(qr.colsPermutation().indices()(c));
    const ComplexMatrix aligned = block * rows.inverse();
    for (int c = 0; c < m; ++c) S.col(cluster[c]) = aligned.col(c).normalized();
  }
}

// Conjugate multipliers pair up; the remaining real multipliers pair by sign and magnitude (the two
// roots a frequency-locked pair splits into), except a repeated multiplier with independent
// eigenvectors: those are distinct motions (two free rigid-body angles), labelled each by its own.
std::vector<int> pairPartners(const std::vector<FloquetMode>& modes, const ComplexMatrix& eigenvectors) {
  const int n = static_cast<int>(modes.size());
  std::vector<int> partner(n, -1);
  for (int a = 0; a < n; ++a) {
    if (partner[a] >= 0 || modes[a].real_multiplier) continue;
    int best = -1;
    for (int b = 0; b < n; ++b)
      if (b != a && partner[b] < 0 && !modes[b].real_multiplier &&
          (best < 0 || std::abs(modes[b].multiplier - std::conj(modes[a].multiplier)) <
                           std::abs(modes[best].multiplier - std::conj(modes[a].multiplier))))
        best = b;
    if (best >= 0) partner[a] = best, partner[best] = a;
  }
  std::vector<int> real;
  for (int k = 0; k < n; ++k)
    if (modes[k].real_multiplier) real.push_back(k);
  std::stable_sort(real.begin(), real.end(), [&](int a, int b) {
    const double x = modes[a].multiplier.real(), y = modes[b].multiplier.real();
    return (x < 0) != (y < 0) ? x < 0 : std::abs(x) > std::abs(y);
  });
  for (size_t i = 0; i + 1 < real.size(); i += 2) {
    const bool same_sign = (modes[real[i]].multiplier.real() < 0) == (modes[real[i + 1]].multiplier.real() < 0);
    const bool distinct_motions = repeatedMultiplier(modes[real[i]].multiplier, modes[real[i + 1]].multiplier) &&
                                  independent(unitColumns(eigenvectors, {real[i], real[i + 1]}));
    if (same_sign && !distinct_motions) partner[real[i]] = real[i + 1], partner[real[i + 1]] = real[i];
  }
  return partner;
}

}  // namespace

double distanceModuloHarmonics(Complex a, Complex b, double period, int* harmonic) {
  const double omega = kTwoPi / period;
  const Complex d = a - b;
  const double m = std::round(d.imag() / omega);
  if (harmonic) *harmonic = static_cast<int>(m);
  return std::abs(d - kI * (m * omega));
}

std::vector<ComplexVector> normalizedPeriodicEigenvector(const std::vector<Matrix>& phi,
                                                         const std::vector<double>& azimuths,
                                                         const ComplexVector& s, Complex exponent,
                                                         double period, int period_nodes,
                                                         const EigenvectorNormalization& normalization) {
  Samples u = periodicEigenvector(phi, azimuths, s, exponent);
  normalizeEigenvector(u, period, period_nodes, normalization);
  std::vector<ComplexVector> columns(u.cols());
  for (Eigen::Index j = 0; j < u.cols(); ++j) columns[j] = u.col(j);
  return columns;
}

std::vector<int> matchModes(const FloquetAnalysis& reference, const FloquetAnalysis& other) {
  const int n = static_cast<int>(reference.modes.size());
  struct Candidate {
    double distance;
    int ref, oth;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(n * n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      candidates.push_back({distanceModuloHarmonics(other.modes[b].exponent,
                                                    reference.modes[a].exponent, reference.period),
                            a, b});
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& x, const Candidate& y) { return x.distance < y.distance; });
  std::vector<int> match(n, -1);
  std::vector<bool> taken(n, false);
  for (const auto& c : candidates)
    if (match[c.ref] < 0 && !taken[c.oth]) {
      match[c.ref] = c.oth;
      taken[c.oth] = true;
    }
  return match;
}

ComplexVector FloquetAnalysis::exponents() const {
  ComplexVector out(modes.size());
  for (size_t k = 0; k < modes.size(); ++k) out(k) = modes[k].exponent;
  return out;
}

ComplexVector FloquetAnalysis::multipliers() const {
  ComplexVector out(modes.size());
  for (size_t k = 0; k < modes.size(); ++k) out(k) = modes[k].multiplier;
  return out;
}

FloquetAnalysis analyzeFloquet(const PeriodicSystem& system, const FloquetOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int n = system.dimension();
  const int N = std::max(2, options.azimuth_steps);
  const double T = system.period();
  const double omega = kTwoPi / T;

  std::shared_ptr<TransitionInterpolant> transition;
  if (options.modal_matrices && !system.azimuthallySmooth()) transition = std::make_shared<TransitionInterpolant>();
  TransitionMatrixHistory history = integrateTransitionMatrix(system, options.integrator, N, nullptr, transition.get());

  FloquetAnalysis result;
  result.dimension = n;
  result.period = T;
  result.monodromy = history.phi.back();
  result.azimuths.assign(history.azimuths.begin(), history.azimuths.end() - 1);
  result.integrator = options.integrator;
  result.transition = std::move(transition);
  result.diagnostics.rhs_evaluations = history.rhs_evaluations;
  result.diagnostics.steps = history.steps;

  Eigen::EigenSolver<Matrix> eigen(result.monodromy);
  if (eigen.info() != Eigen::Success) throw IntegrationError("eigen-decomposition of Φ(T) failed");
  const ComplexVector multipliers = eigen.eigenvalues();
  ComplexMatrix S = eigen.eigenvectors();
  alignRepeatedEigenvectors(multipliers, S);

  // Φ(ψ_j)S once per node, as two real products: every periodic eigenvector is a column of it
  // times e^(−λψ_j) (Eq. 13), on any branch.
  std::vector<ComplexMatrix> phiS(history.phi.size(), ComplexMatrix(n, n));
  {
    const Matrix S_re = S.real(), S_im = S.imag();
    for (size_t j = 0; j < history.phi.size(); ++j) {
      phiS[j].real().noalias() = history.phi[j] * S_re;
      phiS[j].imag().noalias() = history.phi[j] * S_im;
    }
  }
  auto eigenvectorSamples = [&](int column, Complex exponent, int count) {
    Samples u(n, count);
    for (int j = 0; j < count; ++j) u.col(j) = phiS[j].col(column) * std::exp(-exponent * history.azimuths[j]);
    return u;
  };

  // Exponents on the principal branch, then the chosen branch (Eq. 11).
  std::vector<FloquetMode> modes(n);
  std::vector<double> quadrature_error(n, 0.0);
  for (int k = 0; k < n; ++k) {
    FloquetMode& mode = modes[k];
    mode.multiplier = multipliers(k);
    mode.principal_exponent = std::log(mode.multiplier) / T;
    mode.real_multiplier = std::abs(mode.multiplier.imag()) <= 1e-14 * std::abs(mode.multiplier);
    const Samples principal = eigenvectorSamples(k, mode.principal_exponent, N);
    if (options.branch == BranchRule::Dominant)
      mode.branch_shift = dominantHarmonic(principal, N, &mode.dominant_harmonic_fraction);
    mode.exponent = mode.principal_exponent + kI * (mode.branch_shift * omega);
    // The half rule needs equally spaced nodes over the period: N even (else no estimate, NaN).
    const Complex full = meanSquare(principal, N, 1);
    quadrature_error[k] = N % 2 == 0 ? std::abs(full - meanSquare(principal, N, 2)) / std::max(std::abs(full), 1e-300) : NAN;
  }

  // Sort: |Im λ| descending, +Im before −Im, then Re descending.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const Complex la = modes[a].exponent, lb = modes[b].exponent;
    const double tol = 1e-9 * (1.0 + std::abs(la) + std::abs(lb));
    if (std::abs(std::abs(la.imag()) - std::abs(lb.imag())) > tol)
      return std::abs(la.imag()) > std::abs(lb.imag());
    if (std::abs(la.imag() - lb.imag()) > tol) return la.imag() > lb.imag();
    return la.real() > lb.real();
  });
  result.eigenvectors.resize(n, n);
  for (int k = 0; k < n; ++k) {
    result.modes.push_back(modes[order[k]]);
    result.eigenvectors.col(k) = S.col(order[k]);
    result.diagnostics.normalization_quadrature =
        std::isnan(quadrature_error[order[k]]) ? NAN
                                               : std::max(result.diagnostics.normalization_quadrature, quadrature_error[order[k]]);
  }

  // Multiplier condition numbers from the left eigenvectors W = S⁻¹ (rows).
  const ComplexMatrix W = result.eigenvectors.inverse();
  Eigen::JacobiSVD<ComplexMatrix> svd(result.eigenvectors);
  const auto& sigma = svd.singularValues();
  result.diagnostics.modal_matrix_condition =
      sigma(sigma.size() - 1) > 0 ? sigma(0) / sigma(sigma.size() - 1) : INFINITY;
  for (int k = 0; k < n; ++k) {
    FloquetMode& mode = result.modes[k];
    const Complex wks = W.row(k) * result.eigenvectors.col(k);
    mode.condition_number = W.row(k).norm() * result.eigenvectors.col(k).norm() / std::abs(wks);
    result.diagnostics.max_condition_number =
        std::max(result.diagnostics.max_condition_number, mode.condition_number);
  }

  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      LockedPair pair{a, b, 0, 0.0};
      pair.distance = distanceModuloHarmonics(result.modes[a].exponent, result.modes[b].exponent,
                                              T, &pair.harmonic);
      const double scale = 1.0 + std::abs(result.modes[a].exponent);
      if (pair.distance <= options.lock_tolerance * scale) result.locked_pairs.push_back(pair);
    }

  if (options.modal_matrices) {
    result.U.assign(N, ComplexMatrix(n, n));
    result.V.resize(N);
    double residual = 0.0, largest = 0.0;
    std::vector<Complex> scale(n);
    for (int k = 0; k < n; ++k) {
      FloquetMode& mode = result.modes[k];
      // Samples 0..T (N+1) to measure periodicity; U keeps the first N.
      Samples u = eigenvectorSamples(order[k], mode.exponent, N + 1);
      mode.normalization = chooseNormalization(u, N, options.normalization);
      scale[k] = normalizeEigenvector(u, T, N, mode.normalization);
      for (int j = 0; j < N; ++j) result.U[j].col(k) = u.col(j);
      const Vector participation = u.leftCols(N).cwiseAbs2().cwiseSqrt().rowwise().sum();  // |·| without hypot
      largest = std::max(largest, u.leftCols(N).colwise().norm().maxCoeff());
      residual = std::max(residual, (u.col(N) - u.col(0)).norm());
      mode.participation = participation / participation.sum();
    }
    result.diagnostics.periodicity_residual = largest > 0 ? residual / largest : 0.0;
    // V(ψ_j) = U(ψ_j)^(−T) with U(ψ_j) = Φ(ψ_j) S D_j, D_j = diag(c_k e^(−λ_k ψ_j)):
    // V(ψ_j) = Φ(ψ_j)^(−T) S^(−T) D_j^(−1), from a real LU of Φ(ψ_j) and W = S⁻¹ computed once.
    Matrix Wt(n, 2 * n), X(n, 2 * n);  // [Re Wᵀ, Im Wᵀ]: one solve for both parts
    Wt << W.transpose().real(), W.transpose().imag();
    Eigen::PartialPivLU<Matrix> lu(n);
    Matrix phi_t(n, n);
    for (int j = 0; j < N; ++j) {
      phi_t = history.phi[j].transpose();
      lu.compute(phi_t);
      X.noalias() = lu.solve(Wt);
      ComplexMatrix& V = result.V[j];
      V.resize(n, n);
      for (int k = 0; k < n; ++k) {
        const Complex inverse_d = 1.0 / (scale[k] * std::exp(-result.modes[k].exponent * history.azimuths[j]));
        for (int r = 0; r < n; ++r) V(r, k) = Complex(X(r, k), X(r, n + k)) * inverse_d;
      }
    }
  } else {
    for (int k = 0; k < n; ++k) {
      Vector participation = S.col(order[k]).cwiseAbs();
      result.modes[k].participation = participation / participation.sum();
    }
  }
  std::vector<Vector> participations;
  for (const auto& mode : result.modes) participations.push_back(mode.participation);
  const auto labels = system.modeLabels(participations, pairPartners(result.modes, result.eigenvectors));
  for (int k = 0; k < n; ++k) result.modes[k].label = labels[k];

  result.phi = std::move(history.phi);
  result.diagnostics.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rotorsens
