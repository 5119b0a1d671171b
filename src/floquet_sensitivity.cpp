#include "rotorsens/floquet_sensitivity.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <unsupported/Eigen/FFT>

#include "rotorsens/gauss_legendre.hpp"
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
  ModalIntegrals& operator+=(const ModalIntegrals& other) {
    diagonal += other.diagonal;
    for (size_t c = 0; c < blocks.size(); ++c)
      for (size_t i = 0; i < blocks[c].size(); ++i) blocks[c][i] += other.blocks[c][i];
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
  Eq24Integrand(const PeriodicSystem& system, const ParameterSelection& parameters,
                const std::vector<std::vector<int>>& clusters)
      : system_(system), parameters_(parameters), clusters_(clusters), n_(system.dimension()),
        dAU_(n_, n_), U_re_(n_, n_), U_im_(n_, n_) {}

  // into += weight · integrand(ψ); `magnitude`, if given, += max_k |v_kᵀA′_iu_k| per parameter.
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
      if (magnitude) (*magnitude)(i) += largest;
      for (size_t c = 0; c < clusters_.size(); ++c)
        for (size_t a = 0; a < clusters_[c].size(); ++a)
          for (size_t b = 0; b < clusters_[c].size(); ++b)
            into.blocks[c][i](a, b) +=
                weight * V.col(clusters_[c][a]).cwiseProduct(dAU_.col(clusters_[c][b])).sum();
    }
  }

 private:
  const PeriodicSystem& system_;
  const ParameterSelection& parameters_;
  const std::vector<std::vector<int>>& clusters_;
  int n_;
  Matrix A_;
  std::vector<Matrix> dA_;
  ComplexMatrix dAU_;
  Matrix U_re_, U_im_;
};

// Eq. 24 on adaptive panels, for integrands the trapezoid rule on the analysis's nodes does not
// resolve (reverse flow, docs/models.md N-5). Each panel carries two Gauss–Legendre rules; their
// difference is the low rule's error, so the high rule's is far below it. The worst panel is
// bisected until the summed differences, relative to each parameter's size, reach the tolerance.
// At a Gauss node ψ the modal matrices come from the nearest analysis sample ψ_s at or before it:
// U(ψ) = Φ(ψ, ψ_s) U(ψ_s) e^(−Λ(ψ−ψ_s)) (Eq. 13), V(ψ) = Φ(ψ, ψ_s)^(−T) V(ψ_s) e^(Λ(ψ−ψ_s)) (Eq. 20).
class AdaptivePanels {
 public:
  using LowRule = GaussLegendreRule<8>;
  using HighRule = GaussLegendreRule<12>;
  static constexpr int kNodesPerPanel = LowRule::size + HighRule::size;

  struct Panel {
    double begin, end;
    ModalIntegrals high;  // the integral over the panel by the high rule
    Vector error;         // per parameter: the largest entry of |high − low|
  };

  AdaptivePanels(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                 const ParameterSelection& parameters, const std::vector<std::vector<int>>& clusters)
      : analysis_(analysis), parameters_(parameters), clusters_(clusters),
        integrand_(system, parameters, clusters), propagator_(system, analysis.integrator),
        spacing_(analysis.period / static_cast<double>(analysis.azimuths.size())) {}

  // The panels [a, b] of `spans`, with one propagation of Φ from the sample at or before the first.
  std::vector<Panel> evaluate(const std::vector<std::pair<double, double>>& spans) {
    const int n = analysis_.dimension, P = parameters_.size();
    const int N = static_cast<int>(analysis_.azimuths.size());
    const auto& low = gaussLegendre<LowRule::size>();
    const auto& high = gaussLegendre<HighRule::size>();
    struct Node {
      double psi, weight;
      int panel;
      bool high;
    };
    std::vector<Node> nodes;
    for (size_t p = 0; p < spans.size(); ++p) {
      const double middle = 0.5 * (spans[p].first + spans[p].second);
      const double half = 0.5 * (spans[p].second - spans[p].first);
      for (int g = 0; g < LowRule::size; ++g)
        nodes.push_back({middle + half * low.node[g], half * low.weight[g], int(p), false});
      for (int g = 0; g < HighRule::size; ++g)
        nodes.push_back({middle + half * high.node[g], half * high.weight[g], int(p), true});
    }
    std::sort(nodes.begin(), nodes.end(), [](const Node& a, const Node& b) { return a.psi < b.psi; });
    const int s = std::clamp(static_cast<int>(std::floor(nodes.front().psi / spacing_)), 0, N - 1);
    const double psi_s = analysis_.azimuths[s];
    std::vector<double> targets;
    for (const Node& node : nodes) targets.push_back(node.psi);
    const std::vector<Matrix> phi = propagator_.propagate(psi_s, targets);

    std::vector<Panel> panels;
    std::vector<ModalIntegrals> lows;
    for (const auto& span : spans) {
      panels.push_back({span.first, span.second, ModalIntegrals(n, P, clusters_), Vector()});
      lows.emplace_back(n, P, clusters_);
    }
    const ComplexMatrix& U_s = analysis_.U[s];
    const ComplexMatrix& V_s = analysis_.V[s];
    ComplexMatrix U(n, n), V(n, n), V_shifted(n, n);
    for (size_t q = 0; q < nodes.size(); ++q) {
      const double offset = nodes[q].psi - psi_s;
      for (int k = 0; k < n; ++k) {
        const Complex growth = std::exp(-analysis_.modes[k].exponent * offset);
        U.col(k) = (phi[q] * U_s.col(k).real() + kI * (phi[q] * U_s.col(k).imag())) * growth;
        V_shifted.col(k) = V_s.col(k) / growth;
      }
      const Eigen::PartialPivLU<Matrix> lu(phi[q].transpose());
      V.real() = lu.solve(Matrix(V_shifted.real()));
      V.imag() = lu.solve(Matrix(V_shifted.imag()));
      const Node& node = nodes[q];
      integrand_.add(node.psi, U, V, node.weight,
                     node.high ? panels[node.panel].high : lows[node.panel]);
    }
    for (size_t p = 0; p < panels.size(); ++p) panels[p].error = panels[p].high.largestEntry(&lows[p]);
    nodes_ += static_cast<int>(nodes.size());
    return panels;
  }

