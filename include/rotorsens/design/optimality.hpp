#pragma once
/// \file optimality.hpp
/// First-order optimality (Karush–Kuhn–Tucker) at a design, from its own objective and
/// constraint gradients: checked after every optimization, independently of the library's stopping
/// test (NLopt stops on small steps or objective changes and reports no multipliers).
///
/// With the objective f maximized subject to c_i(x) ≥ 0 and l ≤ x ≤ u, a local optimum has
/// multipliers μ ≥ 0 on the active constraints and bounds with
///   ∇f + Σ μ_i ∇c_i + Σ ν_lower e_j − Σ ν_upper e_j = 0.
/// Several flight conditions (maximize t ≤ measure_c) add the active measures with Σ μ_c = 1.
/// The multipliers are found by bound-constrained least squares (NLopt), in the optimizer's scaled
/// variables, with complementarity μ_i·c_i ≈ 0 fitted alongside (approximate KKT); the residual
/// left, relative to the objective's gradient, is the stationarity. A
/// multiplier is a shadow price: how fast the objective would grow per unit the constraint or
/// bound were relaxed (in the constraint's units; per unit of the variable for a bound).

#include <string>
#include <vector>

#include "rotorsens/design/optimizer.hpp"

namespace rotorsens::design {

struct ActiveConstraint {
  std::string name;        ///< a constraint name, "<variable> lower/upper bound", or "condition <c>"
  double value = 0;        ///< the constraint's value (at a bound: the distance to it)
  double multiplier = 0;   ///< ≥ 0
};

struct OptimalityCheck {
  bool available = false;
  std::string reason;      ///< why not (no gradients, failed design)
  /// max-norm of the stationarity residual in the scaled design variables, relative to the
  /// largest of: the terms of the sum, the objective's gradient at the first design, and |f|
  /// (see checkOptimality); with several conditions, the larger of that and |1 − Σ μ_c|.
  double stationarity = 0;
  /// The largest violation of a constraint at the design (−min g_i, 0 if none is violated):
  /// KKT needs a feasible design, where a violated constraint's multiplier fits any gradient.
  double constraint_violation = 0;
  /// stationarity ≤ kFirstOrderOptimalStationarity at a design whose constraint_violation is
  /// within the constraint tolerance.
  bool first_order_optimal = false;
  std::vector<ActiveConstraint> active;
};

/// Stationarity below this passes: far above the multiplier fit's round-off, far below the residual
/// of a design that is still moving (a step of 1e-3 of a variable's scale from the optimum leaves
/// about that much, relative, on a smooth problem).
constexpr double kFirstOrderOptimalStationarity = 1e-4;

/// A constraint is a candidate for the active set when its value is below
/// max(10 · constraint_tolerance, kCandidateWindow × its gradient's max-norm in the scaled
/// variables), a bound when the design is within kCandidateWindow of the variable's range of it;
/// reported active when within kActiveWindow (a fixed variable has both bounds), or when the fit
/// gives it a multiplier.
constexpr double kCandidateWindow = 1e-3;
constexpr double kActiveWindow = 1e-6;

/// A constraint whose gradient (max-norm, scaled variables) is at most this fraction of the
/// objective's size (its gradient here or at the first design, or its value) is round-off: it
/// takes no multiplier (reported active, with multiplier 0, where it is at its boundary): above the
/// gradient of a root that does not move with the design (the hover rotor-body's free body: 1e-15
/// of the objective's by the adjoint and chain rule, 2e-11 by finite differences), far below one
/// the constraint could bind with (its multiplier would be 1e10 of the objective per unit).
constexpr double kRoundOffGradient = 1e-10;

/// The check at the result's design (its evaluation in the history must carry gradients). The
/// multipliers μ ≥ 0 of the candidates minimize the stationarity residual and the complementarity
/// residuals μ_j·slack_j together (a candidate off its boundary cannot take a multiplier for free:
/// an interior-point optimizer stops a little inside a weakly active bound). The stationarity is
/// the larger of the two residuals, relative to the largest term of the sum, the objective's
/// gradient at the first design, or the objective's value per scaled variable, whichever is
/// largest (an interior optimum has ∇f → 0, and may be the start).
OptimalityCheck checkOptimality(const DesignProblem& problem, const OptimizationResult& result,
                                double constraint_tolerance);

/// A library's "converged" that the check contradicts is not a solution: NLopt's relative-change
/// tests pass when its steps stall (e.g. every step after the start infeasible, the start kept as
/// the best feasible design) as well as at an optimum. With the check available and failed, the
/// result is marked not successful, the message saying why (the library's status is kept). A check
/// that is unavailable (gradient-free optimizer) changes nothing. Returns whether it demoted.
bool rejectUnconfirmedConvergence(const OptimalityCheck& check, OptimizationResult& result);

}  // namespace rotorsens::design
