#include "rotorsens/floquet_sensitivity.hpp"

#include "rotorsens/defective_root.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>

#include <unsupported/Eigen/FFT>

#include "rotorsens/gauss_kronrod.hpp"
#include "rotorsens/panel_map.hpp"
#include "rotorsens/scaled_inverse.hpp"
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

// The parameter's size that quadrature errors are relative to (a parameter in large units has
// small derivatives): its largest derivative, or the integrand's mean magnitude where the
// integral cancels to round-off (a derivative that vanishes by symmetry).
Vector parameterSizes(const ModalIntegrals& estimate, const Vector& mean_magnitude) {
  return estimate.largestEntry().cwiseMax(mean_magnitude).cwiseMax(1e-300);
}

double largestRelative(const Vector& error, const Vector& size) {
  return error.size() == 0 ? 0.0 : error.cwiseQuotient(size).maxCoeff();
}

// The modal matrices anywhere in the period, in their Floquet (non-periodic) form
// Φ(ψ) U(0) and Φ(ψ)^(−T) V(0) (Eqs. 13 and 20 without the factors e^(∓Λψ)), with Φ(ψ) from the
// polynomials of the analysis's CVODES steps (transition_interpolant.hpp): kept by the analysis
// of a system that is not azimuthally smooth, else the integration is repeated once to get them
// (analyses that never need values between their samples do not pay for keeping them).
class ModalMatricesBetweenSamples {
 public:
  ModalMatricesBetweenSamples(const PeriodicSystem& system, const FloquetAnalysis& analysis)
      : transition_(analysis.transition) {
    if (!transition_) {
      auto repeated = std::make_shared<TransitionInterpolant>();
      integration_rhs_ = integrateTransitionMatrix(system, analysis.integrator, static_cast<int>(analysis.azimuths.size()),
                                                   nullptr, repeated.get(), analysis.diagnostics.segments)
                             .rhs_evaluations;
      transition_ = std::move(repeated);
    }
    // Per segment (N-7), Φ(σ_s)U(0) = Φ(σ_s) S D_0 and its inverse transpose: Φ(ψ)U(0) is then
    // Φ(ψ, σ_s) times the first, Φ(ψ)^(−T)V(0) Φ(ψ, σ_s)^(−T) times the second.
    const ComplexMatrix& U_0 = analysis.U.front();
    const ComplexMatrix& S = analysis.eigenvectors;
    U_start_.push_back(U_0);
    V_start_.push_back(analysis.V.front());
    for (size_t s = 1; s < analysis.segment_floquet_forms.size(); ++s) {
      ComplexMatrix U = analysis.segment_floquet_forms[s];
      for (int k = 0; k < analysis.dimension; ++k) U.col(k) *= S.col(k).dot(U_0.col(k)) / S.col(k).squaredNorm();
      V_start_.push_back(inverseOfScaledColumns(U).transpose());  // U's columns carry e^{λσ_s}
      U_start_.push_back(std::move(U));
    }
  }

  void floquetForms(double psi, ComplexMatrix& U, ComplexMatrix& V) const {
    int s = 0;
    const Matrix phi = (*transition_)(psi, &s);
    U.real().noalias() = phi * U_start_[s].real();
    U.imag().noalias() = phi * U_start_[s].imag();
    const Eigen::PartialPivLU<Matrix> lu(phi.transpose());
    V.real() = lu.solve(Matrix(V_start_[s].real()));
    V.imag() = lu.solve(Matrix(V_start_[s].imag()));
  }

  long integrationEvaluations() const { return integration_rhs_; }

 private:
  std::vector<ComplexMatrix> U_start_;  // Φ(σ_s)U(0), s = 0..m−1
  std::vector<ComplexMatrix> V_start_;  // Φ(σ_s)^(−T)V(0)
  std::shared_ptr<const TransitionInterpolant> transition_;
  long integration_rhs_ = 0;  // of the repeated integration, if the analysis did not keep Φ
};

