#include "rotorsens/floquet.hpp"
#include "rotorsens/scaled_inverse.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <sstream>

#include <Eigen/QR>
#include <Eigen/SVD>
#include <unsupported/Eigen/FFT>

#include "rotorsens/nearest_matching.hpp"

namespace rotorsens {
namespace {

const Complex kI(0.0, 1.0);

// The samples of one periodic eigenvector: column j is u(ψ_j) (n × samples).
using Samples = ComplexMatrix;

// The states in which the dominant branch measures the harmonics of a mode without labelStates. A
// rate carries harmonic m of its displacement with weight |λ + i m ω|, which favours the sidebands
// forward flight gives every mode (a lag mode at 2.80/rev that continues from hover at 0.80): a
// periodic system measures its displacements, the states not named `<q>_dot` (the models name
// their rates so). A time-invariant system keeps every state: each of its modes carries one
// harmonic, and a repeated multiplier's aligned basis (alignRepeatedEigenvectors) may be
// concentrated on a rate.
std::vector<int> harmonicStates(const PeriodicSystem& system) {
  const std::vector<std::string> names = system.stateNames();
  const int n = static_cast<int>(names.size());
  std::vector<int> all(n), displacements;
  std::iota(all.begin(), all.end(), 0);
  if (system.isTimeInvariant()) return all;
  const std::string rate = "_dot";
  for (int i = 0; i < n; ++i)
    if (names[i].size() <= rate.size() || names[i].compare(names[i].size() - rate.size(), rate.size(), rate) != 0)
      displacements.push_back(i);
  return displacements.empty() ? all : displacements;
}

// One FFT object per thread: it keeps the plan (twiddle factors) of each length it has seen, so
// the many transforms of one analysis (several per mode) plan the length N once.
Eigen::FFT<double>& plannedFft() {
  thread_local Eigen::FFT<double> fft;
  return fft;
}

// e^(−2πi·t/N) for −N < t < N, each exactly as phaseWeight computes it (std::polar of the reduced
// turns), so that the sums over the samples (unfoldedHarmonic, phaseReference) read their weights
// from one table per thread and length instead of a sine and a cosine per sample.
class UnitRoots {
 public:
  static const UnitRoots& of(int N) {
    thread_local UnitRoots roots;
    if (roots.N_ != N) {
      roots.N_ = N;
      roots.table_.resize(2 * static_cast<size_t>(N) - 1);
      for (int t = 1 - N; t < N; ++t) roots.table_[t + N - 1] = std::polar(1.0, -kTwoPi * static_cast<double>(t) / N);
    }
    return roots;
  }
  /// e^(−2πi·h·j/N), h·j reduced modulo N first (the angle of a high harmonic at a late node keeps its digits).
  Complex operator()(long long harmonic, int j) const { return table_[(harmonic * j) % N_ + N_ - 1]; }

 private:
  int N_ = 0;
  std::vector<Complex> table_;
};

// The N-point DFTs (j < N) of one mode's principal samples u_p(ψ_j), state by state, each computed
// the first time it is asked for: the branch rule (branchStates, dominantHarmonic) and the phase
// reference (choosePhaseReference) read the same transforms. The samples on the mode's branch,
// u_p(ψ_j)e^(−imωψ_j) with ωψ_j = 2πj/N, have the coefficients of u_p m bins on, so none is taken twice.
class PrincipalSpectra {
 public:
  const std::vector<Complex>& of(const Samples& principal, int state, int N) {
    if (spectra_.empty()) spectra_.resize(principal.rows());
    std::vector<Complex>& spectrum = spectra_[state];
    if (spectrum.empty()) {
      std::vector<Complex> series(N);
      for (int j = 0; j < N; ++j) series[j] = principal(state, j);
      plannedFft().fwd(spectrum, series);
    }
    return spectrum;
  }
  /// The transform of `state`, if it has been taken (else nullptr).
  const std::vector<Complex>* taken(int state) const {
    return state < static_cast<int>(spectra_.size()) && !spectra_[state].empty() ? &spectra_[state] : nullptr;
  }

