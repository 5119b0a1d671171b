#include "rotorsens/floquet_sensitivity.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <unsupported/Eigen/FFT>

#include "rotorsens/gauss_kronrod.hpp"
#include "rotorsens/transition_matrix.hpp"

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

// What Eq. 24 integrates: v_kᵀ(∂A/∂p_i)u_k for every mode k and parameter i, and for each
// repeated-multiplier cluster its whole block V_cᵀ(∂A/∂p_i)U_c (degenerate perturbation theory
// needs more than the diagonal).
struct ModalIntegrals {
  ComplexMatrix diagonal;                          // modes × parameters
  std::vector<std::vector<ComplexMatrix>> blocks;  // [cluster][parameter]

  ModalIntegrals(int n, int P, const std::vector<std::vector<int>>& clusters)
      : diagonal(ComplexMatrix::Zero(n, P)), blocks(clusters.size()) {
    for (size_t c = 0; c < clusters.size(); ++c) {
      const int m = static_cast<int>(clusters[c].size());
      blocks[c].assign(P, ComplexMatrix::Zero(m, m));
    }
  }
  void setZero() {
    diagonal.setZero();
    for (auto& per_parameter : blocks)
      for (auto& block : per_parameter) block.setZero();
  }
  void addScaled(const ModalIntegrals& other, double factor) {
    diagonal += factor * other.diagonal;
    for (size_t c = 0; c < blocks.size(); ++c)
      for (size_t i = 0; i < blocks[c].size(); ++i) blocks[c][i] += factor * other.blocks[c][i];
  }
  ModalIntegrals& operator+=(const ModalIntegrals& other) {
    addScaled(other, 1.0);
    return *this;
  }
  ModalIntegrals scaled(double factor) const {
    ModalIntegrals out = *this;
    out.diagonal *= factor;
    for (auto& per_parameter : out.blocks)
      for (auto& block : per_parameter) block *= factor;
    return out;
  }
  // Per parameter, the largest entry of |this − other| (other == nullptr: of |this|).
  Vector largestEntry(const ModalIntegrals* other = nullptr) const {
    const int P = static_cast<int>(diagonal.cols());
    Vector out(P);
    for (int i = 0; i < P; ++i) {
      double largest = other ? (diagonal.col(i) - other->diagonal.col(i)).cwiseAbs().maxCoeff()
                             : diagonal.col(i).cwiseAbs().maxCoeff();
      for (size_t c = 0; c < blocks.size(); ++c)
        largest = std::max(largest, other ? (blocks[c][i] - other->blocks[c][i]).cwiseAbs().maxCoeff()
                                          : blocks[c][i].cwiseAbs().maxCoeff());
      out(i) = largest;
    }
    return out;
  }
};