// Adaptive refinement shared by Eq. 24 and the eigenvector derivatives: bisects the panel whose
// error (per parameter, relative to `size`) is largest until (1/T) Σ error is below `tolerance`
// or kAdjointMaxPanels are in use. Panels narrower than 1e-10 T are bisected no further (a kink or
// a singularity, not a resolvable feature); once their error alone exceeds the tolerance,
// refining the others cannot help. Returns the error of those panels (each one's own is zeroed).
// A panel is bisected in the variable of its map (in s beside a feature, panel_map.hpp).
template <class Panel, class Evaluate>
Vector refineWorstPanels(std::vector<Panel>& panels, const Vector& size, double T, double tolerance,
                         Evaluate&& evaluate) {
  Vector total = Vector::Zero(size.size());
  for (const auto& panel : panels) total += panel.error;
  const double narrowest = 1e-10 * T;
  Vector stuck = Vector::Zero(size.size());
  while (largestRelative(total / T, size) > tolerance && largestRelative(stuck / T, size) <= tolerance &&
         static_cast<int>(panels.size()) < kAdjointMaxPanels) {
    int worst = -1;
    double worst_error = 0;
    for (size_t p = 0; p < panels.size(); ++p) {
      const double e = largestRelative(panels[p].error, size);
      if (e > worst_error) worst = int(p), worst_error = e;
    }
    if (worst < 0) break;
    const PanelMap& map = panels[worst].map;
    if (map.end - map.begin <= narrowest) {
      stuck += panels[worst].error;  // still in `total`
      panels[worst].error.setZero();
      continue;
    }
    const auto halves = map.bisect();
    Panel left = evaluate(halves.first), right = evaluate(halves.second);
    total += left.error + right.error - panels[worst].error;
    panels[worst] = std::move(left);
    panels.push_back(std::move(right));
  }
  return stuck;
}

// Eq. 24 on adaptive panels, for integrands the trapezoid rule on the analysis's nodes does not
// resolve (reverse flow, docs/models.md N-5). Each panel carries a Gauss–Kronrod rule; its
// difference from the embedded Gauss rule is the Gauss rule's error, so the Kronrod result's is
// far below it. The modal matrices at a node are those of the samples,
// U(ψ) = Φ(ψ) U(0) e^(−Λψ) (Eq. 13), V(ψ) = Φ(ψ)^(−T) V(0) e^(Λψ) (Eq. 20).
class AdaptivePanels {
 public:
  using Rule = GaussKronrodRule<kAdjointPanelGaussNodes>;

  struct Panel {
    PanelMap map;
    ModalIntegrals high;  // the integral over the panel by the Kronrod rule
    Vector error;         // per parameter: the largest entry of |Kronrod − Gauss|
    Vector magnitude;     // per parameter: ∫ max_k |integrand| over the panel (Kronrod rule)
  };

  AdaptivePanels(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                 const ParameterSelection& parameters, const std::vector<std::vector<int>>& clusters)
      : analysis_(analysis), parameters_(parameters), clusters_(clusters),
        integrand_(system, analysis, parameters, clusters), modal_(system, analysis) {}

  // The panel `map` covers, its rule applied in the map's variable (panel_map.hpp).
  Panel evaluate(const PanelMap& map) {
    const int n = analysis_.dimension, P = parameters_.size();
    const Rule& rule = gaussKronrod<kAdjointPanelGaussNodes>();
    Panel panel{map, ModalIntegrals(n, P, clusters_), Vector(), Vector::Zero(P)};
    ModalIntegrals low(n, P, clusters_);
    ComplexMatrix U(n, n), V(n, n);
    ModalIntegrals value(n, P, clusters_);  // the integrand at one node
    Vector largest(P);
    const double middle = 0.5 * (map.s_begin + map.s_end), half = 0.5 * (map.s_end - map.s_begin);
    for (int g = 0; g < Rule::size; ++g) {
      const double s = middle + half * rule.node[g];
      const double psi = map.psi(s);
      const double scale = map.mapped() ? half * map.jacobian(s) : half;  // dψ = (dψ/ds) ds
      modal_.floquetForms(psi, U, V);
      for (int k = 0; k < n; ++k) {
        const Complex decay = std::exp(-analysis_.modes[k].exponent * psi);
        U.col(k) *= decay;
        V.col(k) /= decay;
      }
      value.setZero();
      largest.setZero();
      integrand_.add(psi, U, V, 1.0, value, &largest);
      panel.high.addScaled(value, scale * rule.weight[g]);
      low.addScaled(value, scale * rule.gauss_weight[g]);
      panel.magnitude += scale * rule.weight[g] * largest;
    }
    panel.error = panel.high.largestEntry(&low);
    nodes_ += Rule::size;
    return panel;
  }

