#pragma once
/// \file trimmed_blade_system.hpp
/// The forward-flight blade linearized about its trim: Δẋ = D(ψ) Δx with
/// D(ψ) = ∂f/∂x(ψ, x₀(ψ); u, λ, p) (paper Eqs. 36–37), by automatic differentiation of the
/// nonlinear equations. Its ∂D/∂p are total derivatives through the trim:
///   dD/dp = ∂D/∂p + ∂D/∂x · dx₀(ψ)/dp + ∂D/∂u · du/dp
/// (second derivatives of f by nested AD; dx₀/dp and du/dp from trimSensitivity). Setting a
/// parameter re-trims (warm-started), so finite differences of any analysis re-trim too.

#include <map>
#include <memory>

#include "rotorsens/periodic_interpolant.hpp"
#include "rotorsens/periodic_system.hpp"
#include "rotorsens/trim/trim.hpp"

namespace rotorsens::trim {

/// The labels of the blade's modes: "flap", "lag", "pitch" (TrimmedBladeSystem::modeLabels).
std::vector<std::string> bladeModeLabels();

/// The advance ratio up to which the blade's strip theory is adequate in reverse flow
/// (docs/forward_flight_model.md, "What is neglected"); specs accept up to 0.9, with a note beyond.
constexpr double kAdequateAdvanceRatio = 0.55;

/// The caveats of the model at these parameters (above kAdequateAdvanceRatio: its reverse-flow
/// aerodynamics are not adequate), for a trim as for the analysis (TrimmedBladeSystem::modelNotes).
std::vector<std::string> rotorModelNotes(const RotorParameters& parameters);

class TrimmedBladeSystem final : public PeriodicSystem {
 public:
  /// Trims at `parameters`; throws TrimFailure (with the trim's reason) if the trim does not converge.
  TrimmedBladeSystem(const RotorParameters& parameters, const TrimOptions& options);
  /// From a trim already run at `parameters` (throws TrimFailure if it did not converge).
  TrimmedBladeSystem(const RotorParameters& parameters, const TrimOptions& options, TrimResult trim);

  int dimension() const override { return kStates; }
  bool isTimeInvariant() const override { return false; }
  /// No section of the lifting span [e_rc, 1] meets reverse flow (r + μ sin ψ > 0) when μ < e_rc.
  bool azimuthallySmooth() const override { return parameters_.advance_ratio < parameters_.root_cutout; }
  /// Where a strip-theory station (lifting span and tip region, models::spanRelativeWind) of the
  /// trimmed blade crosses the reverse-flow boundary U_T = 0: there U = √(U_T² + U_P²) nearly
  /// vanishes and D(ψ) has singularities at ψ ≈ c ± i|U_P|/|dU_T/dψ| (docs/models.md N-5). From
  /// the trimmed response in double, the crossings bracketed on a grid of kFeatureScanPoints
  /// azimuths and bisected; the width |U_P|/|dU_T/dψ| at the crossing. Computed once per trim.
  std::vector<IntegrandFeature> integrandFeatures() const override;
  static constexpr int kFeatureScanPoints = 720;
  std::vector<std::string> stateNames() const override { return bladeStateNames(); }
  /// (β̇, β, ζ̇, ζ, θ̇_e, θ_e): the states of every trimmed blade, known before any trim.
  static std::vector<std::string> bladeStateNames();
  std::vector<std::string> parameterNames() const override { return rotorParameterNames(); }
  double parameter(const std::string& name) const override { return rotorParameter(parameters_, name); }
  /// Sets the parameter and re-trims from the current trim, converged to the trim tolerance and
  /// then polished towards what the trim's integration resolves (differencingTrimOptions: finite
  /// differences divide the trim's residual by their step); throws TrimFailure if that fails.
  void setParameter(const std::string& name, double value) override;
  /// The residual max-norm of the trim.
  double definitionAccuracy() const override;
  double parameterScale(const std::string& name) const override { return rotorParameterScale(name); }
  /// number_of_blades: it cancels from the trim and the blade (bladeCountNote).
  std::string parameterNote(const std::string& name) const override;
  std::unique_ptr<PeriodicSystem> clone() const override;

  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override;
  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override;
  /// "flap", "lag" or "pitch": the largest displacement participation (β, ζ, θ_e).
  std::string modeLabel(const Vector& participation) const override;
  /// One pair per label, assigned jointly: each degree of freedom's displacement amplitude is
  /// normalized over the modes (so the soft, strongly coupled pitch does not outweigh the lag in
  /// the lag mode), then the assignment of pairs with the largest total share wins.
  std::vector<std::string> modeLabels(const std::vector<Vector>& participations,
                                      const std::vector<int>& partner) const override;
  /// The displacement the label names: β for "flap", ζ for "lag", θ_e for "pitch". A lag-labelled
  /// mode whose largest displacement is the soft pitch is then at its lag motion's frequency.
  std::vector<int> labelStates(const std::string& label) const override;
  std::vector<std::string> possibleModeLabels() const override { return bladeModeLabels(); }
  /// Above kAdequateAdvanceRatio: the reverse-flow aerodynamics are not adequate there.
  std::vector<std::string> modelNotes() const override;

  /// Total derivatives through the trim (default) or partial ones at a frozen trim (controls,
  /// periodic response and inflow held at the trim's values).
  void setTotalDerivatives(bool total) { total_derivatives_ = total; }
  bool totalDerivatives() const { return total_derivatives_; }

  const TrimResult& trim() const { return trim_; }
  const RotorParameters& rotorParameters() const { return parameters_; }
  /// The trim sensitivities for `selected` (computed once per selection).
  const TrimSensitivity& trimSensitivityFor(const std::vector<int>& selected) const;

 private:
  void retrim(const Eigen::Matrix<double, kUnknowns, 1>* warm_start, const TrimOptions& options);
  void adopt(TrimResult trim);

  RotorParameters parameters_;
  TrimOptions options_;
  TrimResult trim_;
  // The parameters and their state-independent part of f, in the scalar of D(ψ) (six state
  // directions, none on these), set once per parameter point for every right-hand side.
  using StateAutoDiff = FixedAutoDiff<kStates>;
  models::FlapLagTorsionParameters<StateAutoDiff> state_parameters_;
  models::BladeProperties<StateAutoDiff> state_properties_;
  PeriodicInterpolant response_;
  bool total_derivatives_ = true;
  struct Sensitivity {
    TrimSensitivity trim;
    PeriodicInterpolant response;  // dx₀(ψ)/dp, 6·P stacked
  };
  mutable std::map<std::vector<int>, std::shared_ptr<const Sensitivity>> sensitivities_;
  mutable std::shared_ptr<const std::vector<IntegrandFeature>> features_;  // of this trim, once asked for
};

}  // namespace rotorsens::trim