 private:
  std::vector<std::vector<Complex>> spectra_;
};

// Σ over `states` of |u_m|² per harmonic (the N-point DFT of the principal samples), in DFT order.
std::vector<double> harmonicPower(PrincipalSpectra& spectra, const Samples& principal, const std::vector<int>& states,
                                  int N) {
  std::vector<double> power(N, 0.0);
  for (int state : states) {
    const std::vector<Complex>& spectrum = spectra.of(principal, state, N);
    for (int k = 0; k < N; ++k) power[k] += std::norm(spectrum[k]);
  }
  return power;
}

// Below this share of the amplitude of the default states (harmonicStates), a mode's content in
// the states its label names is round-off (a label given to a mode that barely moves them) and
// says nothing about its frequency: the default states measure it.
constexpr double kLabelStateContent = 1e-8;

// The states whose harmonics give the dominant branch of a mode labelled `label`: those the label
// names (PeriodicSystem::labelStates) where the mode moves them, else `fallback` (harmonicStates).
// Measuring a strongly coupled mode over every displacement put a forward-flight mode labelled
// lag, whose largest displacement is the soft pitch, at the pitch motion's harmonic (3.95/rev
// where its lag motion and the continuation from hover give 0.95): the label and the frequency
// then describe different motions.
std::vector<int> branchStates(const PeriodicSystem& system, const std::string& label, PrincipalSpectra& spectra,
                              const Samples& u, int N, const std::vector<int>& fallback) {
  const std::vector<int> named = system.labelStates(label);
  if (named.empty()) return fallback;
  const auto total = [](const std::vector<double>& power) { return std::accumulate(power.begin(), power.end(), 0.0); };
  const double content = total(harmonicPower(spectra, u, named, N)), reference = total(harmonicPower(spectra, u, fallback, N));
  return content > kLabelStateContent * kLabelStateContent * reference ? named : fallback;
}

// Harmonic m (of the N-point DFT) with the largest vector magnitude in u(ψ_j), j < N, over
// `states` (branchStates): the dominant frequency of x(t) = u(t)e^{λt} = Σ u_m e^{(λ + i m ω)t}
// (Table 4 discussion).
int dominantHarmonic(PrincipalSpectra& spectra, const Samples& u, const std::vector<int>& states, int N,
                     double* fraction) {
  const std::vector<double> power = harmonicPower(spectra, u, states, N);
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

// The N samples tell a harmonic only modulo N: motion at harmonic h lands in DFT bin h mod N. The
// multiblade hover rotor at γ = 50, ν_β = 10, I_p = 0.01, I_q = 100 has a cyclic-flap root at
// −0.0202 ± 122.27i (eigenvalues of its constant A); on 128 samples its u = s e^{(λ−λ_p)ψ} fell in
// bin ∓6 and the root was reported at −0.0202 ± 5.73i (frequency and damping ratio with it), and
// the flapping blade at k_β = 100 (10.04/rev) on 8 samples at ±2.04/rev. The bin's member of its
// class is told by the samples' own rate u' = (A(ψ) − λ_p)u: the bin's coefficient of u' is
// i h ω times u's where its content is at harmonic h, so h ≈ Im(Σ_ℓ c̄_ℓ d_ℓ)/(ω Σ_ℓ |c_ℓ|²) over the
// branch states ℓ (c, d: the bin's coefficients of u and u'), and the bin's harmonic m is moved by
// the multiple of N nearest h − m. Where the samples resolve the motion h is m to within the
// harmonics' spread, far less than N/2, and nothing changes.
int unfoldedHarmonic(const Samples& u, const Samples& rate, const std::vector<int>& states, int N, int m,
                     double omega) {
  const UnitRoots& roots = UnitRoots::of(N);
  std::vector<Complex> weights(N);
  for (int j = 0; j < N; ++j) weights[j] = roots(m, j);
  Complex cross = 0.0;
  double power = 0.0;
  for (int state : states) {
    Complex c = 0.0, d = 0.0;
    for (int j = 0; j < N; ++j) {
      c += u(state, j) * weights[j];
      d += rate(state, j) * weights[j];
    }
    cross += std::conj(c) * d;
    power += std::norm(c);
  }
  const double h = power > 0 ? cross.imag() / (omega * power) : double(m);
  if (!std::isfinite(h)) return m;
  return m + N * static_cast<int>(std::lround((h - m) / N));
}

// (1/M) Σ u_jᵀ u_j over the `stride`-spaced nodes among the first `count`: the periodic
// trapezoid rule for (1/T)∫uᵀu.
Complex meanSquare(const Samples& u, int count, int stride) {
  Complex sum = 0.0;
  int used = 0;
  for (int j = 0; j < count; j += stride, ++used) sum += u.col(j).cwiseProduct(u.col(j)).sum();
  return sum / double(used);
}

// Σ_j u_ℓ(ψ_j) e^(−ihωψ_j) over the `stride`-spaced nodes among the first `count`, divided by their
// number: the periodic trapezoid rule for the Hermitian normalization's phase reference, the
// Fourier coefficient of state ℓ = phase_state at harmonic h = phase_harmonic.
Complex phaseReference(const Samples& u, int count, int stride, const EigenvectorNormalization& normalization) {
  Complex sum = 0.0;
  int used = 0;
  const UnitRoots& roots = UnitRoots::of(count);
  for (int j = 0; j < count; j += stride, ++used) sum += u(normalization.phase_state, j) * roots(normalization.phase_harmonic, j);
  return sum / double(used);
}

// Scales u (samples over one period in its first `period_nodes` columns) by `normalization`;
// returns the scale factor.
Complex normalizeEigenvector(Samples& u, double period, int period_nodes, const EigenvectorNormalization& normalization) {
  Complex scale;
  if (normalization.kind == EigenvectorNormalization::Kind::Transpose) {
    scale = 1.0 / std::sqrt(period * meanSquare(u, period_nodes, 1));  // Eq. 28: T·mean(uᵀu) = 1
  } else {
    const double power = u.leftCols(period_nodes).squaredNorm();
    const Complex reference = phaseReference(u, period_nodes, 1, normalization);
    scale = std::polar(1.0 / std::sqrt(period * power / period_nodes), -std::arg(reference));
  }
  u *= scale;
  return scale;
}

// Relative margin within which two Fourier coefficients' magnitudes count as equal when choosing
// the phase reference: the blades of a symmetric rotor in individual coordinates have equal
// coefficients (to round-off), and taking whichever is larger by 1e-14 rotated the reported
// eigenvector by e^{±2πi/3} between nearby parameter values (a discontinuous U, its derivative not dU/dp).
constexpr double kPhaseReferenceTie = 1e-6;

// Below this |∫uᵀu| / ∫uᴴu, Eq. 28 is degenerate for the mode: its scale 1/√∫uᵀu is set by
// round-off (the cyclic modes of a rotor in individual blade coordinates, where Σ_m e^{2iψ_m} = 0,
// have ∫uᵀu ~ 1e-14 ∫uᴴu, and scaling by it gave |u| ~ 4e6 and dU/dp ~ 1e10, neither the
// derivative of anything).
constexpr double kDegenerateTranspose = 1e-6;

// The phase reference of u (N samples over the period): the state and harmonic of its largest
// Fourier coefficient over all states and harmonics; of those within kPhaseReferenceTie of it, the
// first state, then the smallest |harmonic|, then the non-negative one. The mean of the largest
// state (harmonic 0 alone) is well defined on the dominant branch only: on the principal branch a
// mode's content may be at harmonic ±1 and its mean ~1e-15, and the phase it set was round-off's
// (the multiblade hover's u(0) turned 7.6° for Δγ = 1e-4). u = u_p e^(−i·shift·ωψ): a state whose
// principal transform the branch rule took (`principal`) reads it `shift` bins on.
void choosePhaseReference(const Samples& u, int N, const PrincipalSpectra* principal, int shift,
                          EigenvectorNormalization& normalization) {
  const int n = static_cast<int>(u.rows());
  Eigen::FFT<double>& fft = plannedFft();
  std::vector<Complex> series(N), spectrum(N);
  Matrix power(n, N);  // |coefficient|²
  const int offset = ((shift % N) + N) % N;
  for (int state = 0; state < n; ++state) {
    if (const std::vector<Complex>* taken = principal ? principal->taken(state) : nullptr) {
      for (int q = 0; q < N; ++q) power(state, q) = std::norm((*taken)[(q + offset) % N]);
      continue;
    }
    for (int j = 0; j < N; ++j) series[j] = u(state, j);
    fft.fwd(spectrum, series);
    for (int q = 0; q < N; ++q) power(state, q) = std::norm(spectrum[q]);
  }
  const double threshold = (1.0 - kPhaseReferenceTie) * (1.0 - kPhaseReferenceTie) * power.maxCoeff();
  for (int state = 0; state < n; ++state)
    for (int q = 0; 2 * q <= N; ++q) {
      const int sides = q == 0 || 2 * q == N ? 1 : 2;  // −q is another DFT bin than +q
      for (int side = 0; side < sides; ++side) {
        const int h = side == 0 ? q : -q;
        if (power(state, (h + N) % N) >= threshold) {
          normalization.phase_state = state;
          normalization.phase_harmonic = h;
          return;
        }
      }
    }
}

// Eq. 28 unless degenerate (|∫uᵀu| < kDegenerateTranspose ∫uᴴu) or the rule says Hermitian, else
// ∫uᴴu = 1 with the phase fixed by choosePhaseReference. `transpose_ratio` receives |∫uᵀu| / ∫uᴴu.
// u = u_p e^(−i·shift·ωψ), `principal` the transforms of u_p taken so far (or nullptr).
EigenvectorNormalization chooseNormalization(const Samples& u, int N, NormalizationRule rule, double* transpose_ratio,
                                             const PrincipalSpectra* principal, int shift) {
  EigenvectorNormalization normalization;
  const double power = u.leftCols(N).squaredNorm();
  *transpose_ratio = power > 0 ? std::abs(meanSquare(u, N, 1)) * N / power : 0.0;
  // Equation28 cannot scale a degenerate mode either: it falls back as Automatic does (the caller notes it).
  if (rule == NormalizationRule::Hermitian || *transpose_ratio < kDegenerateTranspose) {
    normalization.kind = EigenvectorNormalization::Kind::Hermitian;
    choosePhaseReference(u, N, principal, shift, normalization);
  }
  return normalization;
}

// |Q_N − Q_{N/2}| / |Q_N| for the trapezoid rules on all N and every other node of the integral(s)
// u is normalized by: ∫uᵀu (Eq. 28), or ∫uᴴu and the phase reference (Hermitian). Relative to the
// integral actually used: ∫uᵀu of a Hermitian-normalized mode is ~1e-13 and its relative change
// only round-off's (0.29 on the multiblade hover at ν_β = 1 while every normalization held to 1e-15).
// NaN for an odd N (no half rule over the period).
double normalizationQuadratureError(const Samples& u, int N, const EigenvectorNormalization& normalization) {
  if (N % 2 != 0) return NAN;
  const auto relative = [](Complex full, Complex half) { return std::abs(full - half) / std::max(std::abs(full), 1e-300); };
  if (normalization.kind == EigenvectorNormalization::Kind::Transpose)
    return relative(meanSquare(u, N, 1), meanSquare(u, N, 2));
  double full = 0, half = 0;
  for (int j = 0; j < N; ++j) {
    const double power = u.col(j).squaredNorm();
    full += power;
    if (j % 2 == 0) half += power;
  }
  return std::max(relative(full / N, half / (N / 2)),
                  relative(phaseReference(u, N, 1, normalization), phaseReference(u, N, 2, normalization)));
}

constexpr double kRepeatedMultiplier = 1e-9;  // relative distance of equal multipliers (round-off of Φ(T))

// Relative to the multipliers themselves: those of heavily damped modes are tiny but resolved
// (segmented analysis, N-7), and two of them are not equal merely for being small.
bool repeatedMultiplier(Complex a, Complex b) {
  return std::abs(a - b) <= kRepeatedMultiplier * std::max(std::abs(a), std::abs(b));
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

// The combination C of unit eigenvectors `block` (n × m) of a semi-simple repeated multiplier whose
// columns block·C are concentrated on distinct states: pivoted QR of the rows picks m
// well-separated states, and block·R⁻¹ (R: those rows) is unit at one picked state and zero at the
// others. Returns R⁻¹.
ComplexMatrix pivotedAlignment(const ComplexMatrix& block) {
  const int m = static_cast<int>(block.cols());
  Eigen::ColPivHouseholderQR<ComplexMatrix> qr(block.transpose());
  ComplexMatrix rows(m, m);
  for (int c = 0; c < m; ++c) rows.row(c) = block.row(qr.colsPermutation().indices()(c));
  return rows.inverse();
}

// A time-invariant system's A (Φ(T) = e^{AT}), eigen-decomposed once per analysis.
struct SystemEigen {
  ComplexVector values;   // λ_j of A
  ComplexMatrix vectors;  // unit eigenvectors of A (columns)
};

// Φ(T) = e^{AT} of a time-invariant system gives eigenvalues of A that are congruent modulo
// i·2π/T one multiplier: the multiblade hover rotor at ν_β = 1.87792 (γ = 4.79, I_p = 29.1,
// I_q = 1.83) has its cyclic pair at −0.1976 ± 1.5i, one multiplier −0.289, and two uncoupled
// oscillators at 0.7 and 1.7/rev share theirs. Every basis of that eigenspace is a set of
// eigenvectors of Φ(T), but only A's own eigenvectors are modes of the system: a mixture of
// eigenvectors of A with distinct eigenvalues is no eigenvector of A (its u(ψ) carries two
// harmonics), and the pivoted basis of such a pair was 0.77 and 0.64 aligned with them. Where the
// cluster's multiplier is e^{λ_j T} for as many eigenvalues λ_j of A as the cluster has modes,
// returns (in *combination) the C with block·C their eigenvectors, pivot-aligned only among those
// that are one repeated eigenvalue of A (the free body's roll and pitch zeros); false where A
// does not give them (then the pivoted alignment stands).
bool systemEigenvectorCombination(const ComplexMatrix& block, Complex multiplier, double period, const SystemEigen& system,
                                  ComplexMatrix* combination) {
  const int m = static_cast<int>(block.cols()), n = static_cast<int>(system.values.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::vector<double> distance(n);
  for (int j = 0; j < n; ++j) distance[j] = std::abs(std::exp(system.values(j) * period) - multiplier);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return distance[a] < distance[b]; });
  // The cluster's m nearest, and no more: Φ(T)'s round-off is far below this, and the next
  // eigenvalue's multiplier is another (else the cluster would have it).
  constexpr double kSameMultiplier = 1e-7;
  const double scale = std::abs(multiplier);
  if (distance[order[m - 1]] > kSameMultiplier * scale || (m < n && distance[order[m]] <= kSameMultiplier * scale)) return false;
  const double omega = kTwoPi / period;
  ComplexMatrix target(block.rows(), m);
  std::vector<bool> placed(m, false);
  for (int a = 0; a < m; ++a) {
    if (placed[a]) continue;
    // The eigenvalues of A among the cluster's equal to order[a]'s (congruent with no harmonic between).
    std::vector<int> group;
    for (int b = a; b < m; ++b) {
      const Complex d = system.values(order[b]) - system.values(order[a]);
      if (!placed[b] && std::round(d.imag() / omega) == 0) group.push_back(b), placed[b] = true;
    }
    ComplexMatrix vectors(block.rows(), group.size());
    for (size_t g = 0; g < group.size(); ++g) vectors.col(g) = system.vectors.col(order[group[g]]).normalized();
    if (group.size() > 1) {
      if (!independent(vectors)) return false;  // a defective eigenvalue of A: no basis of eigenvectors
      vectors = vectors * pivotedAlignment(vectors);
    }
    for (size_t g = 0; g < group.size(); ++g) target.col(group[g]) = vectors.col(g).normalized();
  }
  // block·C = target in least squares: the eigenvectors of A projected on the cluster's
  // eigenspace of Φ(T) (they lie in it to the integration's accuracy, checked).
  const ComplexMatrix C = block.colPivHouseholderQr().solve(target);
  constexpr double kInEigenspace = 1e-6;
  if (!C.allFinite() || (block * C - target).norm() > kInEigenspace * std::sqrt(double(m))) return false;
  *combination = C;
  return true;
}

// A multiplier repeated to round-off with an eigenspace of as many dimensions (semi-simple), e.g.
// the free body's roll and pitch angles (both λ = 0): every basis of that eigenspace is a valid
// set of eigenvectors, and the eigensolver's is an arbitrary mixture, which would label both modes
// by whichever state happens to dominate the mixture. Take instead the basis concentrated on
// distinct states (pivotedAlignment), or, for a time-invariant system (`system` given), A's own
// eigenvectors (systemEigenvectorCombination). Defective or merely near-repeated clusters keep
// the solver's vectors (only a true eigenspace may be re-based).
// `cyclic_right` (rows: the segments' blocks) and `cyclic_left` (columns likewise) of a segmented
// analysis are re-based with S: right columns by the same combination, left rows by its inverse.
void alignRepeatedEigenvectors(const ComplexVector& multipliers, ComplexMatrix& S, double period, const SystemEigen* system,
                               ComplexMatrix* cyclic_right = nullptr, ComplexMatrix* cyclic_left = nullptr) {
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
    ComplexMatrix unit_combination;
    if (!system || !systemEigenvectorCombination(block, multipliers(a), period, *system, &unit_combination))
      unit_combination = pivotedAlignment(block);
    const ComplexMatrix aligned = block * unit_combination;
    // S_c ← S_c M with M = D⁻¹ C E⁻¹ (D, E: the column norms before and after).
    ComplexMatrix combination = unit_combination;
    for (int c = 0; c < m; ++c) {
      combination.row(c) /= S.col(cluster[c]).norm();
      combination.col(c) /= aligned.col(c).norm();
    }
    for (int c = 0; c < m; ++c) S.col(cluster[c]) = aligned.col(c).normalized();
    if (cyclic_right && cyclic_left) {
      ComplexMatrix right(cyclic_right->rows(), m), left(m, cyclic_left->cols());
      for (int c = 0; c < m; ++c) right.col(c) = cyclic_right->col(cluster[c]), left.row(c) = cyclic_left->row(cluster[c]);
      right = right * combination;
      left = combination.inverse() * left;
      for (int c = 0; c < m; ++c) cyclic_right->col(cluster[c]) = right.col(c), cyclic_left->row(cluster[c]) = left.row(c);
    }
  }
}

// The spectrum of the period's transition (N-7). One segment: the eigen-decomposition of Φ(T).
// m segments G_s = Φ(σ_s+1, σ_s): the block-cyclic matrix C (block (s+1 mod m, s) = G_s), whose
// eigenvalues are the m-th roots z of the multipliers Λ = z^m, each with the eigenvector of
// blocks x_s = Φ(σ_s) s z^(−s), the periodic eigenvector at σ_s on the branch λ = (m/T) ln z.
// C's eigen-decomposition is backward stable in C, whose blocks are all well resolved: a root is
// accurate relative to the largest root, i.e. a multiplier relative to |Λ|max^(1/m)|Λ|^(1−1/m).
// Of every multiplier's m roots the one with arg z in (−π/m, π/m] (shifted by a tie-breaker off
// the negative real axis of Λ) is kept, one per multiplier.
struct Spectrum {
  ComplexVector multipliers;          // Λ_k (solver order)
  ComplexVector principal_exponents;  // ln Λ_k / T, Im in (−π/T, π/T]
  ComplexMatrix S;                    // unit eigenvectors of Φ(T)
  std::vector<ComplexMatrix> segment_floquet_forms;  // Φ(σ_s) S, s = 0..m−1
  ComplexMatrix cyclic_right;         // m > 1: nm × n, the kept eigenvectors of C (block 0 = S)
  ComplexMatrix cyclic_left;          // m > 1: n × nm, the matching rows of C's eigenvector inverse
};

// `system`: a time-invariant system's eigen-decomposed A, else null (alignRepeatedEigenvectors).
// The cyclic eigenproblem's roots did not come in one orbit of m per multiplier: a multiplier
// below round-off even per segment gives m roots of noise at |z| ~ 1e-15, not m equally spaced
// ones (the constant oscillator at ω = 100, ζ = 0.99, λ = −99 ± 14.1i: e^{−36.6} over each of 17
// segments, and 3 roots fell in the principal window for 4 multipliers). Segments short enough
// resolve it (analyzeFloquet doubles them, up to kMaxSegments).
class UnresolvedCyclicRoots : public IntegrationError {
 public:
  using IntegrationError::IntegrationError;
};

Spectrum periodSpectrum(const TransitionMatrixHistory& history, double T, const SystemEigen* system) {
  const int m = static_cast<int>(history.segment_transitions.size());
  const int n = static_cast<int>(history.segment_transitions.front().rows());
  Spectrum out;
  if (m == 1) {
    Eigen::EigenSolver<Matrix> eigen(history.segment_transitions.front());
    if (eigen.info() != Eigen::Success) throw IntegrationError("eigen-decomposition of Φ(T) failed");
    out.multipliers = eigen.eigenvalues();
    out.S = eigen.eigenvectors();
    alignRepeatedEigenvectors(out.multipliers, out.S, T, system);
    out.principal_exponents = out.multipliers.array().log() / T;
    out.segment_floquet_forms = {out.S};
    return out;
  }
  Matrix C = Matrix::Zero(n * m, n * m);
  for (int s = 0; s < m; ++s) C.block(((s + 1) % m) * n, s * n, n, n) = history.segment_transitions[s];
  Eigen::EigenSolver<Matrix> eigen(C);
  if (eigen.info() != Eigen::Success) throw IntegrationError("eigen-decomposition of the segments' cyclic matrix failed");
  const ComplexVector roots = eigen.eigenvalues();
  const ComplexMatrix X = eigen.eigenvectors();
  const double tie_breaker = 1e-6 / m;  // 1e-6 rad in arg Λ
  std::vector<int> kept;
  for (int i = 0; i < n * m; ++i) {
    const double angle = std::arg(roots(i)) - tie_breaker;
    if (angle > -kPi / m && angle <= kPi / m) kept.push_back(i);
  }
  if (static_cast<int>(kept.size()) != n) {
    std::ostringstream message;
    message << "the cyclic eigenproblem of " << m << " segment transitions gave " << kept.size()
            << " principal roots for " << n << " multipliers";
    if (static_cast<int>(kept.size()) > n) {
      // The surplus is the noise of a multiplier below round-off over one segment: the smallest
      // kept roots, the largest of which bounds that mode's root per segment.
      std::vector<double> sizes;
      for (int i : kept) sizes.push_back(std::abs(roots(i)));
      std::sort(sizes.begin(), sizes.end());
      const double noise = sizes[kept.size() - n], largest = sizes.back();
      if (noise > 0 && largest > 0)
        message << ": a mode decays faster than " << m << " segments resolve (its multiplier over 1/" << m
                << " of the period is lost in round-off, so Re λ is below about " << std::setprecision(3)
                << std::log(noise / largest) * m / T << ")";
    }
    throw UnresolvedCyclicRoots(message.str());
  }
  const ComplexMatrix Y = X.partialPivLu().inverse();
  out.multipliers.resize(n);
  out.principal_exponents.resize(n);
  out.S.resize(n, n);
  out.cyclic_right.resize(n * m, n);
  out.cyclic_left.resize(n, n * m);
  ComplexVector root_exponents(n);
  for (int k = 0; k < n; ++k) {
    const int i = kept[k];
    const double scale = X.col(i).head(n).norm();
    out.cyclic_right.col(k) = X.col(i) / scale;
    out.cyclic_left.row(k) = Y.row(i) * scale;
    out.multipliers(k) = std::pow(roots(i), m);
    // A real multiplier is real, as Φ(T)'s eigensolver gives it (from a 1×1 block of the real
    // Schur form): its exponent then has Im exactly 0 or +1/2 per rev, not −1/2 by round-off. A
    // negative one's kept root is complex, and z^m carries m times its error, about 1e-11 rad on
    // a damped mode: within kRealMultiplierAngle of the real axis is real (a frequency within
    // 2e-10 per rev of 0 or 1/2 is that of the lock, to the segments' accuracy).
    constexpr double kRealMultiplierAngle = 1e-9;
    if (std::abs(out.multipliers(k).imag()) <= kRealMultiplierAngle * std::abs(out.multipliers(k)))
      out.multipliers(k) = Complex(out.multipliers(k).real(), 0.0);
    out.S.col(k) = out.cyclic_right.col(k).head(n);
    root_exponents(k) = std::log(roots(i)) * (double(m) / T);  // the blocks' branch
  }
  // Φ(T) is real, so its multipliers are closed under conjugation: one whose conjugate lies nearer
  // to itself than to any other multiplier has no partner and is real, however far z^m's error
  // turned it off the axis. That error is the kept root's, m times over, and an ill-conditioned
  // root's exceeds kRealMultiplierAngle: the rotor at c/R = 0.2, μ = 0.3 (17 segments) had its
  // pitch multiplier −4.06e-29 at arg off the axis by 1.6e-7 (frequency 0.49999997/rev, not real,
  // and finite differences of that round-off wrote d Im λ/dp = 1.2e-3 for a locked frequency).
  {
    const ComplexVector computed = out.multipliers;
    for (int k = 0; k < n; ++k) {
      if (computed(k).imag() == 0.0) continue;
      double nearest_other = std::numeric_limits<double>::infinity();
      for (int j = 0; j < n; ++j)
        if (j != k) nearest_other = std::min(nearest_other, std::abs(std::conj(computed(k)) - computed(j)));
      if (2 * std::abs(computed(k).imag()) < nearest_other) out.multipliers(k) = Complex(computed(k).real(), 0.0);
    }
  }
  for (int k = 0; k < n; ++k) out.principal_exponents(k) = std::log(out.multipliers(k)) / T;
  alignRepeatedEigenvectors(out.multipliers, out.S, T, system, &out.cyclic_right, &out.cyclic_left);
  out.segment_floquet_forms.assign(m, ComplexMatrix(n, n));
  for (int s = 0; s < m; ++s)
    for (int k = 0; k < n; ++k)
      out.segment_floquet_forms[s].col(k) =
          out.cyclic_right.col(k).segment(s * n, n) * std::exp(root_exponents(k) * (s * T / m));
  return out;
}

// The ratio of the smallest multiplier to the scale it is resolved against per segment (N-7).
constexpr double kSegmentTrigger = 1e-2;  // one segment: segment below this ratio
constexpr double kSegmentAim = 1e-1;      // the ratio aimed at per segment
constexpr double kSegmentAccept = 1e-2;   // a segmented pass below this is repeated with more
constexpr int kMaxSegments = 64;

// The size below which the integrator resolves an entry of Φ to its absolute tolerance, not its
// relative one (CVODES weighs an entry's error by rtol·|Φ_ij| + atol): atol/rtol. A multiplier is
// resolved to rtol relative to the larger of |Λ|max and this (N-7), so a period whose multipliers
// are all small is lost in atol however close they are to each other: the flapping blade at
// γ = 50, k_β = 100, μ = 1 (both |Λ| = 2.9e-9, Φ(T)'s entries a few hundred atol) gave Re λ
// −3.125005 for −3.125. At most 1: a segment starts from Φ = I, and entries of order 1 are the
// most that segments can present to the integrator.
double absoluteResolutionScale(const IntegratorOptions& integrator) {
  if (!(integrator.relative_tolerance > 0)) return 1.0;
  return std::min(1.0, integrator.absolute_tolerance / integrator.relative_tolerance);
}

// The ratio per segment of m segments, whose roots are the multipliers' m-th roots:
// |Λ|min^(1/m) / max(|Λ|max^(1/m), floor), `floor` the absolute resolution scale. With a floor
// of 0 and one segment, the ratio of the smallest multiplier to the largest.
double segmentRatio(const ComplexVector& multipliers, int m, double floor) {
  const double smallest = std::pow(multipliers.cwiseAbs().minCoeff(), 1.0 / m);
  const double scale = std::max(std::pow(multipliers.cwiseAbs().maxCoeff(), 1.0 / m), floor);
  return scale > 0 ? smallest / scale : 1.0;
}

// The smallest singular value of any segment's G_s over the absolute resolution scale: a
// segment's entries are resolved to atol too, and where the damping varies over the period the
// segments are far from the multipliers' m-th roots (the blade at γ = 50, k_β = 100, μ = 1 in
// three segments: G_0's singular values 3.4e-5 and 2.3e-7, G_2's 5.7 and 0.098, against
// |Λ|^{1/3} = 1.4e-3; Richardson differences' dλ/dμ was 7e-6 off). Infinite without a floor.
double segmentFloorRatio(const std::vector<Matrix>& segment_transitions, double floor) {
  if (!(floor > 0)) return std::numeric_limits<double>::infinity();
  double smallest = std::numeric_limits<double>::infinity();
  for (const Matrix& G : segment_transitions)
    smallest = std::min(smallest, Eigen::JacobiSVD<Matrix>(G).singularValues().minCoeff());
  return smallest / floor;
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

// The participations of every mode (normalized to sum 1): the mean over the samples of
// |L(ψ_j)u_k(ψ_j)| per coordinate, from u_k(ψ_j) = (Φ(ψ_j)S)_k e^(−λ_k ψ_j) (Eq. 13) as
// |(L(ψ_j)Φ(ψ_j)S)_k| e^(−Re λ_k ψ_j): one product per sample for all modes. `coordinates` is
// empty where the system measures participation in its own states (L = I). Computed the same way
// whether or not the modal matrices are kept, so a mode's label does not depend on whether
// derivatives were asked for.
std::vector<Vector> meanParticipations(const std::vector<Matrix>& coordinates, const std::vector<ComplexMatrix>& phiS,
                                       const ComplexVector& exponents, const std::vector<double>& azimuths, int N) {
  const Eigen::Index n = exponents.size();
  std::vector<Vector> sums(n, Vector::Zero(n));
  ComplexMatrix measured(n, n);
  for (int j = 0; j < N; ++j) {
    if (!coordinates.empty()) {
      measured.real().noalias() = coordinates[j] * phiS[j].real();
      measured.imag().noalias() = coordinates[j] * phiS[j].imag();
    } else {
      measured = phiS[j];
    }
    for (Eigen::Index k = 0; k < n; ++k)
      sums[k] += std::exp(-exponents(k).real() * azimuths[j]) * measured.col(k).cwiseAbs2().cwiseSqrt();  // |·| without hypot
  }
  for (Vector& sum : sums) {
    const double total = sum.sum();
    if (total > 0) sum /= total;
  }
  return sums;
}

// The eigenvalue of a time-invariant system's A that mode s (an eigenvector of Φ(T) = e^{AT} with
// principal exponent λ) is the eigenvector of: λ moved by the multiple of i·2π/T nearest its
// Rayleigh quotient sᴴAs/sᴴs (which is that eigenvalue for an eigenvector of A, as every mode's
// is once alignRepeatedEigenvectors has re-based the repeated multipliers).
Complex systemEigenvalue(const Matrix& A, const ComplexVector& s, Complex principal, double period) {
  const Complex quotient = (s.adjoint() * (A.cast<Complex>() * s))(0) / s.squaredNorm();
  const double omega = kTwoPi / period;
  return principal + kI * (std::round((quotient - principal).imag() / omega) * omega);
}

}  // namespace

ComplexMatrix inverseOfScaledColumns(const ComplexMatrix& F) {
  // The largest |entry| of each column (|·| is a hypot): a column's 2-norm squares its entries,
  // and e^{−99σ_s}² underflows too.
  Vector norm(F.cols());
  for (Eigen::Index k = 0; k < norm.size(); ++k) {
    norm(k) = F.col(k).cwiseAbs().maxCoeff();
    if (!(norm(k) > 0) || !std::isfinite(norm(k))) norm(k) = 1.0;  // nothing to scale (left as is)
  }
  ComplexMatrix inverse = ComplexMatrix(F * norm.cwiseInverse().asDiagonal()).inverse();
  for (Eigen::Index k = 0; k < norm.size(); ++k) inverse.row(k) /= norm(k);
  return inverse;
}

double distanceModuloHarmonics(Complex a, Complex b, double period, int* harmonic) {
  const double omega = kTwoPi / period;
  const Complex d = a - b;
  const double m = std::round(d.imag() / omega);
  if (harmonic) *harmonic = static_cast<int>(m);
  return std::abs(d - kI * (m * omega));
}

Complex phaseWeight(const EigenvectorNormalization& normalization, int j, int N) {
  return UnitRoots::of(N)(normalization.phase_harmonic, j);
}

std::vector<ComplexVector> normalizedPeriodicEigenvector(const FloquetAnalysis& analysis, int mode, Complex exponent,
                                                         int count, int period_nodes,
                                                         const EigenvectorNormalization& normalization) {
  const int n = analysis.dimension;
  Samples u(n, count);
  for (int j = 0; j < count; ++j) {
    const ComplexVector floquet_form = analysis.segment_floquet_forms[analysis.sample_segment[j]].col(mode);
    u.col(j).real() = analysis.phi[j] * floquet_form.real();
    u.col(j).imag() = analysis.phi[j] * floquet_form.imag();
    u.col(j) *= std::exp(-exponent * (analysis.period * j / (analysis.phi.size() - 1)));
  }
  normalizeEigenvector(u, analysis.period, period_nodes, normalization);
  std::vector<ComplexVector> columns(u.cols());
  for (Eigen::Index j = 0; j < u.cols(); ++j) columns[j] = u.col(j);
  return columns;
}

std::vector<int> matchModes(const FloquetAnalysis& reference, const FloquetAnalysis& other) {
  // Exponent distance (modulo i) divided by the overlap of the unit eigenvectors of Φ(T): roots
  // of a repeated multiplier are equally near in exponent, and only their eigenvectors tell
  // which is which (the free body's pitch and roll zeros).
  return matchNearest(static_cast<int>(reference.modes.size()), [&](int a, int b) {
    const double overlap = std::abs(reference.eigenvectors.col(a).normalized().dot(other.eigenvectors.col(b).normalized()));
    const double floor = 1e-14 * (1.0 + std::abs(reference.modes[a].exponent));
    return (distanceModuloHarmonics(other.modes[b].exponent, reference.modes[a].exponent, reference.period) + floor) /
           std::max(overlap, 1e-300);
  });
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

  // A time-invariant system's A: its eigenvectors are the basis of a repeated multiplier's
  // eigenspace (alignRepeatedEigenvectors), and each mode's eigenvalue of A is reported.
  std::unique_ptr<SystemEigen> system_eigen;
  Matrix A;
  if (system.isTimeInvariant()) {
    A.resize(n, n);
    system.systemMatrix(0.0, A);
    if (A.allFinite()) {
      const Eigen::EigenSolver<Matrix> eigen(A);
      if (eigen.info() == Eigen::Success) {
        system_eigen = std::make_unique<SystemEigen>();
        system_eigen->values = eigen.eigenvalues();
        system_eigen->vectors = eigen.eigenvectors();
      }
    }
  }

  std::shared_ptr<TransitionInterpolant> transition;
  if (options.modal_matrices && !system.azimuthallySmooth()) transition = std::make_shared<TransitionInterpolant>();
  TransitionMatrixHistory history = integrateTransitionMatrix(system, options.integrator, N, nullptr, transition.get());
  long rhs_evaluations = history.rhs_evaluations, steps = history.steps;
  Spectrum spectrum = periodSpectrum(history, T, system_eigen.get());
  // A multiplier far below the largest, or far below the size the absolute tolerance resolves,
  // is lost in Φ(T)'s integration error (N-7): the period is cut into segments, each integrated
  // from Φ = I, until every multiplier is resolved. The next pass takes the fewest segments (at
  // least twice as many) whose ratio, from the multipliers as computed, reaches kSegmentAim. One
  // segment is judged by its multipliers alone: Φ(T) of a double root is far from normal (the
  // critically damped hover blade's singular values 2.4e-2 and 1.5e-4 beside |Λ| = 1.9e-3), and
  // segments would take away the Jordan basis it needs (D-9).
  const double floor = absoluteResolutionScale(options.integrator);
  bool unresolved_roots = false;  // the last pass's cyclic roots were no orbits (UnresolvedCyclicRoots)
  for (int m = 1;;) {
    const bool resolved = !unresolved_roots &&
                          (m == 1 ? segmentRatio(spectrum.multipliers, 1, floor) >= kSegmentTrigger
                                  : segmentRatio(spectrum.multipliers, m, floor) >= kSegmentAccept &&
                                        segmentFloorRatio(history.segment_transitions, floor) >= kSegmentAccept);
    if (resolved || m == kMaxSegments) break;
    int next = 2 * m;
    // The multipliers the aim is computed from are those of the last pass that gave them.
    while (!unresolved_roots && next < kMaxSegments && !(segmentRatio(spectrum.multipliers, next, floor) >= kSegmentAim))
      ++next;
    m = std::min(kMaxSegments, next);
    history = integrateTransitionMatrix(system, options.integrator, N, nullptr, transition.get(), m);
    rhs_evaluations += history.rhs_evaluations;
    steps += history.steps;
    try {
      spectrum = periodSpectrum(history, T, system_eigen.get());
      unresolved_roots = false;
    } catch (const UnresolvedCyclicRoots&) {
      if (m == kMaxSegments) throw;
      unresolved_roots = true;
    }
  }
  const int segments = static_cast<int>(history.segment_transitions.size());

  FloquetAnalysis result;
  result.dimension = n;
  result.period = T;
  result.monodromy = history.segment_transitions.back();
  for (int s = segments - 2; s >= 0; --s) result.monodromy = result.monodromy * history.segment_transitions[s];
  result.azimuths.assign(history.azimuths.begin(), history.azimuths.end() - 1);
  result.integrator = options.integrator;
  result.transition = std::move(transition);
  result.diagnostics.rhs_evaluations = rhs_evaluations;
  result.diagnostics.steps = steps;
  result.diagnostics.segments = segments;

  const ComplexVector& multipliers = spectrum.multipliers;
  const ComplexMatrix& S = spectrum.S;

  // Φ(ψ_j)S once per node, as two real products (of Φ(ψ_j, σ_s) and Φ(σ_s)S): every periodic
  // eigenvector is a column of it times e^(−λψ_j) (Eq. 13), on any branch.
  std::vector<ComplexMatrix> phiS(history.phi.size(), ComplexMatrix(n, n));
  {
    std::vector<Matrix> F_re, F_im;
    for (const auto& F : spectrum.segment_floquet_forms) F_re.push_back(F.real()), F_im.push_back(F.imag());
    for (size_t j = 0; j < history.phi.size(); ++j) {
      const int s = history.sample_segment[j];
      phiS[j].real().noalias() = history.phi[j] * F_re[s];
      phiS[j].imag().noalias() = history.phi[j] * F_im[s];
    }
  }
  auto eigenvectorSamples = [&](int column, Complex exponent, int count) {
    Samples u(n, count);
    for (int j = 0; j < count; ++j) u.col(j) = phiS[j].col(column) * std::exp(-exponent * history.azimuths[j]);
    return u;
  };

  // Exponents on the principal branch and the labels (from the participations, which do not depend
  // on the branch), then the chosen branch (Eq. 11), measured in the states the label names.
  std::vector<FloquetMode> modes(n);
  std::vector<Samples> principal(n);
  std::vector<PrincipalSpectra> spectra(n);  // of the principal samples, kept for the phase references
  std::vector<Matrix> participation_coordinates(N);  // L(ψ_j): the same for every mode
  for (int j = 0; j < N; ++j)
    if (!system.participationCoordinates(history.azimuths[j], participation_coordinates[j])) {
      participation_coordinates.clear();
      break;
    }
  for (int k = 0; k < n; ++k) {
    FloquetMode& mode = modes[k];
    mode.multiplier = multipliers(k);
    mode.principal_exponent = spectrum.principal_exponents(k);
    mode.real_multiplier = std::abs(mode.multiplier.imag()) <= 1e-14 * std::abs(mode.multiplier);
    principal[k] = eigenvectorSamples(k, mode.principal_exponent, N);
  }
  {
    const std::vector<Vector> participations =
        meanParticipations(participation_coordinates, phiS, spectrum.principal_exponents, history.azimuths, N);
    for (int k = 0; k < n; ++k) modes[k].participation = participations[k];
  }
  {
    std::vector<Vector> participations;
    for (const auto& mode : modes) participations.push_back(mode.participation);
    const auto labels = system.modeLabels(participations, pairPartners(modes, S));
    for (int k = 0; k < n; ++k) modes[k].label = labels[k];
  }
  const std::vector<int> harmonic_states = harmonicStates(system);
  // The rates u' = (A(ψ) − λ_p)u at the samples, which unfold a dominant bin onto the harmonic it
  // holds (unfoldedHarmonic). A displacement q of a second-order model has the state q_dot as its
  // derivative (M-1), so u'_q = u_{q_dot} − λ_p u_q needs no A; other states take A(ψ_j)Φ(ψ_j)S
  // (A once for a time-invariant system): the trimmed forward-flight blade's A at 128 azimuths
  // cost a third of its analysis.
  const std::vector<std::string> names = system.stateNames();
  auto partnerOf = [&](int state) {
    const auto it = std::find(names.begin(), names.end(), names[state] + "_dot");
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  };
  std::vector<ComplexMatrix> APhiS;
  auto systemTimesSamples = [&] {
    if (!APhiS.empty()) return;
    Matrix Aj(n, n);
    APhiS.reserve(N);
    for (int j = 0; j < N; ++j) {
      if (j == 0 || !system.isTimeInvariant()) system.systemMatrix(history.azimuths[j], Aj);
      ComplexMatrix product(n, n);
      product.real().noalias() = Aj * phiS[j].real();
      product.imag().noalias() = Aj * phiS[j].imag();
      APhiS.push_back(std::move(product));
    }
  };
  for (int k = 0; k < n; ++k) {
    FloquetMode& mode = modes[k];
    if (options.branch == BranchRule::Dominant) {
      const std::vector<int> states = branchStates(system, mode.label, spectra[k], principal[k], N, harmonic_states);
      const int bin = dominantHarmonic(spectra[k], principal[k], states, N, &mode.dominant_harmonic_fraction);
      const Complex lambda = mode.principal_exponent;
      Samples rate = Samples::Zero(n, N);
      std::vector<int> partners;
      for (int state : states) partners.push_back(partnerOf(state));
      if (std::find(partners.begin(), partners.end(), -1) == partners.end()) {
        for (size_t i = 0; i < states.size(); ++i)
          rate.row(states[i]) = principal[k].row(partners[i]) - lambda * principal[k].row(states[i]);
      } else {
        systemTimesSamples();
        for (int j = 0; j < N; ++j)
          rate.col(j) = APhiS[j].col(k) * std::exp(-lambda * history.azimuths[j]) - lambda * principal[k].col(j);
      }
      mode.branch_shift = unfoldedHarmonic(principal[k], rate, states, N, bin, omega);
    }
    mode.exponent = mode.principal_exponent + kI * (mode.branch_shift * omega);
    if (system_eigen) mode.system_eigenvalue = systemEigenvalue(A, S.col(k), mode.principal_exponent, T);
  }
  principal.clear();

  // Sort: |Im λ| descending, +Im before −Im, then Re descending; equal exponents (a repeated
  // root, e.g. the free body's pitch and roll zeros) by the state their eigenvector is
  // concentrated on (alignRepeatedEigenvectors), so that the order does not depend on the
  // eigensolver's: compared on round-off (0 against −3.5e-17) the hover rotor-body's body pitch
  // and roll modes came in one order at N = 16 azimuth samples and in the other at N = 32.
  std::vector<int> dominant_state(n);
  for (int k = 0; k < n; ++k) S.col(k).cwiseAbs().maxCoeff(&dominant_state[k]);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    const Complex la = modes[a].exponent, lb = modes[b].exponent;
    const double tol = 1e-9 * (1.0 + std::abs(la) + std::abs(lb));
    if (std::abs(std::abs(la.imag()) - std::abs(lb.imag())) > tol)
      return std::abs(la.imag()) > std::abs(lb.imag());
    if (std::abs(la.imag() - lb.imag()) > tol) return la.imag() > lb.imag();
    if (std::abs(la.real() - lb.real()) > tol) return la.real() > lb.real();
    return dominant_state[a] < dominant_state[b];
  });
  result.eigenvectors.resize(n, n);
  result.segment_starts = history.segment_starts;
  result.sample_segment = history.sample_segment;
  result.segment_floquet_forms.assign(segments, ComplexMatrix(n, n));
  if (segments > 1) {
    result.cyclic_right.resize(n * segments, n);
    result.cyclic_left.resize(n, n * segments);
  }
  for (int k = 0; k < n; ++k) {
    for (int s = 0; s < segments; ++s) result.segment_floquet_forms[s].col(k) = spectrum.segment_floquet_forms[s].col(order[k]);
    if (segments > 1) {
      result.cyclic_right.col(k) = spectrum.cyclic_right.col(order[k]);
      result.cyclic_left.row(k) = spectrum.cyclic_left.row(order[k]);
    }
    result.modes.push_back(modes[order[k]]);
    result.eigenvectors.col(k) = S.col(order[k]);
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

  // The modal matrices are formed for the periodic condition numbers (N-8) too (a few products and
  // real LUs per sample), and kept only if asked for.
  result.diagnostics.normalization_quadrature = NAN;  // measured on U below, if it is formed
  if (options.modal_matrices || options.periodic_conditioning) {
    result.diagnostics.normalization_quadrature = 0;
    const std::vector<std::string> state_names = system.stateNames();
    result.U.assign(N, ComplexMatrix(n, n));
    result.V.resize(N);
    double residual = 0.0, largest = 0.0;
    std::vector<Complex> scale(n);
    for (int k = 0; k < n; ++k) {
      FloquetMode& mode = result.modes[k];
      // Samples 0..T (N+1) to measure periodicity; U keeps the first N.
      Samples u = eigenvectorSamples(order[k], mode.exponent, N + 1);
      double transpose_ratio = 0;
      mode.normalization =
          chooseNormalization(u, N, options.normalization, &transpose_ratio, &spectra[order[k]], mode.branch_shift);
      if (options.normalization == NormalizationRule::Equation28 &&
          mode.normalization.kind == EigenvectorNormalization::Kind::Hermitian) {
        std::ostringstream note;
        note << std::setprecision(2) << "mode " << k << " (" << mode.label << "): Eq. 28 is degenerate, |∫uᵀu| = "
             << transpose_ratio << " ∫uᴴu (below " << kDegenerateTranspose
             << "), so its scale would be round-off; normalized Hermitian instead (∫uᴴu = 1, the harmonic "
             << mode.normalization.phase_harmonic << " coefficient of " << state_names[mode.normalization.phase_state]
             << " real positive), as the automatic rule does";
        result.notes.push_back(note.str());
      }
      scale[k] = normalizeEigenvector(u, T, N, mode.normalization);
      const double quadrature = normalizationQuadratureError(u, N, mode.normalization);
      result.diagnostics.normalization_quadrature = std::isnan(quadrature) || std::isnan(result.diagnostics.normalization_quadrature)
                                                        ? NAN
                                                        : std::max(result.diagnostics.normalization_quadrature, quadrature);
      for (int j = 0; j < N; ++j) result.U[j].col(k) = u.col(j);
      largest = std::max(largest, u.leftCols(N).colwise().norm().maxCoeff());
      residual = std::max(residual, (u.col(N) - u.col(0)).norm());
    }
    result.diagnostics.periodicity_residual = largest > 0 ? residual / largest : 0.0;
    // V(ψ_j) = U(ψ_j)^(−T) with U(ψ_j) = Φ(ψ_j, σ_s) F_s D_j, F_s = Φ(σ_s)S, D_j = diag(c_k e^(−λ_k ψ_j)):
    // V(ψ_j) = Φ(ψ_j, σ_s)^(−T) F_s^(−T) D_j^(−1), from a real LU of Φ(ψ_j, σ_s) and F_s⁻¹ computed
    // once per segment (F_0 = S: W).
    std::vector<Matrix> Wt(segments, Matrix(n, 2 * n));  // [Re F_s⁻ᵀ, Im F_s⁻ᵀ]: one solve for both parts
    for (int s = 0; s < segments; ++s) {
      const ComplexMatrix inverse = s == 0 ? W : inverseOfScaledColumns(result.segment_floquet_forms[s]);
      Wt[s] << inverse.transpose().real(), inverse.transpose().imag();
    }
    Matrix X(n, 2 * n);
    Eigen::PartialPivLU<Matrix> lu(n);
    Matrix phi_t(n, n);
    for (int j = 0; j < N; ++j) {
      phi_t = history.phi[j].transpose();
      lu.compute(phi_t);
      X.noalias() = lu.solve(Wt[history.sample_segment[j]]);
      ComplexMatrix& V = result.V[j];
      V.resize(n, n);
      for (int k = 0; k < n; ++k) {
        const Complex inverse_d = 1.0 / (scale[k] * std::exp(-result.modes[k].exponent * history.azimuths[j]));
        for (int r = 0; r < n; ++r) V(r, k) = Complex(X(r, k), X(r, n + k)) * inverse_d;
      }
    }
    for (int k = 0; k < n; ++k) {
      double largest_u = 0, largest_v = 0, pointwise = 0;
      for (int j = 0; j < N; ++j) {
        const double u = result.U[j].col(k).norm(), v = result.V[j].col(k).norm();
        largest_u = std::max(largest_u, u);
        largest_v = std::max(largest_v, v);
        pointwise = std::max(pointwise, u * v);
      }
      FloquetMode& mode = result.modes[k];
      mode.periodic_condition_number = largest_u * largest_v;  // v_kᵀu_k = 1 at every sample
      mode.eigenvector_range = mode.periodic_condition_number / pointwise;
      if (!std::isfinite(mode.periodic_condition_number)) mode.periodic_condition_number = INFINITY;
      if (!std::isfinite(mode.eigenvector_range)) mode.eigenvector_range = INFINITY;
      result.diagnostics.max_periodic_condition_number =
          std::max(result.diagnostics.max_periodic_condition_number, mode.periodic_condition_number);
      result.diagnostics.max_eigenvector_range = std::max(result.diagnostics.max_eigenvector_range, mode.eigenvector_range);
    }
    if (!options.modal_matrices) result.U.clear(), result.V.clear();
  }
  for (const std::string& note : system.modelNotes()) result.notes.push_back(note);
  result.phi = std::move(history.phi);
  result.diagnostics.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace rotorsens
