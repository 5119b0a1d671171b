#include "rotorsens/floquet_sensitivity.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include <unsupported/Eigen/FFT>

namespace rotorsens {
namespace {

using Clock = std::chrono::steady_clock;
const Complex kI(0.0, 1.0);

void requireModalMatrices(const FloquetAnalysis& analysis) {
  if (analysis.U.empty())
    throw std::invalid_argument("adjoint sensitivities need a Floquet analysis with modal matrices");
}

// G_i(ψ_j) = V(ψ_j)ᵀ ∂A/∂p_i(ψ_j) U(ψ_j): the forcing of Eqs. 24 and 27a, for every node j.
std::vector<std::vector<ComplexMatrix>> modalForcing(const PeriodicSystem& system,
                                                     const FloquetAnalysis& analysis,
                                                     const ParameterSelection& parameters) {
  const int N = static_cast<int>(analysis.azimuths.size());
  std::vector<std::vector<ComplexMatrix>> G(parameters.size(), std::vector<ComplexMatrix>(N));
  Matrix A;
  std::vector<Matrix> dA;
  for (int j = 0; j < N; ++j) {
    system.systemMatrixDerivatives(analysis.azimuths[j], parameters.indices, A, dA);
    for (int i = 0; i < parameters.size(); ++i)
      G[i][j] = analysis.V[j].transpose() * (dA[i].cast<Complex>() * analysis.U[j]);
  }
  return G;
}

}  // namespace

ExponentSensitivity adjointExponentSensitivity(const PeriodicSystem& system,
                                               const FloquetAnalysis& analysis,
                                               const ParameterSelection& parameters) {
  requireModalMatrices(analysis);
  const auto start = Clock::now();
  const int n = analysis.dimension;
  const int N = static_cast<int>(analysis.azimuths.size());
  const int P = parameters.size();

  ExponentSensitivity out;
  out.method = SensitivityMethod::Adjoint;
  out.parameters = parameters.names;
  // Repeated multipliers: the full cluster block of (1/T)∫VᵀA′U is needed, not only its
  // diagonal; its entries are accumulated in the same pass over the nodes.
  const auto clusters = repeatedMultiplierClusters(analysis);
  std::vector<std::vector<ComplexMatrix>> blocks(clusters.size()), previous_blocks;
  for (size_t c = 0; c < clusters.size(); ++c) {
    const int m = static_cast<int>(clusters[c].size());
    blocks[c].assign(P, ComplexMatrix::Zero(m, m));
  }
  Matrix A;
  std::vector<Matrix> dA;
  ComplexMatrix dAU(n, n);
  Matrix U_re(n, n), U_im(n, n);
  ComplexMatrix sum = ComplexMatrix::Zero(n, P);
  Vector magnitude = Vector::Zero(P);  // Σ_j max_k |integrand|: the size round-off is relative to
  auto addNode = [&](int j) {
    system.systemMatrixDerivatives(analysis.azimuths[j], parameters.indices, A, dA);
    U_re = analysis.U[j].real();
    U_im = analysis.U[j].imag();
    const ComplexMatrix& V = analysis.V[j];
    for (int i = 0; i < P; ++i) {
      // Real ∂A/∂p times complex U as two real products (no complex cast per parameter).
      dAU.real().noalias() = dA[i] * U_re;
      dAU.imag().noalias() = dA[i] * U_im;
      // v_kᵀ (∂A/∂p) u_k: plain transpose (Eq. 24).
      double largest = 0;
      for (int k = 0; k < n; ++k) {
        const Complex integrand = V.col(k).cwiseProduct(dAU.col(k)).sum();
        sum(k, i) += integrand;
        largest = std::max(largest, std::abs(integrand));
      }
      magnitude(i) += largest;
      for (size_t c = 0; c < clusters.size(); ++c)
        for (size_t a = 0; a < clusters[c].size(); ++a)
          for (size_t b = 0; b < clusters[c].size(); ++b)
            blocks[c][i](a, b) += V.col(clusters[c][a]).cwiseProduct(dAU.col(clusters[c][b])).sum();
    }
  };
  // (1/T)∫₀ᵀ f dψ by the periodic trapezoid rule, which converges exponentially for a smooth
  // periodic integrand: nested node sets M = 16, 32, …, N (every N/M-th node; each level adds
  // the nodes between the previous ones), stopping once two levels agree to
  // kAdjointQuadratureTolerance. The forward-flight integrand (reverse flow: only algebraically
  // smooth) needs all N; the hover rotor-body's converges at 32.
  int stride = 1;
  while (N % (2 * stride) == 0 && N / (2 * stride) >= std::min(16, N / 2)) stride *= 2;
  for (int j = 0; j < N; j += stride) addNode(j);
  int nodes = N / stride;
  ComplexMatrix estimate = sum / double(nodes);
  auto blockEstimates = [&] {
    std::vector<std::vector<ComplexMatrix>> scaled = blocks;
    for (auto& per_parameter : scaled)
      for (auto& block : per_parameter) block /= double(nodes);
    return scaled;
  };
  std::vector<std::vector<ComplexMatrix>> block_estimate = blockEstimates();
  double change = NAN;  // no second level to compare with (N odd or too small)
  while (stride > 1) {
    stride /= 2;
    for (int j = stride; j < N; j += 2 * stride) addNode(j);
    nodes *= 2;
    const ComplexMatrix refined = sum / double(nodes);
    const auto refined_blocks = blockEstimates();
    // Relative to each parameter's own size (a parameter in large units has small derivatives):
    // its largest derivative, or the integrand's mean magnitude where the integral cancels to
    // round-off (a derivative that vanishes by symmetry).
    change = 0;
    for (int i = 0; i < P; ++i) {
      double scale = std::max(refined.col(i).cwiseAbs().maxCoeff(), magnitude(i) / nodes);
      for (const auto& per_parameter : refined_blocks) scale = std::max(scale, per_parameter[i].cwiseAbs().maxCoeff());
      double difference = (refined.col(i) - estimate.col(i)).cwiseAbs().maxCoeff();
      for (size_t c = 0; c < blocks.size(); ++c)
        difference = std::max(difference, (refined_blocks[c][i] - block_estimate[c][i]).cwiseAbs().maxCoeff());
      if (difference > 0) change = std::max(change, difference / scale);
    }
    estimate = refined;
    block_estimate = refined_blocks;
    if (change <= kAdjointQuadratureTolerance) break;
  }
  out.d_exponent = estimate;
  out.quadrature_error = change;
  out.quadrature_nodes = nodes;
  out.rhs_evaluations = nodes;  // one AD evaluation of A and ∂A/∂p per node
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (int i = 0; i < P; ++i) applyDegenerateBlock(clusters[c], block_estimate[c][i], out.d_exponent, i);
    out.notes.push_back(degenerateClusterNote(clusters[c]));
  }
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

EigenvectorSensitivity adjointEigenvectorSensitivity(const PeriodicSystem& system,
                                                     const FloquetAnalysis& analysis,
                                                     const ParameterSelection& parameters,
                                                     EigenvectorDiagonal diagonal) {
  requireModalMatrices(analysis);
  const auto start = Clock::now();
  const int n = analysis.dimension;
  const int N = static_cast<int>(analysis.azimuths.size());
  const int P = parameters.size();
  const double omega = kTwoPi / analysis.period;

  EigenvectorSensitivity out;
  out.method = SensitivityMethod::Adjoint;
  out.parameters = parameters.names;
  out.available.assign(n, true);
  out.unavailable_reason.assign(n, "");
  for (const auto& pair : analysis.locked_pairs)
    for (int mode : {pair.first, pair.second}) {
      const int other = mode == pair.first ? pair.second : pair.first;
      std::ostringstream why;
      why << (pair.harmonic == 0 ? "repeated root with mode " : "frequency-locked with mode ")
          << other << " (exponents differ by " << pair.harmonic << "i per rev, to "
          << pair.distance << "): Eq. 27a has no unique periodic solution";
      out.available[mode] = false;
      if (out.unavailable_reason[mode].empty()) out.unavailable_reason[mode] = why.str();
    }

  const auto G = modalForcing(system, analysis, parameters);
  Eigen::FFT<double> fft;
  std::vector<Complex> series(N), spectrum(N);
  auto harmonic = [N](int q) { return q < (N + 1) / 2 ? q : q - N; };

  out.dU.assign(P, std::vector<ComplexMatrix>(N, ComplexMatrix::Zero(n, n)));
  for (int i = 0; i < P; ++i) {
    std::vector<ComplexMatrix> eta(N, ComplexMatrix::Zero(n, n));  // dη/dp at the nodes
    for (int k = 0; k < n; ++k) {
      if (!out.available[k]) continue;
      const Complex lambda_k = analysis.modes[k].exponent;
      for (int r = 0; r < n; ++r) {
        for (int j = 0; j < N; ++j) series[j] = G[i][j](r, k);
        fft.fwd(spectrum, series);
        if (r == k) {
          // dη_kk' = g_kk − λ′_k (Eq. 22a), and the mean of g_kk is λ′_k (Eq. 24): integrate the
          // zero-mean part harmonic by harmonic; the constant is set by Eq. 29 below.
          spectrum[0] = 0.0;
          for (int q = 1; q < N; ++q)
            spectrum[q] = diagonal == EigenvectorDiagonal::Exact
                              ? spectrum[q] / (kI * (harmonic(q) * omega))
                              : Complex(0.0);
        } else {
          // Periodic solution of dη_rk' + (λ_k − λ_r) dη_rk = g_rk (Eq. 27a) harmonic by harmonic.
          const Complex shift = lambda_k - analysis.modes[r].exponent;
          for (int q = 0; q < N; ++q) spectrum[q] /= kI * (harmonic(q) * omega) + shift;
        }
        fft.inv(series, spectrum);
        for (int j = 0; j < N; ++j) eta[j](r, k) = series[j];
      }
      // The constant part c of dη_kk keeps the normalization: for Eq. 28, ∫ u_kᵀ δu_k = 0
      // (Eq. 29/30, divided by ∫u_kᵀu_k: ERRATA 9); for the Hermitian one, Re ∫ u_kᴴ δu_k = 0 and
      // Im of the phase state's mean of δu_k = 0.
      const EigenvectorNormalization& normalization = analysis.modes[k].normalization;
      Complex c;
      if (normalization.kind == EigenvectorNormalization::Kind::Transpose) {
        Complex projection = 0.0, norm = 0.0;
        for (int j = 0; j < N; ++j) {
          const ComplexVector du = analysis.U[j] * eta[j].col(k);
          projection += analysis.U[j].col(k).cwiseProduct(du).sum();
          norm += analysis.U[j].col(k).cwiseProduct(analysis.U[j].col(k)).sum();
        }
        c = -projection / norm;
      } else {
        Complex projection = 0.0, phase_shift = 0.0;
        double norm = 0.0, phase_mean = 0.0;
        for (int j = 0; j < N; ++j) {
          const ComplexVector du = analysis.U[j] * eta[j].col(k);
          projection += analysis.U[j].col(k).dot(du);
          norm += analysis.U[j].col(k).squaredNorm();
          phase_shift += du(normalization.phase_state);
          phase_mean += analysis.U[j](normalization.phase_state, k).real();
        }
        c = Complex(-projection.real() / norm, -phase_shift.imag() / phase_mean);
      }
      for (int j = 0; j < N; ++j) eta[j](k, k) += c;
    }
    for (int j = 0; j < N; ++j) out.dU[i][j] = analysis.U[j] * eta[j];  // Eq. 31
  }
  out.rhs_evaluations = N;
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

}  // namespace rotorsens