  int nodes() const { return nodes_; }
  long integrationEvaluations() const { return modal_.integrationEvaluations(); }

 private:
  const FloquetAnalysis& analysis_;
  const ParameterSelection& parameters_;
  const std::vector<std::vector<int>>& clusters_;
  Eq24Integrand integrand_;
  ModalMatricesBetweenSamples modal_;
  int nodes_ = 0;
};

// The eigenvector derivatives of a system with features the samples cannot resolve (reverse flow,
// docs/models.md N-6): Eq. 27a's variation of constants needs, over every sample interval
// [ψ_m, ψ_m+1], the integral of the forcing in Floquet form,
//   H_rk(ψ) = e^((λ_k−λ_r)ψ) g_rk(ψ) = (Φ^(−T)V(0))_rᵀ A′ (Φ U(0))_k,
// which has the features of A′ but none of the periodic factors. Adaptive Gauss–Kronrod panels
// refine on the whole matrix (each entry's error brought to the periodic scale); inside a panel,
// the integral up to a sample comes from the polynomial through its 15 nodes (exact where the
// Kronrod rule is, partialIntegralWeights), so the samples cost no evaluations of their own.
class SampleIntervalForcing {
 public:
  using Rule = GaussKronrodRule<kAdjointPanelGaussNodes>;

  struct Panel {
    PanelMap map;
    std::vector<ComplexMatrix> integral;  // per parameter: ∫ H over the panel (Kronrod)
    Vector error;                         // per parameter: max_rk |Kronrod − Gauss| at the periodic scale
    Vector magnitude;                     // per parameter: ∫ max_rk |g_rk| (Kronrod)
    std::vector<int> samples;             // the sample indices strictly inside the panel
    std::vector<std::vector<ComplexMatrix>> partial;  // [sample][parameter]: ∫ H from begin to it
  };

  SampleIntervalForcing(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                        const ParameterSelection& parameters)
      : system_(system), analysis_(analysis), parameters_(parameters), modal_(system, analysis),
        n_(analysis.dimension), decay_rate_(n_) {
    for (int k = 0; k < n_; ++k) decay_rate_(k) = analysis.modes[k].exponent.real();
  }

  // The panel `map` covers, its rule applied in the map's variable (panel_map.hpp); the integral
  // up to a sample inside it is that of the interpolant in the same variable.
  Panel evaluate(const PanelMap& map) {
    const int n = n_, P = parameters_.size();
    const Rule& rule = gaussKronrod<kAdjointPanelGaussNodes>();
    const double begin = map.begin, end = map.end;
    const double middle = 0.5 * (map.s_begin + map.s_end), half = 0.5 * (map.s_end - map.s_begin);
    Panel panel{map, std::vector<ComplexMatrix>(P, ComplexMatrix::Zero(n, n)), Vector::Zero(P),
                Vector::Zero(P), {}, {}};
    std::vector<ComplexMatrix> low(P, ComplexMatrix::Zero(n, n));
    std::vector<std::vector<ComplexMatrix>> at_node(Rule::size, std::vector<ComplexMatrix>(P));
    ComplexMatrix U(n, n), V(n, n), dAU(n, n);
    Matrix A;
    std::vector<Matrix> dA;
    // |e^(−(λ_k−λ_r)ψ)|: from H back to the periodic g, at the node and at the panel's middle.
    auto periodicScale = [&](double psi) {
      Matrix scale(n, n);
      for (int r = 0; r < n; ++r)
        for (int k = 0; k < n; ++k) scale(r, k) = std::exp(-(decay_rate_(k) - decay_rate_(r)) * psi);
      return scale;
    };
    for (int g = 0; g < Rule::size; ++g) {
      const double s = middle + half * rule.node[g];
      const double psi = map.psi(s);
      modal_.floquetForms(psi, U, V);
      system_.systemMatrixDerivatives(psi, parameters_.indices, A, dA);
      const Matrix scale = periodicScale(psi);
      for (int i = 0; i < P; ++i) {
        dAU.real().noalias() = dA[i] * U.real();
        dAU.imag().noalias() = dA[i] * U.imag();
        at_node[g][i] = V.transpose() * dAU;
        if (map.mapped()) at_node[g][i] *= map.jacobian(s);  // the integrand in s: H dψ/ds
        panel.integral[i] += (half * rule.weight[g]) * at_node[g][i];
        low[i] += (half * rule.gauss_weight[g]) * at_node[g][i];
        panel.magnitude(i) += half * rule.weight[g] * at_node[g][i].cwiseAbs().cwiseProduct(scale).maxCoeff();
      }
    }
    const Matrix scale = periodicScale(0.5 * (begin + end));
    for (int i = 0; i < P; ++i)
      panel.error(i) = (panel.integral[i] - low[i]).cwiseAbs().cwiseProduct(scale).maxCoeff();
    const std::vector<double>& azimuths = analysis_.azimuths;
    double weights[Rule::size];
    for (int m = 0; m < static_cast<int>(azimuths.size()); ++m) {
      if (!(azimuths[m] > begin && azimuths[m] < end)) continue;
      partialIntegralWeights(rule, (map.toS(azimuths[m]) - middle) / half, weights);
      std::vector<ComplexMatrix> partial(P, ComplexMatrix::Zero(n, n));
      for (int g = 0; g < Rule::size; ++g)
        for (int i = 0; i < P; ++i) partial[i] += (half * weights[g]) * at_node[g][i];
      panel.samples.push_back(m);
      panel.partial.push_back(std::move(partial));
    }
    nodes_ += Rule::size;
    return panel;
  }