// Eq. 24's integrand at one azimuth, from the modal matrices there: one AD evaluation of A and
// ∂A/∂p, then the products for every parameter.
class Eq24Integrand {
 public:
  Eq24Integrand(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                const ParameterSelection& parameters, const std::vector<std::vector<int>>& clusters)
      : system_(system), parameters_(parameters), clusters_(clusters), n_(system.dimension()),
        omega_(kTwoPi / analysis.period), dAU_(n_, n_), U_re_(n_, n_), U_im_(n_, n_) {
    // A cluster's exponents may differ by i·m·2π/T (a repeated multiplier on different
    // branches). Its block is W_c Φ⁻¹A′Φ S_c = e^{−λ_aψ} v_aᵀA′u_b e^{λ_bψ}: the entry (a, b)
    // carries e^{i m_ab ωψ} with λ_b − λ_a ≈ i m_ab ω (kept exactly periodic).
    for (const auto& cluster : clusters) {
      const int m = static_cast<int>(cluster.size());
      Eigen::MatrixXi harmonics(m, m);
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b)
          distanceModuloHarmonics(analysis.modes[cluster[b]].exponent, analysis.modes[cluster[a]].exponent,
                                  analysis.period, &harmonics(a, b));
      harmonics_.push_back(harmonics);
    }
  }

  // into += weight · integrand(ψ); `magnitude`, if given, += weight · max_k |v_kᵀA′_iu_k| per parameter.
  void add(double psi, const ComplexMatrix& U, const ComplexMatrix& V, double weight,
           ModalIntegrals& into, Vector* magnitude = nullptr) {
    system_.systemMatrixDerivatives(psi, parameters_.indices, A_, dA_);
    U_re_ = U.real();
    U_im_ = U.imag();
    for (int i = 0; i < parameters_.size(); ++i) {
      // Real ∂A/∂p times complex U as two real products (no complex cast per parameter).
      dAU_.real().noalias() = dA_[i] * U_re_;
      dAU_.imag().noalias() = dA_[i] * U_im_;
      // v_kᵀ (∂A/∂p) u_k: plain transpose (Eq. 24).
      double largest = 0;
      for (int k = 0; k < n_; ++k) {
        const Complex integrand = V.col(k).cwiseProduct(dAU_.col(k)).sum();
        into.diagonal(k, i) += weight * integrand;
        largest = std::max(largest, std::abs(integrand));
      }
      if (magnitude) (*magnitude)(i) += weight * largest;
      for (size_t c = 0; c < clusters_.size(); ++c)
        for (size_t a = 0; a < clusters_[c].size(); ++a)
          for (size_t b = 0; b < clusters_[c].size(); ++b) {
            const Complex entry = V.col(clusters_[c][a]).cwiseProduct(dAU_.col(clusters_[c][b])).sum();
            const int m = harmonics_[c](a, b);
            into.blocks[c][i](a, b) += weight * (m == 0 ? entry : entry * std::polar(1.0, m * omega_ * psi));
          }
    }
  }

 private:
  const PeriodicSystem& system_;
  const ParameterSelection& parameters_;
  const std::vector<std::vector<int>>& clusters_;
  int n_;
  double omega_;
  std::vector<Eigen::MatrixXi> harmonics_;  // per cluster: m_ab
  Matrix A_;
  std::vector<Matrix> dA_;
  ComplexMatrix dAU_;
  Matrix U_re_, U_im_;
};

// Eq. 24 on adaptive panels, for integrands the trapezoid rule on the analysis's nodes does not
// resolve (reverse flow, docs/models.md N-5). Each panel carries a Gauss–Kronrod rule; its
// difference from the embedded Gauss rule is the Gauss rule's error, so the Kronrod result's is
// far below it. The worst panel is bisected until the summed differences, relative to each
// parameter's size, reach the tolerance. The modal matrices at a node are those of the samples,
// U(ψ) = Φ(ψ) U(0) e^(−Λψ) (Eq. 13), V(ψ) = Φ(ψ)^(−T) V(0) e^(Λψ) (Eq. 20), with Φ(ψ) from the
// polynomials of the analysis's CVODES steps (transition_interpolant.hpp): kept by the analysis
// of a system that is not azimuthally smooth, else the integration is repeated once to get them
// (analyses that never need panels do not pay for keeping them).
class AdaptivePanels {
 public:
  using Rule = GaussKronrodRule<kAdjointPanelGaussNodes>;

  struct Panel {
    double begin, end;
    ModalIntegrals high;  // the integral over the panel by the Kronrod rule
    Vector error;         // per parameter: the largest entry of |Kronrod − Gauss|
    Vector magnitude;     // per parameter: ∫ max_k |integrand| over the panel (Kronrod rule)
  };

  AdaptivePanels(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                 const ParameterSelection& parameters, const std::vector<std::vector<int>>& clusters)
      : analysis_(analysis), parameters_(parameters), clusters_(clusters),
        integrand_(system, analysis, parameters, clusters), transition_(analysis.transition) {
    if (!transition_) {
      auto repeated = std::make_shared<TransitionInterpolant>();
      integration_rhs_ = integrateTransitionMatrix(system, analysis.integrator, static_cast<int>(analysis.azimuths.size()),
                                                   nullptr, repeated.get())
                             .rhs_evaluations;
      transition_ = std::move(repeated);
    }
  }

