#pragma once
/// \file trim.hpp
/// Newton–Raphson trim of the forward-flight flap-lag-torsion rotor (paper, "The rotor is trimmed
/// for the given weight and for zero steady-state hub rolling and pitching moments").
///
/// Unknowns z = (θ₀, θ₁c, θ₁s, x₀) with x₀ the blade state at ψ = 0 (6). Residuals (9):
///   x(2π; z) − x₀ = 0                      periodic blade response (shooting)
///   C_T(z) − C_T,target = 0,  C_Mx(z) = 0, C_My(z) = 0   rotor loads averaged over one revolution
/// with the loads integrated as quadrature states of the same ODE. The Jacobian ∂R/∂z comes
/// exactly from CVODES forward sensitivities (seeded by automatic differentiation), so Newton
/// converges quadratically. Inflow: uniform, momentum theory at the target C_T.

#include <limits>
#include <string>
#include <vector>

#include "rotorsens/models/flap_lag_torsion_blade.hpp"
#include "rotorsens/transition_matrix.hpp"

namespace rotorsens::trim {

using RotorParameters = models::FlapLagTorsionParameters<double>;
constexpr int kStates = 6;
constexpr int kUnknowns = 9;  ///< 3 controls + 6 initial states

/// Names of the rotor parameters (FlapLagTorsionParameters, in declaration order).
std::vector<std::string> rotorParameterNames();
/// Reads / writes a parameter by name; throw UnknownParameterError.
double rotorParameter(const RotorParameters& p, const std::string& name);
void setRotorParameter(RotorParameters& p, const std::string& name, double value);
/// Typical magnitude of a rotor parameter: 0.01 for chordwise offsets, chord, k_m and C_T;
/// 0.1 for angles (rad), hinge offset and root cutout; 1 otherwise.
double rotorParameterScale(const std::string& name);
/// Why number_of_blades N has no effect on the trimmed isolated blade (docs/models.md): the blade's
/// loads carry κ_c = aσ/(Nγ) (FF-19) and the rotor's coefficients sum N of them (N/2π), so N
/// cancels at the given solidity σ, an input of its own; the trim, the exponents and their
/// derivatives do not depend on it. The note analyze, sweep and optimize give where it is studied.
std::string bladeCountNote();

struct TrimOptions {
  double tolerance = 1e-10;   ///< max-norm of the residual (rad for periodicity, coefficients for loads)
  /// Below `tolerance` (0: off): once the residual meets `tolerance`, full Newton steps go on
  /// towards this as long as each gains at least tenfold (the quadratic convergence; where one does
  /// not, the residual is at its integration floor and the trim stops there, converged). Set by
  /// what differences trims (differencingTrimOptions): a user's loose tolerance divided by a
  /// finite-difference step was the derivative's error (1e-3 / 1e-4).
  double polish_tolerance = 0;
  int max_iterations = 30;
  /// Where Newton from the blade-element guess fails, trim again by continuation from the default
  /// rotor (RotorParameters{}) along the straight path of the parameters, warm-starting each trim
  /// from the previous one (a cold start only; a warm start that fails is the caller's to retry).
  bool continuation = true;
  int samples = 64;           ///< response samples over one revolution (interpolation nodes)
  /// CVODES settings; fewer steps per output interval than for Φ, so a diverging trial point of
  /// the Newton iteration fails fast (CV_TOO_MUCH_WORK) instead of grinding.
  IntegratorOptions integrator = [] {
    IntegratorOptions o;
    o.max_steps = 5000;
    return o;
  }();
};

/// `options` for a trim that finite differences divide by a step: polish_tolerance at what the
/// trim's integration resolves, 10 × its relative tolerance (at least 1e-14), where below `tolerance`.
TrimOptions differencingTrimOptions(TrimOptions options);

struct TrimIteration {
  int iteration = 0;
  double residual_norm = 0;   ///< max-norm of R before the step
  double step_norm = 0;       ///< max-norm of the Newton step taken (0: none, the line search failed)
  double step_fraction = 1;   ///< line-search fraction of the full Newton step (0: no step was taken)
};

/// A fixed-size matrix of NaN: "not computed", written as null.
template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> notComputed() {
  return Eigen::Matrix<double, Rows, Cols>::Constant(std::numeric_limits<double>::quiet_NaN());
}

/// A trim outcome: never passed on as converged when it is not.
struct TrimResult {
  bool converged = false;
  std::string reason;                    ///< why it stopped ("converged", "max iterations", …)
  std::vector<TrimIteration> history;
  // NaN until a shooting has computed them: a trim whose first integration fails has no z, R or
  // loads, and Eigen leaves fixed-size matrices uninitialised (they were written out as garbage).
  Eigen::Matrix<double, kUnknowns, 1> unknowns = notComputed<kUnknowns, 1>();  ///< z = (θ₀, θ₁c, θ₁s, x₀)
  Eigen::Matrix<double, kUnknowns, 1> residual = notComputed<kUnknowns, 1>();  ///< R(z) at the returned z
  Eigen::Matrix<double, kUnknowns, kUnknowns> jacobian = notComputed<kUnknowns, kUnknowns>();  ///< ∂R/∂z there
  double inflow_ratio = 0;               ///< λ, positive down through the disk
  Eigen::Vector3d rotor_loads = notComputed<3, 1>();  ///< (C_T, C_Mx roll, C_My pitch) of the returned z
  std::vector<double> azimuths;          ///< ψ_j = 2πj/samples
  std::vector<Vector> response;          ///< x(ψ_j) (dim 6 each)
  /// S_z(ψ_j) = ∂x(ψ_j)/∂z (6 × 9 each) at the returned z, from the same shooting as `jacobian`;
  /// trimSensitivity reuses it (and integrates all 9 + P directions when it is empty).
  std::vector<Matrix> response_sensitivities;
  long rhs_evaluations = 0;               ///< every shooting's, the continuation's included
  /// How the trim was reached where the blade-element start failed (empty: directly).
  std::string start;
  int continuation_trims = 0;             ///< trims along the continuation path (0: none was tried)

  models::BladeControls<double> controls() const { return {unknowns(0), unknowns(1), unknowns(2)}; }
};

/// The continuation's limits: its step along the path (a fraction of it) and its number of trims.
constexpr double kMinimumContinuationStep = 1.0 / 64;
constexpr int kMaximumContinuationTrims = 16;

/// Trims the rotor. `warm_start` (z from a nearby trim) replaces the blade-element first guess;
/// without one, a failed start is retried by continuation (TrimOptions::continuation).
TrimResult trimRotor(const RotorParameters& parameters, const TrimOptions& options,
                     const Eigen::Matrix<double, kUnknowns, 1>* warm_start = nullptr);

/// Derivatives of the converged trim with respect to rotor parameters, by the implicit function
/// theorem: dz/dp = −(∂R/∂z)⁻¹ ∂R/∂p, and along the response dx₀(ψ)/dp = S_z(ψ) dz/dp + S_p(ψ).
struct TrimSensitivity {
  std::vector<int> parameters;           ///< indices into rotorParameterNames()
  Matrix dunknowns_dp;                   ///< 9 × P
  std::vector<Matrix> dresponse_dp;      ///< per sample ψ_j: 6 × P
};

TrimSensitivity trimSensitivity(const RotorParameters& parameters, const TrimResult& trim,
                                const std::vector<int>& parameter_indices, const TrimOptions& options);

/// A trim that did not converge, where a converged one is required (finite differences, design points).
class TrimFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rotorsens::trim