  int nodes() const { return nodes_; }
  long integrationEvaluations() const { return modal_.integrationEvaluations(); }

 private:
  const PeriodicSystem& system_;
  const FloquetAnalysis& analysis_;
  const ParameterSelection& parameters_;
  ModalMatricesBetweenSamples modal_;
  int n_;
  Vector decay_rate_;  // Re λ_k
  int nodes_ = 0;
};

// J[i][m] = ∫ H_i over [ψ_m, ψ_m+1] (ψ_N = T) from converged panels, which tile the period.
std::vector<std::vector<ComplexMatrix>> sampleIntervalIntegrals(std::vector<SampleIntervalForcing::Panel> panels,
                                                                const std::vector<double>& azimuths, int P, int n) {
  std::sort(panels.begin(), panels.end(), [](const auto& a, const auto& b) { return a.map.begin < b.map.begin; });
  const int N = static_cast<int>(azimuths.size());
  std::vector<std::vector<ComplexMatrix>> J(P, std::vector<ComplexMatrix>(N, ComplexMatrix::Zero(n, n)));
  // The sample interval holding a piece of a panel, found from the piece's middle.
  auto interval = [&](double a, double b) {
    const double middle = 0.5 * (a + b);
    const auto above = std::upper_bound(azimuths.begin(), azimuths.end(), middle);
    return std::max(0, static_cast<int>(above - azimuths.begin()) - 1);
  };
  for (const auto& panel : panels) {
    double from = panel.map.begin;
    std::vector<ComplexMatrix> previous(P, ComplexMatrix::Zero(n, n));
    for (size_t s = 0; s <= panel.samples.size(); ++s) {
      const bool last = s == panel.samples.size();
      const double to = last ? panel.map.end : azimuths[panel.samples[s]];
      const auto& upto = last ? panel.integral : panel.partial[s];
      const int m = interval(from, to);
      for (int i = 0; i < P; ++i) J[i][m] += upto[i] - previous[i];
      if (!last) previous = upto;
      from = to;
    }
  }
  return J;
}

}  // namespace

std::vector<PanelMap> adjointStartingPanels(const PeriodicSystem& system) {
  return startingPanels(system.period(), kAdjointInitialPanels, kAdjointInitialPanelsWithFeatures,
                        system.integrandFeatures());
}