  // The panel [begin, end].
  Panel evaluate(double begin, double end) {
    const int n = analysis_.dimension, P = parameters_.size();
    const Rule& rule = gaussKronrod<kAdjointPanelGaussNodes>();
    Panel panel{begin, end, ModalIntegrals(n, P, clusters_), Vector(), Vector::Zero(P)};
    ModalIntegrals low(n, P, clusters_);
    const ComplexMatrix& U_0 = analysis_.U.front();
    const ComplexMatrix& V_0 = analysis_.V.front();
    ComplexMatrix U(n, n), V(n, n), V_grown(n, n);
    ModalIntegrals value(n, P, clusters_);  // the integrand at one node
    Vector largest(P);
    const double middle = 0.5 * (begin + end), half = 0.5 * (end - begin);
    for (int g = 0; g < Rule::size; ++g) {
      const double psi = middle + half * rule.node[g];
      const Matrix phi = (*transition_)(psi);
      for (int k = 0; k < n; ++k) {
        const Complex decay = std::exp(-analysis_.modes[k].exponent * psi);
        U.col(k) = (phi * U_0.col(k).real() + kI * (phi * U_0.col(k).imag())) * decay;
        V_grown.col(k) = V_0.col(k) / decay;
      }
      const Eigen::PartialPivLU<Matrix> lu(phi.transpose());
      V.real() = lu.solve(Matrix(V_grown.real()));
      V.imag() = lu.solve(Matrix(V_grown.imag()));
      value.setZero();
      largest.setZero();
      integrand_.add(psi, U, V, 1.0, value, &largest);
      panel.high.addScaled(value, half * rule.weight[g]);
      low.addScaled(value, half * rule.gauss_weight[g]);
      panel.magnitude += half * rule.weight[g] * largest;
    }
    panel.error = panel.high.largestEntry(&low);
    nodes_ += Rule::size;
    return panel;
  }

  int nodes() const { return nodes_; }
  long integrationEvaluations() const { return integration_rhs_; }

 private:
  const FloquetAnalysis& analysis_;
  const ParameterSelection& parameters_;
  const std::vector<std::vector<int>>& clusters_;
  Eq24Integrand integrand_;
  std::shared_ptr<const TransitionInterpolant> transition_;
  long integration_rhs_ = 0;  // of the repeated integration, if the analysis did not keep Φ
  int nodes_ = 0;
};

// The parameter's size that quadrature errors are relative to (a parameter in large units has
// small derivatives): its largest derivative, or the integrand's mean magnitude where the
// integral cancels to round-off (a derivative that vanishes by symmetry).
Vector parameterSizes(const ModalIntegrals& estimate, const Vector& mean_magnitude) {
  return estimate.largestEntry().cwiseMax(mean_magnitude).cwiseMax(1e-300);
}

