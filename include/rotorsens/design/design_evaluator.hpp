#pragma once

#include <stdexcept>
/// \file design_evaluator.hpp
/// Evaluates a design problem at a design point: re-trim, Floquet, the tracked objective mode,
/// and the objective and constraints with their total gradients. Constraints are in the form
/// g_i(x) ≥ 0. With several flight conditions the objective is the smallest damping over them,
/// handled by the optimizers as an epigraph (one extra variable t, constraints m_c(x) − t ≥ 0).

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "rotorsens/design/design_problem.hpp"

namespace rotorsens::design {

/// Per flight condition, the outcome of the analysis at one design point.
struct ConditionResult {
  ComplexVector exponents;
  std::vector<std::string> labels;
  int objective_mode = -1;           ///< tracked mode index (Im ≥ 0 member)
  double measure = 0;                ///< objective measure of that mode
  Vector measure_gradient;           ///< d measure / dx (design variables)
  std::optional<trim::TrimResult> trim;
};

/// What the evaluator carries from one design point to the next, per condition: the trim unknowns
/// that warm-start the next trim, the tracked mode's eigenvector, and the frequencies on their
/// continuous branch. Recorded with every evaluation so that a resumed optimization continues
/// from exactly the state the interrupted one had.
/// The last frequency a constraint used for a mode label, where it is from and how it moves there:
/// the next design's Im λ takes the branch nearest it only across a step that moves it little.
struct TrackedFrequency {
  double value = 0;
  Vector design;    ///< the design it is from; empty: not recorded (a history written before)
  Vector gradient;  ///< d Im λ/dx there; empty without gradients
};

struct CarriedState {
  Vector trim_unknowns;                        ///< empty: none (the next trim starts cold)
  ComplexVector mode_vector;                   ///< empty: none yet
  std::map<std::string, TrackedFrequency> frequencies;  ///< label → last frequency used in a constraint
};

struct PointEvaluation {
  bool ok = false;
  std::string failure;               ///< why the point could not be evaluated
  Vector x;                          ///< design variable values
  std::vector<ConditionResult> conditions;
  std::vector<std::string> constraint_names;
  Vector constraints;                ///< g(x) ≥ 0
  Matrix constraint_gradients;       ///< rows: dg_i/dx
  double objective = 0;              ///< min over conditions of the measure
  /// The values (objective, constraints, every condition's exponents and labels) were computed:
  /// always when ok; also when only the gradients failed (refused by the method, e.g. N-8, or
  /// not finite: a defective root), whose evaluation keeps them with its failure.
  bool values_complete = false;
  double wall_seconds = 0;
  std::vector<CarriedState> carried; ///< the evaluator's state after this point, per condition
  /// Set when the point failed because the problem names a mode label the analysis does not have:
  /// where in the spec (JSON pointer); `failure` lists the labels the analysis has.
  std::string unknown_mode_path;
};

/// The design problem names a mode the model does not have (found at the initial design: bad
/// input, not a failure of the run).
struct UnknownModeError : std::invalid_argument {
  UnknownModeError(std::string spec_path, const std::string& message)
      : std::invalid_argument(message), path(std::move(spec_path)) {}
  std::string path;  ///< JSON pointer of the label in the spec
};

class DesignEvaluator {
 public:
  explicit DesignEvaluator(DesignProblem problem);

  const DesignProblem& problem() const { return problem_; }
  int dimension() const { return static_cast<int>(problem_.variables.size()); }
  Vector initialPoint() const;
  Vector lowerBounds() const;
  Vector upperBounds() const;

  /// Evaluates at x (design variable values), with gradients by the problem's method unless
  /// `gradients` is false. Never throws for a failing design point. Every evaluation is kept: a
  /// design evaluated before (exactly the same x, with gradients if they are asked for) is served
  /// from its result, failed or not, and the evaluator's state is set back to the one recorded with
  /// it (as if it had been evaluated again), without a trim or a Floquet analysis. While a replay
  /// is pending, the recorded evaluations are served instead (below).
  const PointEvaluation& evaluate(const Vector& x, bool gradients = true);
  PointEvaluation evaluateWith(const Vector& x, SensitivityMethod method, bool gradients = true);

  /// Resuming an interrupted optimization: the evaluations an earlier run of the same problem
  /// recorded, in order. evaluate() serves them while the optimizer asks for the same points (the
  /// optimizers are deterministic, so it retraces its path at no cost), restoring the carried
  /// state recorded with each; at the first point beyond the record (or different from it)
  /// evaluation goes on for real from exactly the state the recorded run had there.
  void replay(std::vector<PointEvaluation> recorded);
  int replayed() const { return replay_position_; }
  /// The optimizer asked for a point other than the recorded one (a changed problem).
  bool replayDiverged() const { return replay_diverged_; }
  bool lastWasReplayed() const { return last_replayed_; }
  /// The last evaluate() served the result of a design evaluated (or replayed) earlier.
  bool lastWasReused() const { return last_reused_; }
  /// The evaluation evaluate() returned last (failed ones included).
  const PointEvaluation& lastEvaluation() const { return cache_; }

  long trims() const { return trims_; }
  long floquetAnalyses() const { return floquet_analyses_; }

 private:
  PointEvaluation evaluatePoint(const Vector& x, SensitivityMethod method, bool gradients);
  std::vector<CarriedState> carriedState() const;
  void restore(const std::vector<CarriedState>& state);

  DesignProblem problem_;
  PointEvaluation cache_;                   ///< what evaluate() returned last
  /// Every evaluation evaluate() computed or replayed, in order, with whether it has gradients.
  std::vector<std::pair<PointEvaluation, bool>> evaluated_;
  std::vector<PointEvaluation> replay_;
  int replay_position_ = 0;
  bool replay_diverged_ = false, last_replayed_ = false, last_reused_ = false;
  std::vector<ComplexVector> previous_mode_vectors_;  ///< per condition: eigenvector of the tracked mode
  /// Per condition and label, the last frequency used in a constraint: the integer branch of
  /// Im λ is chosen nearest to it, so a change of the dominant harmonic does not jump the constraint.
  std::vector<std::map<std::string, TrackedFrequency>> previous_frequencies_;
  long trims_ = 0, floquet_analyses_ = 0;
};

}  // namespace rotorsens::design
