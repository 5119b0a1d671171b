#pragma once
/// \file bench_common.hpp
/// Bench-local systems and helpers shared by rotorsens_bench (Google Benchmark timings) and
/// rotorsens_bench_summary (accuracy, ratios, report). Nothing here is part of the library.
///
/// The library's models have few distinct parameters (hover 4, flapping blade 3, forward-flight
/// rotor 25). To reach P = 32 on the small models, two bench-local models (same Model concept as
/// include/rotorsens/autodiff_system.hpp) add genuine extra parameters that enter A(ψ):
///  * HoverRotorBody32: the hover rotor-body of models::RotorBodyHover (γ, ν_β, I_p, I_q) plus
///    25 stiffness perturbations δ_k added to K(k/5, k%5) and 3 damping perturbations added to
///    the blade flap damping C(m, m), all default 0 (so A(ψ) is the library model's exactly);
///  * FlappingBlade32: models::FlappingBlade (γ, k_β, μ) plus 29 harmonic stiffness perturbations
///    δ_m: stiffness += δ_m cos(mψ) (m = 1..15) or δ_m sin(mψ) (m = 1..14), default 0.
/// The forward-flight blade uses its 25 real parameters (P stops at 25).

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rotorsens/autodiff_system.hpp"
#include "rotorsens/chain_rule.hpp"
#include "rotorsens/finite_difference.hpp"
#include "rotorsens/floquet.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"
#include "rotorsens/trim/trim.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::bench {

constexpr int kExtraHover = 28;
constexpr int kExtraBlade = 29;

struct HoverRotorBody32 {
  template <class S>
  struct Parameters {
    models::RotorBodyHover::Parameters<S> base;
    S delta[kExtraHover];
    Parameters() {
      for (auto& d : delta) d = S(0.0);
    }
  };

  static std::string deltaName(int k) {
    return k < 25 ? "stiffness_perturbation_" + std::to_string(k / 5) + std::to_string(k % 5)
                  : "damping_perturbation_" + std::to_string(k - 25);
  }
  static const std::vector<std::string>& deltaNames() {
    static const std::vector<std::string> names = [] {
      std::vector<std::string> out;
      for (int k = 0; k < kExtraHover; ++k) out.push_back(deltaName(k));
      return out;
    }();
    return names;
  }

  template <class P, class F>
  static void visit(P& p, F&& f) {
    models::RotorBodyHover::visit(p.base, f);
    for (int k = 0; k < kExtraHover; ++k) f(deltaNames()[k].c_str(), p.delta[k]);
  }

  static constexpr int kDimension = models::RotorBodyHover::kDimension;
  static constexpr bool kTimeInvariant = false;
  static std::vector<std::string> stateNames() { return models::RotorBodyHover::stateNames(); }

  template <class S>
  static void systemMatrix(const S& psi, const Parameters<S>& p, MatrixX<S>& A) {
    MatrixX<S> M, C, K;
    models::RotorBodyHover::structuralMatrices(psi, p.base, M, C, K);
    for (int k = 0; k < 25; ++k) K(k / 5, k % 5) += p.delta[k];
    for (int m = 0; m < 3; ++m) C(m, m) += p.delta[25 + m];
    secondOrderToFirstOrder(M, C, K, A);
  }

  static std::string modeLabel(const Vector& participation) {
    return models::RotorBodyHover::modeLabel(participation);
  }
  static std::vector<std::string> modeLabelNames() { return models::RotorBodyHover::modeLabelNames(); }
};

struct FlappingBlade32 {
  template <class S>
  struct Parameters {
    models::FlappingBlade::Parameters<S> base;
    S delta[kExtraBlade];
    Parameters() {
      for (auto& d : delta) d = S(0.0);
    }
  };

  static int harmonic(int k) { return k < 15 ? k + 1 : k - 14; }
  static bool isCosine(int k) { return k < 15; }
  static const std::vector<std::string>& deltaNames() {
    static const std::vector<std::string> names = [] {
      std::vector<std::string> out;
      for (int k = 0; k < kExtraBlade; ++k)
        out.push_back(std::string(isCosine(k) ? "stiffness_cos_" : "stiffness_sin_") +
                      std::to_string(harmonic(k)));
      return out;
    }();
    return names;
  }

  template <class P, class F>
  static void visit(P& p, F&& f) {
    models::FlappingBlade::visit(p.base, f);
    for (int k = 0; k < kExtraBlade; ++k) f(deltaNames()[k].c_str(), p.delta[k]);
  }

  static constexpr int kDimension = 2;
  static constexpr bool kTimeInvariant = false;
  static std::vector<std::string> stateNames() { return models::FlappingBlade::stateNames(); }

  template <class S>
  static void systemMatrix(const S& psi, const Parameters<S>& p, MatrixX<S>& A) {
    using std::cos;
    using std::sin;
    models::FlappingBlade::systemMatrix(psi, p.base, A);
    for (int k = 0; k < kExtraBlade; ++k) {
      const S arg = S(double(harmonic(k))) * psi;
      A(1, 0) -= p.delta[k] * (isCosine(k) ? cos(arg) : sin(arg));
    }
  }