double largestRelative(const Vector& error, const Vector& size) {
  return error.size() == 0 ? 0.0 : error.cwiseQuotient(size).maxCoeff();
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
  const auto clusters = repeatedMultiplierClusters(analysis);
  Eq24Integrand integrand(system, analysis, parameters, clusters);
  ModalIntegrals sum(n, P, clusters);
  Vector magnitude = Vector::Zero(P);  // Σ_j max_k |integrand|: the size round-off is relative to
  auto addNode = [&](int j) { integrand.add(analysis.azimuths[j], analysis.U[j], analysis.V[j], 1.0, sum, &magnitude); };
  // (1/T)∫₀ᵀ f dψ by the periodic trapezoid rule, which converges exponentially for a smooth
  // periodic integrand: nested node sets M = 16, 32, …, N (every N/M-th node; each level adds
  // the nodes between the previous ones), stopping once two levels agree to
  // kAdjointQuadratureTolerance. The hover rotor-body's converges at 32. A smooth integrand
  // converges long before kAdjointTrapezoidMaxNodes; one that has not is left to the panels,
  // and so is an N whose coarsest level already exceeds it (N odd, or N/2 odd and large).
  int stride = 1;
  while (N % (2 * stride) == 0 && N / (2 * stride) >= std::min(16, N / 2)) stride *= 2;
  // A system with features the samples cannot resolve goes to the panels directly.
  const bool trapezoid = system.azimuthallySmooth() && N / stride <= kAdjointTrapezoidMaxNodes;
  int nodes = 0;
  double change = NAN;  // no second level to compare with (N odd or too small)
  ModalIntegrals estimate(n, P, clusters);
  if (trapezoid) {
    for (int j = 0; j < N; j += stride) addNode(j);
    nodes = N / stride;
    estimate = sum.scaled(1.0 / nodes);
    while (stride > 1 && N / (stride / 2) <= kAdjointTrapezoidMaxNodes) {
      stride /= 2;
      for (int j = stride; j < N; j += 2 * stride) addNode(j);
      nodes *= 2;
      ModalIntegrals refined = sum.scaled(1.0 / nodes);
      change = largestRelative(refined.largestEntry(&estimate), parameterSizes(refined, magnitude / nodes));
      estimate = std::move(refined);
      if (change <= kAdjointQuadratureTolerance) break;
    }
    // A time-invariant system's integrand is constant (the cluster entries with their harmonic
    // factor too): any level is exact.
    if (system.isTimeInvariant()) change = 0;
  }
  out.quadrature_error = change;
  out.quadrature_nodes = nodes;
  out.rhs_evaluations = nodes;  // one AD evaluation of A and ∂A/∂p per node

  // Not resolved on the analysis's nodes (a sharp feature, or N too small or odd to check):
  // adaptive panels over the period, started from equal ones.
  if (!(change <= kAdjointQuadratureTolerance) && P > 0) {
    AdaptivePanels adaptive(system, analysis, parameters, clusters);
    const double T = analysis.period;
    std::vector<AdaptivePanels::Panel> panels;
    for (int p = 0; p < kAdjointInitialPanels; ++p)
      panels.push_back(adaptive.evaluate(T * p / kAdjointInitialPanels, T * (p + 1) / kAdjointInitialPanels));
    // Each parameter's size from the first panels (the trapezoid estimate may be far off).
    ModalIntegrals first(n, P, clusters);
    Vector first_magnitude = Vector::Zero(P), total = Vector::Zero(P);
    for (const auto& panel : panels) {
      first += panel.high;
      first_magnitude += panel.magnitude;
      total += panel.error;
    }
    const Vector size = parameterSizes(first.scaled(1.0 / T), first_magnitude / T);
    // Panels this narrow are bisected no further (a kink or a singularity, not a resolvable
    // feature); once their error alone exceeds the tolerance, refining the others cannot help.
    const double narrowest = 1e-10 * T;
    Vector stuck = Vector::Zero(P);
    while (largestRelative(total / T, size) > kAdjointAdaptiveTolerance &&
           largestRelative(stuck / T, size) <= kAdjointAdaptiveTolerance &&
           static_cast<int>(panels.size()) < kAdjointMaxPanels) {
      int worst = -1;
      double worst_error = 0;
      for (size_t p = 0; p < panels.size(); ++p) {
        const double e = largestRelative(panels[p].error, size);
        if (e > worst_error) worst = int(p), worst_error = e;
      }
      if (worst < 0) break;
      const double a = panels[worst].begin, b = panels[worst].end, middle = 0.5 * (a + b);
      if (b - a <= narrowest) {
        stuck += panels[worst].error;
        panels[worst].error.setZero();  // counted in `stuck`; restored below
        continue;
      }
      AdaptivePanels::Panel left = adaptive.evaluate(a, middle), right = adaptive.evaluate(middle, b);
      total += left.error + right.error - panels[worst].error;
      panels[worst] = std::move(left);
      panels.push_back(std::move(right));
    }
    ModalIntegrals integral(n, P, clusters);
    Vector error = stuck, panel_magnitude = Vector::Zero(P);
    for (const auto& panel : panels) {
      integral += panel.high;
      error += panel.error;
      panel_magnitude += panel.magnitude;
    }
    estimate = integral.scaled(1.0 / T);
    out.quadrature_error = largestRelative(error / T, parameterSizes(estimate, panel_magnitude / T));
    out.quadrature_nodes = nodes + adaptive.nodes();
    out.quadrature_panels = static_cast<int>(panels.size());
    out.rhs_evaluations = nodes + adaptive.nodes() + adaptive.integrationEvaluations();
  }
  out.d_exponent = estimate.diagonal;
  for (size_t c = 0; c < clusters.size(); ++c) {
    for (int i = 0; i < P; ++i) applyDegenerateBlock(clusters[c], estimate.blocks[c][i], out.d_exponent, i);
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