  int nodes() const { return nodes_; }
  long propagationEvaluations() const { return propagator_.rhsEvaluations(); }

 private:
  const FloquetAnalysis& analysis_;
  const ParameterSelection& parameters_;
  const std::vector<std::vector<int>>& clusters_;
  Eq24Integrand integrand_;
  TransitionPropagator propagator_;
  double spacing_;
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
  Eq24Integrand integrand(system, parameters, clusters);
  ModalIntegrals sum(n, P, clusters);
  Vector magnitude = Vector::Zero(P);  // Σ_j max_k |integrand|: the size round-off is relative to
  auto addNode = [&](int j) { integrand.add(analysis.azimuths[j], analysis.U[j], analysis.V[j], 1.0, sum, &magnitude); };
  // (1/T)∫₀ᵀ f dψ by the periodic trapezoid rule, which converges exponentially for a smooth
  // periodic integrand: nested node sets M = 16, 32, …, N (every N/M-th node; each level adds
  // the nodes between the previous ones), stopping once two levels agree to
  // kAdjointQuadratureTolerance. The hover rotor-body's converges at 32. A smooth integrand
  // converges long before kAdjointTrapezoidMaxNodes; one that has not is left to the panels.
  int stride = 1;
  while (N % (2 * stride) == 0 && N / (2 * stride) >= std::min(16, N / 2)) stride *= 2;
  for (int j = 0; j < N; j += stride) addNode(j);
  int nodes = N / stride;
  ModalIntegrals estimate = sum.scaled(1.0 / nodes);
  double change = NAN;  // no second level to compare with (N odd or too small)
  while (stride > 1 && N / (stride / 2) <= kAdjointTrapezoidMaxNodes) {
    stride /= 2;
    for (int j = stride; j < N; j += 2 * stride) addNode(j);
    nodes *= 2;
    ModalIntegrals refined = sum.scaled(1.0 / nodes);
    change = largestRelative(refined.largestEntry(&estimate), parameterSizes(refined, magnitude / nodes));
    estimate = std::move(refined);
    if (change <= kAdjointQuadratureTolerance) break;
  }
  out.quadrature_error = change;
  out.quadrature_nodes = nodes;
  out.rhs_evaluations = nodes;  // one AD evaluation of A and ∂A/∂p per node

  // Not resolved on the analysis's nodes (a sharp feature, or N too small or odd to check):
  // adaptive panels over the period, started from equal ones.
  if (!(change <= kAdjointQuadratureTolerance) && !system.isTimeInvariant() && P > 0) {
    const Vector size = parameterSizes(estimate, magnitude / nodes);
    AdaptivePanels adaptive(system, analysis, parameters, clusters);
    const double T = analysis.period;
    std::vector<AdaptivePanels::Panel> panels;
    for (int p = 0; p < kAdjointInitialPanels; ++p) {
      auto panel = adaptive.evaluate({{T * p / kAdjointInitialPanels, T * (p + 1) / kAdjointInitialPanels}});
      panels.push_back(std::move(panel.front()));
    }
    Vector total = Vector::Zero(P);
    for (const auto& panel : panels) total += panel.error;
    const double narrowest = 1e-10 * T;  // bisected no further: a kink, not a resolvable feature
    while (largestRelative(total, size) > kAdjointAdaptiveTolerance &&
           static_cast<int>(panels.size()) < kAdjointMaxPanels) {
      int worst = -1;
      double worst_error = 0;
      for (size_t p = 0; p < panels.size(); ++p) {
        const double e = largestRelative(panels[p].error, size);
        if (e > worst_error && panels[p].end - panels[p].begin > narrowest) worst = int(p), worst_error = e;
      }
      if (worst < 0) break;
      const double a = panels[worst].begin, b = panels[worst].end, middle = 0.5 * (a + b);
      auto halves = adaptive.evaluate({{a, middle}, {middle, b}});
      total += halves[0].error + halves[1].error - panels[worst].error;
      panels[worst] = std::move(halves[0]);
      panels.push_back(std::move(halves[1]));
    }
    ModalIntegrals integral(n, P, clusters);
    Vector error = Vector::Zero(P);
    for (const auto& panel : panels) {
      integral += panel.high;
      error += panel.error;
    }
    estimate = integral.scaled(1.0 / T);
    out.quadrature_error = largestRelative(error / T, parameterSizes(estimate, magnitude / nodes));
    out.quadrature_nodes = nodes + adaptive.nodes();
    out.quadrature_panels = static_cast<int>(panels.size());
    out.rhs_evaluations = nodes + adaptive.nodes() + adaptive.propagationEvaluations();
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
