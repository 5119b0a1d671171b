#pragma once
// For tests only: a periodic system seen from another azimuth, and with its smoothness hint
// overridden (and, if asked, its integrand features hidden: the panels then start from equal ones); and the eigenvector-derivative reference built on it. A_s(ψ) = A(ψ + shift), so the Floquet eigenvectors of the observed system at ψ = 0
// are the original's at `shift` (up to scale); the hint selects how the adjoint integrates
// (docs/models.md N-5, N-6), never what it should get.

#include <cmath>
#include <memory>
#include <stdexcept>

#include "rotorsens/floquet.hpp"
#include "rotorsens/periodic_system.hpp"
#include "rotorsens/sensitivity.hpp"
#include "rotorsens/transition_matrix.hpp"

namespace rotorsens::testing {

class ObservedFrom final : public PeriodicSystem {
 public:
  // Owns a copy of `system`, so that its parameters can be set (finite differences clone and set them).
  ObservedFrom(const PeriodicSystem& system, double shift, bool smooth, bool features = true)
      : system_(system.clone()), shift_(shift), smooth_(smooth), features_(features) {}
  int dimension() const override { return system_->dimension(); }
  double period() const override { return system_->period(); }
  bool isTimeInvariant() const override { return false; }
  bool azimuthallySmooth() const override { return smooth_; }
  // The original's features seen from the shifted azimuth: A_s(ψ) = A(ψ + shift).
  std::vector<IntegrandFeature> integrandFeatures() const override {
    if (!features_) return {};
    std::vector<IntegrandFeature> shifted = system_->integrandFeatures();
    for (auto& f : shifted) f.centre = std::fmod(f.centre - shift_ + system_->period(), system_->period());
    return shifted;
  }
  std::vector<std::string> stateNames() const override { return system_->stateNames(); }
  std::vector<std::string> parameterNames() const override { return system_->parameterNames(); }
  double parameter(const std::string& name) const override { return system_->parameter(name); }
  void setParameter(const std::string& name, double value) override { system_->setParameter(name, value); }
  std::unique_ptr<PeriodicSystem> clone() const override {
    return std::make_unique<ObservedFrom>(*system_, shift_, smooth_, features_);
  }
  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override {
    system_->systemMatrix(std::fmod(psi + shift_, system_->period()), A);
  }
  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override {
    system_->systemMatrixDerivatives(std::fmod(psi + shift_, system_->period()), selected, A, dA);
  }

 private:
  std::unique_ptr<PeriodicSystem> system_;
  double shift_;
  bool smooth_;
  bool features_;
};

// Largest error, relative to the reference's size, of du_k/dp at ψ_j with its component along u_k
// removed (the part that does not depend on the normalization), against the eigenvector
// perturbation of the monodromy matrix of the rotor observed from ψ_j: with S, W its right and
// left eigenvectors (WᵀS = I) and multipliers μ, that part is Σ_{r≠k} s_r w_rᵀ(dΦ_s(T)/dp)s_k/(μ_k − μ_r),
// dΦ_s(T)/dp from CVODES forward sensitivities (independent of Eqs. 26-31 and of any quadrature).
inline double largestShiftedMonodromyError(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                                    const EigenvectorSensitivity& derivatives, const ParameterSelection& selection,
                                    int j) {
  const ObservedFrom observed(system, analysis.azimuths[j], true);
  FloquetOptions options;
  options.azimuth_steps = 4;
  const FloquetAnalysis shifted = analyzeFloquet(observed, options);
  const auto monodromy = integrateTransitionMatrix(observed, options.integrator, 1, &selection);
  const int n = analysis.dimension;
  double worst = 0;
  for (int i = 0; i < selection.size(); ++i) {
    const ComplexMatrix G = shifted.V[0].transpose() * monodromy.dphi_dp_end[i].cast<Complex>() * shifted.U[0];
    for (int k = 0; k < n; ++k) {
      int same = 0;  // the shifted analysis's mode with k's multiplier
      for (int q = 1; q < n; ++q)
        if (std::abs(shifted.modes[q].multiplier - analysis.modes[k].multiplier) <
            std::abs(shifted.modes[same].multiplier - analysis.modes[k].multiplier))
          same = q;
      ComplexVector reference = ComplexVector::Zero(n);
      for (int r = 0; r < n; ++r)
        if (r != same)
          reference += shifted.U[0].col(r) * (G(r, same) / (shifted.modes[same].multiplier - shifted.modes[r].multiplier));
      // The shifted s_k is α u_k(ψ_j), α = v_k(ψ_j)ᵀ s_k; its derivative's transverse part is α times ours.
      reference /= analysis.V[j].col(k).cwiseProduct(shifted.U[0].col(same)).sum();
      const ComplexVector du = derivatives.dU[i][j].col(k);
      const ComplexVector transverse = du - analysis.U[j].col(k) * analysis.V[j].col(k).cwiseProduct(du).sum();
      worst = std::max(worst, (transverse - reference).cwiseAbs().maxCoeff() / reference.cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

}  // namespace rotorsens::testing