  static std::string modeLabel(const Vector&) { return "flap"; }
  static std::vector<std::string> modeLabelNames() { return {"flap"}; }
};

/// The forward-flight blade with the trim frozen at a given trim result: setParameter rebuilds
/// the system at the new parameters around the *same* trim (no re-trim) and derivatives are the
/// partial ones (setTotalDerivatives(false)). Finite differences of this system exclude the trim's
/// share of the cost, like the adjoint / chain rule with totalDerivatives() false.
/// (The inflow ratio stays the trim's in systemMatrix, whereas the library's partial derivatives
/// let it follow C_T, μ, α through momentum theory; so this is for timing, not for accuracy.)
class FrozenTrimSystem final : public PeriodicSystem {
 public:
  FrozenTrimSystem(const trim::RotorParameters& parameters, const trim::TrimOptions& options,
                   trim::TrimResult trim)
      : parameters_(parameters), options_(options), trim_(std::move(trim)) {
    rebuild();
  }
  FrozenTrimSystem(const FrozenTrimSystem& other)
      : PeriodicSystem(other), parameters_(other.parameters_), options_(other.options_), trim_(other.trim_) {
    rebuild();
  }
  int dimension() const override { return trim::kStates; }
  bool isTimeInvariant() const override { return false; }
  bool azimuthallySmooth() const override { return system_->azimuthallySmooth(); }
  std::vector<IntegrandFeature> integrandFeatures() const override { return system_->integrandFeatures(); }
  std::vector<std::string> stateNames() const override { return system_->stateNames(); }
  std::vector<std::string> parameterNames() const override { return trim::rotorParameterNames(); }
  double parameter(const std::string& name) const override {
    return trim::rotorParameter(parameters_, name);
  }
  void setParameter(const std::string& name, double value) override {
    trim::setRotorParameter(parameters_, name, value);
    rebuild();
  }
  double parameterScale(const std::string& name) const override {
    return trim::rotorParameterScale(name);
  }
  std::unique_ptr<PeriodicSystem> clone() const override {
    return std::make_unique<FrozenTrimSystem>(*this);
  }
  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override { system_->systemMatrix(psi, A); }
  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override {
    system_->systemMatrixDerivatives(psi, selected, A, dA);
  }
  std::vector<std::string> modeLabels(const std::vector<Vector>& participations,
                                      const std::vector<int>& partner) const override {
    return system_->modeLabels(participations, partner);
  }
  std::vector<int> labelStates(const std::string& label) const override { return system_->labelStates(label); }
  std::vector<std::string> possibleModeLabels() const override { return system_->possibleModeLabels(); }
  std::vector<std::string> modelNotes() const override { return system_->modelNotes(); }

 private:
  void rebuild() {
    system_ = std::make_unique<trim::TrimmedBladeSystem>(parameters_, options_, trim_);
    system_->setTotalDerivatives(false);
  }
  trim::RotorParameters parameters_;
  trim::TrimOptions options_;
  trim::TrimResult trim_;
  std::unique_ptr<trim::TrimmedBladeSystem> system_;
};

/// Forward-flight rotor parameters of the benchmark (μ = 0.3, everything else the defaults).
inline trim::RotorParameters forwardFlightParameters() {
  trim::RotorParameters p;
  p.advance_ratio = 0.3;
  return p;
}

/// Parameter order used for the first P parameters of each benchmark system.
inline std::vector<std::string> hoverParameterOrder() {
  std::vector<std::string> names{"lock_number", "nu_beta", "roll_inertia", "pitch_inertia"};
  for (const auto& d : HoverRotorBody32::deltaNames()) names.push_back(d);
  return names;
}
inline std::vector<std::string> bladeParameterOrder() {
  std::vector<std::string> names{"lock_number", "k_beta", "advance_ratio"};
  for (const auto& d : FlappingBlade32::deltaNames()) names.push_back(d);
  return names;
}
/// The structural and aerodynamic parameters a designer varies first, then the rest.
inline std::vector<std::string> forwardFlightParameterOrder() {
  std::vector<std::string> names{"lock_number", "lag_frequency", "pitch_frequency", "flap_frequency"};
  for (const auto& name : trim::rotorParameterNames())
    if (indexOf(names, name) < 0) names.push_back(name);
  return names;
}

inline std::vector<std::string> firstNames(const std::vector<std::string>& order, int P) {
  return std::vector<std::string>(order.begin(), order.begin() + std::min<size_t>(P, order.size()));
}

inline const std::vector<int>& parameterCounts() {
  static const std::vector<int> counts{1, 2, 4, 8, 16, 32};
  return counts;
}

inline FloquetOptions plainOptions() {
  FloquetOptions options;
  options.modal_matrices = false;
  return options;
}
inline FloquetOptions modalOptions() {
  FloquetOptions options;
  options.modal_matrices = true;
  return options;
}

inline double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace rotorsens::bench