ExponentSensitivity adjointExponentSensitivity(const PeriodicSystem& system,
                                               const FloquetAnalysis& analysis,
                                               const ParameterSelection& parameters) {
  requireModalMatrices(analysis);
  requireWellConditionedModes(analysis, "adjoint");
  const auto start = Clock::now();
  const int n = analysis.dimension;
  const int N = static_cast<int>(analysis.azimuths.size());
  const int P = parameters.size();

  ExponentSensitivity out;
  out.method = SensitivityMethod::Adjoint;
  out.parameters = parameters.names;
  const auto clusters = repeatedMultiplierClusters(analysis);
  // Eq. 24's left vectors: around a defective cluster's Jordan basis (docs/models.md D-10).
  const AdaptedLeftEigenvectors left = adaptedLeftEigenvectors(analysis);
  const std::optional<FloquetAnalysis> adapted =
      left.replaced.empty() ? std::nullopt : std::optional<FloquetAnalysis>(withAdaptedLeftEigenvectors(analysis, left));
  const FloquetAnalysis& modal = adapted ? *adapted : analysis;
  Eq24Integrand integrand(system, modal, parameters, clusters);
  ModalIntegrals sum(n, P, clusters);
  Vector magnitude = Vector::Zero(P);  // Σ_j max_k |integrand|: the size round-off is relative to
  auto addNode = [&](int j) { integrand.add(modal.azimuths[j], modal.U[j], modal.V[j], 1.0, sum, &magnitude); };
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
  // adaptive panels over the period, started from equal ones broken at the system's features.
  if (!(change <= kAdjointQuadratureTolerance) && P > 0) {
    AdaptivePanels adaptive(system, modal, parameters, clusters);
    const double T = analysis.period;
    std::vector<AdaptivePanels::Panel> panels;
    for (const PanelMap& map : adjointStartingPanels(system)) panels.push_back(adaptive.evaluate(map));
    // Each parameter's size from the first panels (the trapezoid estimate may be far off).
    ModalIntegrals first(n, P, clusters);
    Vector first_magnitude = Vector::Zero(P);
    for (const auto& panel : panels) {
      first += panel.high;
      first_magnitude += panel.magnitude;
    }
    const Vector size = parameterSizes(first.scaled(1.0 / T), first_magnitude / T);
    const Vector stuck = refineWorstPanels(panels, size, T, kAdjointAdaptiveTolerance,
                                           [&](const PanelMap& map) { return adaptive.evaluate(map); });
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
  markDefectiveRoots(analysis, out);
  noteLeftEigenvectorAccuracy(analysis, left, out);
  noteEigenvectorRangeAccuracy(analysis, out.notes);
  // A defective root whose chains' starts stay eigenvectors moves linearly: Eq. 24 on the cluster's
  // Jordan basis (docs/models.md D-8).
  out.rhs_evaluations += resolveDefectiveRoots(
      system, analysis, parameters,
      [&](const DefectiveJordanBasis& basis, int i) { return adjointDefectiveBlock(system, analysis, basis, parameters, i); },
      out);
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}


EigenvectorSensitivity adjointEigenvectorSensitivity(const PeriodicSystem& system,
                                                     const FloquetAnalysis& analysis,
                                                     const ParameterSelection& parameters,
                                                     EigenvectorDiagonal diagonal) {
  requireModalMatrices(analysis);
  requireWellConditionedModes(analysis, "adjoint eigenvector");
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
  markUnavailableEigenvectors(analysis, out);

  // dη/dp at the samples (Eq. 27a for r ≠ k, Eq. 22a for the ψ-varying part of dη_kk); the
  // constant part of dη_kk is set by the normalization below.
  std::vector<std::vector<ComplexMatrix>> eta(P, std::vector<ComplexMatrix>(N, ComplexMatrix::Zero(n, n)));
  // A smooth periodic forcing: harmonic by harmonic on its DFT over the N samples (Eq. 27b), if
  // they resolve it: its harmonics in the upper half of the band (|q| ≥ N/4) must be below
  // kAdjointEigenvectorTolerance of its largest (per parameter), else aliasing is not negligible
  // and the panels below take over (a small N, or a system that says it is smooth and is not).
  bool on_panels = !system.azimuthallySmooth();
  auto congruentInA = [&](int r, int k) {
    for (const auto& pair : analysis.locked_pairs)
      if ((pair.first == r && pair.second == k) || (pair.first == k && pair.second == r))
        return distinctSystemEigenvalues(analysis, r, k);
    return false;
  };
  if (!on_panels && P > 0) {
    const auto G = modalForcing(system, analysis, parameters);
    out.rhs_evaluations = N;
    Eigen::FFT<double> fft;
    std::vector<Complex> series(N), spectrum(N);
    auto harmonic = [N](int q) { return q < (N + 1) / 2 ? q : q - N; };
    Vector top = Vector::Zero(P), largest = Vector::Constant(P, 1e-300);
    for (int i = 0; i < P; ++i)
      for (int k = 0; k < n; ++k) {
        if (!out.available[k]) continue;
        const Complex lambda_k = analysis.modes[k].exponent;
        for (int r = 0; r < n; ++r) {
          for (int j = 0; j < N; ++j) series[j] = G[i][j](r, k);
          fft.fwd(spectrum, series);
          for (int q = 0; q < N; ++q) {
            largest(i) = std::max(largest(i), std::abs(spectrum[q]));
            if (4 * std::abs(harmonic(q)) >= N) top(i) = std::max(top(i), std::abs(spectrum[q]));
          }
          if (r == k) {
            // dη_kk' = g_kk − λ′_k (Eq. 22a), and the mean of g_kk is λ′_k (Eq. 24): integrate the
            // zero-mean part harmonic by harmonic.
            spectrum[0] = 0.0;
            for (int q = 1; q < N; ++q)
              spectrum[q] = diagonal == EigenvectorDiagonal::Exact
                                ? spectrum[q] / (kI * (harmonic(q) * omega))
                                : Complex(0.0);
          } else {
            // Periodic solution of dη_rk' + (λ_k − λ_r) dη_rk = g_rk (Eq. 27a) harmonic by harmonic.
            const Complex shift = lambda_k - analysis.modes[r].exponent;
            // A time-invariant pair congruent modulo i with distinct eigenvalues μ of A: g_rk is the
            // single harmonic of e^((μ_k−λ_k−μ_r+λ_r)ψ), nothing at the resonant one (where
            // iqω + λ_k − λ_r vanishes), so that harmonic of dη_rk is zero, not round-off over
            // the lock distance (docs/models.md N-9).
            const int resonant = congruentInA(r, k) ? static_cast<int>(std::lround(-shift.imag() / omega)) : N;
            for (int q = 0; q < N; ++q)
              spectrum[q] = harmonic(q) == resonant ? Complex(0.0) : spectrum[q] / (kI * (harmonic(q) * omega) + shift);
          }
          fft.inv(series, spectrum);
          for (int j = 0; j < N; ++j) eta[i][j](r, k) = series[j];
        }
      }
    out.quadrature_error = largestRelative(top, largest);
    on_panels = out.quadrature_error > kAdjointEigenvectorTolerance;
  }
  if (on_panels && P > 0) {
    // Features the samples cannot resolve (docs/models.md N-6): the periodic solution of Eq. 27a
    // by variation of constants over the sample intervals, from the forcing's integrals over them
    // on adaptive panels.
    for (auto& per_parameter : eta)
      for (auto& at_sample : per_parameter) at_sample.setZero();  // the unresolved DFT's, if any
    // A congruent pair's variation of constants divides by 1 − e^(−cT) ≈ 0 (N-9): unavailable here.
    for (const auto& pair : analysis.locked_pairs)
      if (congruentInA(pair.first, pair.second))
        for (int mode : {pair.first, pair.second}) {
          out.available[mode] = false;
          out.unavailable_reason[mode] = "congruent modulo i with mode " +
                                         std::to_string(mode == pair.first ? pair.second : pair.first) +
                                         ": its forcing was not resolved on the samples, and the panels cannot separate it";
        }
    SampleIntervalForcing forcing(system, analysis, parameters);
    const double T = analysis.period;
    std::vector<SampleIntervalForcing::Panel> panels;
    for (const PanelMap& map : adjointStartingPanels(system)) panels.push_back(forcing.evaluate(map));
    Vector magnitude = Vector::Zero(P);
    for (const auto& panel : panels) magnitude += panel.magnitude;
    const Vector size = (magnitude / T).cwiseMax(1e-300);
    Vector error = refineWorstPanels(panels, size, T, kAdjointEigenvectorTolerance,
                                     [&](const PanelMap& map) { return forcing.evaluate(map); });
    for (const auto& panel : panels) error += panel.error;
    out.quadrature_error = largestRelative(error / T, size);
    out.quadrature_nodes = forcing.nodes();
    out.quadrature_panels = static_cast<int>(panels.size());
    out.rhs_evaluations += forcing.nodes() + forcing.integrationEvaluations();
    const auto J = sampleIntervalIntegrals(std::move(panels), analysis.azimuths, P, n);
    std::vector<double> psi(analysis.azimuths);
    psi.push_back(T);
    for (int i = 0; i < P; ++i)
      for (int k = 0; k < n; ++k) {
        if (!out.available[k]) continue;
        for (int r = 0; r < n; ++r) {
          if (r == k) {
            // dη_kk(ψ) = ∫₀^ψ (g_kk − λ′_k) (Eq. 22a; H_kk = g_kk), λ′_k its mean (Eq. 24).
            if (diagonal != EigenvectorDiagonal::Exact) continue;
            Complex total = 0.0;
            for (int m = 0; m < N; ++m) total += J[i][m](k, k);
            const Complex rate = total / T;
            Complex running = 0.0;
            for (int m = 0; m < N; ++m) {
              eta[i][m](k, k) = running - rate * psi[m];
              running += J[i][m](k, k);
            }
            continue;
          }
          // x_m = dη_rk(ψ_m) with x_m+1 = e^(−cΔ_m) x_m + I_m, I_m = ∫ e^(−c(ψ_m+1 − s)) g_rk(s) ds
          // = e^(−cψ_m+1) J_m, c = λ_k − λ_r, and x_N = x_0 (periodic). Run in the direction in
          // which e^(∓cΔ) decays, so no factor larger than one multiplies the integrals.
          const Complex c = analysis.modes[k].exponent - analysis.modes[r].exponent;
          std::vector<Complex> I(N);
          for (int m = 0; m < N; ++m) I[m] = std::exp(-c * psi[m + 1]) * J[i][m](r, k);
          if (c.real() >= 0) {
            Complex sum = 0.0;
            for (int m = 0; m < N; ++m) sum += std::exp(-c * (T - psi[m + 1])) * I[m];
            Complex x = sum / (1.0 - std::exp(-c * T));
            eta[i][0](r, k) = x;
            for (int m = 0; m + 1 < N; ++m) eta[i][m + 1](r, k) = x = std::exp(-c * (psi[m + 1] - psi[m])) * x + I[m];
          } else {
            Complex sum = 0.0;
            for (int m = 0; m < N; ++m) sum += std::exp(c * psi[m + 1]) * I[m];
            Complex x = -sum / (1.0 - std::exp(c * T));
            eta[i][0](r, k) = x;
            for (int m = N - 1; m >= 1; --m) eta[i][m](r, k) = x = std::exp(c * (psi[m + 1] - psi[m])) * (x - I[m]);
          }
        }
      }
  }

  out.dU.assign(P, std::vector<ComplexMatrix>(N, ComplexMatrix::Zero(n, n)));
  for (int i = 0; i < P; ++i) {
    for (int k = 0; k < n; ++k) {
      if (!out.available[k]) continue;
      // The constant part c of dη_kk keeps the normalization: for Eq. 28, ∫ u_kᵀ δu_k = 0
      // (Eq. 29/30, divided by ∫u_kᵀu_k: ERRATA 9); for the Hermitian one, Re ∫ u_kᴴ δu_k = 0 and
      // Im of δu_k's phase reference (the recorded state's Fourier coefficient at the recorded
      // harmonic, real positive in u_k) = 0.
      const EigenvectorNormalization& normalization = analysis.modes[k].normalization;
      Complex c;
      if (normalization.kind == EigenvectorNormalization::Kind::Transpose) {
        Complex projection = 0.0, norm = 0.0;
        for (int j = 0; j < N; ++j) {
          const ComplexVector du = analysis.U[j] * eta[i][j].col(k);
          projection += analysis.U[j].col(k).cwiseProduct(du).sum();
          norm += analysis.U[j].col(k).cwiseProduct(analysis.U[j].col(k)).sum();
        }
        c = -projection / norm;
      } else {
        Complex projection = 0.0, phase_shift = 0.0;
        double norm = 0.0, phase_reference = 0.0;
        for (int j = 0; j < N; ++j) {
          const ComplexVector du = analysis.U[j] * eta[i][j].col(k);
          projection += analysis.U[j].col(k).dot(du);
          norm += analysis.U[j].col(k).squaredNorm();
          const Complex weight = phaseWeight(normalization, j, N);
          phase_shift += du(normalization.phase_state) * weight;
          phase_reference += (analysis.U[j](normalization.phase_state, k) * weight).real();
        }
        c = Complex(-projection.real() / norm, -phase_shift.imag() / phase_reference);
      }
      for (int j = 0; j < N; ++j) eta[i][j](k, k) += c;
    }
    for (int j = 0; j < N; ++j) out.dU[i][j] = analysis.U[j] * eta[i][j];  // Eq. 31
  }
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

}  // namespace rotorsens
