#pragma once
/// \file optimizer.hpp
/// Maximizes a design problem's damping with NLopt (LD_SLSQP, LD_MMA, LD_CCSAQ, LN_COBYLA) or
/// Ipopt (a TNLP with the limited-memory Hessian), gradients from the problem's sensitivity method.
///
/// A design point that cannot be evaluated (trim does not converge, integrator failure) is handled
/// as each library expects: NLopt is stopped (forced stop) with the best point kept; Ipopt gets
/// `false` from the evaluation and cuts its step. Either way it is recorded in the history.

#include <functional>
#include <string>
#include <vector>

#include "rotorsens/design/design_evaluator.hpp"

namespace rotorsens::design {

enum class Algorithm { NloptSlsqp, NloptMma, NloptCcsaq, NloptCobyla, Ipopt };

/// "nlopt_slsqp", "nlopt_mma", "nlopt_ccsaq", "nlopt_cobyla", "ipopt".
const char* algorithmName(Algorithm algorithm);
bool parseAlgorithm(const std::string& name, Algorithm* algorithm);

struct OptimizerOptions {
  Algorithm algorithm = Algorithm::NloptSlsqp;
  int max_evaluations = 60;
  double relative_tolerance = 1e-7;    ///< NLopt xtol_rel / ftol_rel; Ipopt tol
  double constraint_tolerance = 1e-8;  ///< feasibility tolerance on g ≥ 0
};

struct HistoryEntry {
  int evaluation = 0;
  Vector x;
  bool ok = false;
  std::string failure;
  double objective = 0;
  Vector constraints;
  double gradient_norm = 0;
  bool has_gradients = false;  ///< the gradients below were computed (not for a gradient-free optimizer)
  double wall_seconds = 0;
  bool feasible = false;
  /// Everything the optimizer used, so that a resumed run can replay the evaluation exactly:
  /// per condition the objective measure and its gradient, the constraint names and Jacobian.
  /// A design whose values were computed but not its gradients (e.g. refused, N-8) has them all
  /// with its failure, gradients NaN; `objective` too (NaN for any other failed design).
  std::vector<double> measures;
  std::vector<Vector> measure_gradients;
  /// Per condition the analysis's exponents and mode labels (in mode order), whenever computed.
  std::vector<ComplexVector> exponents;
  std::vector<std::vector<std::string>> labels;
  std::vector<std::string> constraint_names;
  Matrix constraint_gradients;
  std::vector<CarriedState> carried;  ///< the evaluator's state after it (for a resume)
  bool replayed = false;       ///< served from a resumed run's record, not evaluated
};

struct OptimizationResult {
  bool success = false;        ///< the library reported convergence at a feasible point
  bool feasible = false;       ///< x satisfies every constraint (within constraint_tolerance)
  std::string status;          ///< the library's return code
  std::string message;         ///< what happened, in words
  Vector x;                    ///< best feasible point (or the least violating one if none)
  double objective = 0;
  int evaluations = 0;         ///< designs evaluated (= history entries), each once
  /// Requests for a design evaluated earlier (not the one just evaluated), served from its result
  /// instead of evaluating it again; they add no history entry.
  int reused_evaluations = 0;
  int iterations = 0;          ///< Ipopt iterations; NLopt: evaluations
  long trims = 0, floquet_analyses = 0;
  double wall_seconds = 0;
  std::vector<HistoryEntry> history;
};

/// The evaluation a history entry records (for DesignEvaluator::replay).
PointEvaluation recordedEvaluation(const HistoryEntry& entry);

/// Runs the optimizer; `on_evaluation` (may be empty) sees every evaluation as it happens (the
/// program appends it to the history file, so an interrupted run loses nothing).
OptimizationResult optimize(DesignEvaluator& evaluator, const OptimizerOptions& options,
                            const std::function<void(const HistoryEntry&)>& on_evaluation = {});

}  // namespace rotorsens::design
