#include "rotorsens/design/optimizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <nlopt.hpp>

namespace rotorsens::design {
namespace {

using Clock = std::chrono::steady_clock;

// The optimizer's view: scaled variables y = x / scale (plus the epigraph variable t with several
// conditions), objective to maximize, constraints c(y) ≥ 0.
class ScaledProblem {
 public:
  ScaledProblem(DesignEvaluator& evaluator, const OptimizerOptions& options,
                const std::function<void(const HistoryEntry&)>& on_evaluation, bool gradients)
      : evaluator_(evaluator), options_(options), on_evaluation_(on_evaluation), gradients_(gradients) {
    const auto& vars = evaluator.problem().variables;
    for (const auto& v : vars) scale_.push_back(v.scale);
    lower_ = evaluator.lowerBounds();
    upper_ = evaluator.upperBounds();
    epigraph_ = evaluator.problem().conditions.size() > 1;
  }

  int variables() const { return static_cast<int>(scale_.size()) + (epigraph_ ? 1 : 0); }
  bool epigraph() const { return epigraph_; }
  /// The design at y, inside the user's bounds: an optimizer may step a rounding error past a
  /// bound (Ipopt relaxes them by default), and the model is never evaluated outside them.
  Vector designOf(const double* y) const {
    Vector x(scale_.size());
    for (size_t i = 0; i < scale_.size(); ++i) x(i) = std::clamp(y[i] * scale_[i], lower_(i), upper_(i));
    return x;
  }
  double scale(int i) const { return scale_[i]; }

  /// Evaluates at y; false if the design point failed (recorded in the history). `request`: the
  /// call is the optimizer's request for the design (NLopt's objective, which its max_evaluations
  /// counts; Ipopt's eval_f), not a second function (constraints, gradients) at the same design.
  const PointEvaluation* evaluate(const double* y, bool request = false) {
    const Vector x = designOf(y);
    const PointEvaluation* e = &evaluator_.evaluate(x, gradients_);
    if (e->ok && expected_constraints_ >= 0 && constraintCount(*e) != expected_constraints_) {
      // The optimizers need a fixed set of constraints: a point where it changed (a mode label
      // appeared or vanished) is treated as a point that cannot be evaluated.
      structure_changed_ = *e;
      structure_changed_.ok = false;
      structure_changed_.failure = "the constraint set changed (" + std::to_string(constraintCount(*e)) + " instead of " +
                                   std::to_string(expected_constraints_) + "): the mode labels changed";
      e = &structure_changed_;
    }
    // A design evaluated before is served from its result (DesignEvaluator::evaluate) and is not
    // a new evaluation: the history has each design once, and its numbering stays that of the
    // evaluations (a resumed run replays exactly these).
    // Counted as reused: a request for an earlier design, or a second request for the last one
    // (SLSQP asks for its last design again; only the objective and constraints of one request
    // at the same design are one evaluation).
    if (!evaluator_.lastWasReused()) {
      record(*e);
      requested_recorded_ = request;
    } else if (!(recorded_.size() == x.size() && recorded_ == x)) {
      ++result_.reused_evaluations;
    } else if (request) {
      if (requested_recorded_) ++result_.reused_evaluations;
      requested_recorded_ = true;
    }
    return e->ok ? e : nullptr;
  }
  void fixConstraintCount(int m) { expected_constraints_ = m; }

  /// Gradient-based function scaling, fixed at the first point: each function is divided by the
  /// largest entry of its gradient in the scaled variables, so objective and constraints all
  /// change by O(1) across the design space (standard practice; Ipopt's own rule only scales down).
  void fixFunctionScaling(const PointEvaluation& e) {
    auto factorOf = [](double largest) { return 1.0 / std::min(std::max(largest, 1e-3), 1e3); };
    objective_factor_ = epigraph_ ? 1.0 : factorOf(objectiveGradientRaw(e).lpNorm<Eigen::Infinity>());
    Vector c;
    Matrix J;
    constraint_factor_.clear();
    constraintsRaw(e, 0.0, c, J);
    for (Eigen::Index i = 0; i < c.size(); ++i) constraint_factor_.push_back(factorOf(J.row(i).lpNorm<Eigen::Infinity>()));
  }

  /// Constraint values in the optimizer's form c ≥ 0 (epigraph rows first), and ∂c/∂y (rows).
  int constraintCount(const PointEvaluation& e) const {
    return static_cast<int>(e.constraints.size()) + (epigraph_ ? static_cast<int>(e.conditions.size()) : 0);
  }
  void constraints(const PointEvaluation& e, double t, Vector& c, Matrix& J) const {
    constraintsRaw(e, t, c, J);
    for (Eigen::Index i = 0; i < c.size() && i < static_cast<Eigen::Index>(constraint_factor_.size()); ++i) {
      c(i) *= constraint_factor_[i];
      J.row(i) *= constraint_factor_[i];
    }
  }
  void constraintsRaw(const PointEvaluation& e, double t, Vector& c, Matrix& J) const {
    const int P = static_cast<int>(scale_.size());
    const int m = constraintCount(e);
    c.resize(m);
    J.setZero(m, variables());
    int row = 0;
    if (epigraph_)
      for (const auto& condition : e.conditions) {
        c(row) = condition.measure - t;
        for (int i = 0; i < P; ++i) J(row, i) = condition.measure_gradient(i) * scale_[i];
        J(row, P) = -1.0;
        ++row;
      }
    for (Eigen::Index k = 0; k < e.constraints.size(); ++k, ++row) {
      c(row) = e.constraints(k);
      for (int i = 0; i < P; ++i) J(row, i) = e.constraint_gradients(k, i) * scale_[i];
    }
  }
  double objective(const PointEvaluation& e, double t) const { return objective_factor_ * (epigraph_ ? t : e.objective); }
  Vector objectiveGradient(const PointEvaluation& e) const { return objective_factor_ * objectiveGradientRaw(e); }
  Vector objectiveGradientRaw(const PointEvaluation& e) const {
    Vector g = Vector::Zero(variables());
    if (epigraph_) {
      g(variables() - 1) = 1.0;
    } else {
      for (size_t i = 0; i < scale_.size(); ++i) g(i) = e.conditions[0].measure_gradient(i) * scale_[i];
    }
    return g;
  }

  OptimizationResult& result() { return result_; }
  /// Whether some evaluated design satisfied every constraint (within the tolerance).
  bool foundFeasible() const { return has_best_; }
  double leastViolation() const { return least_violation_; }

 private:
  void record(const PointEvaluation& e) {
    recorded_ = e.x;
    HistoryEntry h;
    h.evaluation = static_cast<int>(result_.history.size()) + 1;
    h.x = e.x;
    h.ok = e.ok;
    h.failure = e.failure;
    h.objective = e.ok || e.values_complete ? e.objective : NAN;
    h.constraints = e.constraints;
    h.wall_seconds = e.wall_seconds;
    h.has_gradients = e.ok && gradients_;
    if (h.has_gradients) {
      double norm = 0;
      for (const auto& c : e.conditions) norm = std::max(norm, c.measure_gradient.norm());
      h.gradient_norm = norm;
    }
    for (const auto& c : e.conditions) {
      h.measures.push_back(c.measure);
      h.measure_gradients.push_back(c.measure_gradient);
      h.exponents.push_back(c.exponents);
      h.labels.push_back(c.labels);
    }
    h.constraint_names = e.constraint_names;
    h.constraint_gradients = e.constraint_gradients;
    h.carried = e.carried;
    h.replayed = evaluator_.lastWasReplayed();
    h.feasible = e.ok && (e.constraints.size() == 0 || e.constraints.minCoeff() >= -options_.constraint_tolerance);
    if (h.feasible && (!has_best_ || h.objective > result_.objective)) {
      has_best_ = true;
      result_.x = e.x;
      result_.objective = h.objective;
    }
    if (!has_best_ && e.ok) {  // no feasible point yet: keep the least violating one
      const double violation = -e.constraints.minCoeff();
      if (result_.x.size() == 0 || violation < least_violation_) {
        least_violation_ = violation;
        result_.x = e.x;
        result_.objective = h.objective;
      }
    }
    result_.history.push_back(h);
    if (on_evaluation_) on_evaluation_(h);
  }

  DesignEvaluator& evaluator_;
  const OptimizerOptions& options_;
  const std::function<void(const HistoryEntry&)>& on_evaluation_;
  bool gradients_;
  std::vector<double> scale_;
  Vector lower_, upper_;
  bool epigraph_ = false;
  Vector recorded_;
  bool requested_recorded_ = false;  // the last recorded design has had its request (see evaluate)
  bool has_best_ = false;
  double least_violation_ = HUGE_VAL;
  int expected_constraints_ = -1;
  double objective_factor_ = 1.0;
  std::vector<double> constraint_factor_;
  PointEvaluation structure_changed_;
  OptimizationResult result_;
};

// ---------------- NLopt ----------------
struct NloptContext {
  ScaledProblem* problem;
  std::string failure;
};

double nloptObjective(unsigned n, const double* y, double* grad, void* data) {
  auto* context = static_cast<NloptContext*>(data);
  const PointEvaluation* e = context->problem->evaluate(y, true);
  if (!e) {
    context->failure = context->problem->result().history.back().failure;
    throw nlopt::forced_stop();
  }
  const double t = context->problem->epigraph() ? y[n - 1] : 0.0;
  if (grad) {
    const Vector g = context->problem->objectiveGradient(*e);
    for (unsigned i = 0; i < n; ++i) grad[i] = g(i);
  }
  return context->problem->objective(*e, t);
}

void nloptConstraints(unsigned m, double* result, unsigned n, const double* y, double* grad, void* data) {
  auto* context = static_cast<NloptContext*>(data);
  const PointEvaluation* e = context->problem->evaluate(y);
  if (!e) {
    context->failure = context->problem->result().history.back().failure;
    throw nlopt::forced_stop();
  }
  Vector c;
  Matrix J;
  context->problem->constraints(*e, context->problem->epigraph() ? y[n - 1] : 0.0, c, J);
  // NLopt's form is fc(y) ≤ 0: fc = −c.
  for (unsigned i = 0; i < m; ++i) {
    result[i] = -c(i);
    if (grad)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = -J(i, j);
  }
}

const char* nloptResultName(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "NLOPT_SUCCESS";
    case nlopt::STOPVAL_REACHED: return "NLOPT_STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "NLOPT_FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "NLOPT_XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "NLOPT_MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "NLOPT_MAXTIME_REACHED";
    case nlopt::FAILURE: return "NLOPT_FAILURE";
    case nlopt::INVALID_ARGS: return "NLOPT_INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY: return "NLOPT_OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED: return "NLOPT_ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "NLOPT_FORCED_STOP";
    default: return "NLOPT_UNKNOWN";
  }
}

void runNlopt(ScaledProblem& problem, DesignEvaluator& evaluator, const OptimizerOptions& options,
              const PointEvaluation& first) {
  nlopt::algorithm algorithm = nlopt::LD_SLSQP;
  if (options.algorithm == Algorithm::NloptMma) algorithm = nlopt::LD_MMA;
  if (options.algorithm == Algorithm::NloptCcsaq) algorithm = nlopt::LD_CCSAQ;
  if (options.algorithm == Algorithm::NloptCobyla) algorithm = nlopt::LN_COBYLA;
  const int n = problem.variables();
  const int P = evaluator.dimension();
  nlopt::opt opt(algorithm, n);
  std::vector<double> lower(n), upper(n), y(n);
  for (int i = 0; i < P; ++i) {
    lower[i] = evaluator.lowerBounds()(i) / problem.scale(i);
    upper[i] = evaluator.upperBounds()(i) / problem.scale(i);
    y[i] = evaluator.initialPoint()(i) / problem.scale(i);
  }
  if (problem.epigraph()) {
    lower[n - 1] = -HUGE_VAL;
    upper[n - 1] = HUGE_VAL;
    y[n - 1] = first.objective;  // feasible start for the epigraph variable
  }
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  NloptContext context{&problem, ""};
  opt.set_max_objective(nloptObjective, &context);
  const int m = problem.constraintCount(first);
  if (m > 0) opt.add_inequality_mconstraint(nloptConstraints, &context, std::vector<double>(m, options.constraint_tolerance));
  opt.set_xtol_rel(options.relative_tolerance);
  // With several flight conditions the objective is the epigraph variable t ≤ every condition's
  // measure: t can stall for an iteration while the design still moves towards the max-min, and a
  // test on its relative change then stops far from the optimum. Only the step test applies there.
  if (!problem.epigraph()) opt.set_ftol_rel(options.relative_tolerance);
  opt.set_maxeval(options.max_evaluations);
  if (algorithm == nlopt::LN_COBYLA) {
    std::vector<double> step(n);
    // NLopt refuses a zero initial step, which a fixed design variable (lower = upper) had: it
    // threw "zero step size" after the initial design's evaluation, and the run failed with no
    // result.json. It takes 0.1 in the optimizer's units, as an unbounded one: its bounds
    // hold it, and every design is clamped to them before it is evaluated.
    for (int i = 0; i < n; ++i) {
      const double width = upper[i] - lower[i];
      step[i] = std::isfinite(width) && width > 0 ? 0.1 * width : 0.1;
    }
    opt.set_initial_step(step);
  }
  OptimizationResult& result = problem.result();
  // A design point that cannot be evaluated stops NLopt (forced stop). Then retry from the best
  // feasible point so far within a smaller box around it (a trust region); a run that converges
  // against a side of that box which is not an original bound grows the box again and goes on.
  std::vector<double> box_lower = lower, box_upper = upper;
  int retries = 0;
  for (int attempt = 0; attempt < 10; ++attempt) {
    retries = attempt;  // the restarts that ran (the last one set up may not run: 10 runs at most)
    double best = 0;
    bool failed_point = false;
    try {
      const nlopt::result r = opt.optimize(y, best);
      result.status = nloptResultName(r);
      result.success = r == nlopt::SUCCESS || r == nlopt::FTOL_REACHED || r == nlopt::XTOL_REACHED;
      result.message = result.success ? "converged" : "stopped: " + result.status;
      const int distinct = static_cast<int>(result.history.size());
      if (r == nlopt::MAXEVAL_REACHED) {
        // NLopt counts requests, repeats of a design included (served from its result): say how
        // the budget went, and blame the repeats only where they took a large share of it.
        result.message += " after " + std::to_string(distinct) + " distinct designs";
        if (result.reused_evaluations > 0)
          result.message += " and " + std::to_string(result.reused_evaluations) +
                            " requests for designs evaluated before (served from their results)";
        result.message += ": the evaluation budget (max_evaluations " + std::to_string(options.max_evaluations) +
                          ") ran out before convergence was confirmed";
        if (2 * result.reused_evaluations >= options.max_evaluations)
          result.message += "; most of it went on repeated designs (the optimizer's steps made no progress)";
      }
    } catch (const nlopt::forced_stop&) {
      failed_point = true;
      result.success = false;
      result.status = "NLOPT_FORCED_STOP";
      result.message = "stopped at a design point that could not be evaluated (" + context.failure +
                       "); the best feasible point so far is kept";
    } catch (const nlopt::roundoff_limited&) {
      result.status = "NLOPT_ROUNDOFF_LIMITED";
      result.success = true;
      result.message = "converged to round-off";
    } catch (const std::exception& failure) {
      result.status = "NLOPT_FAILURE";
      result.message = std::string("NLopt failed: ") + failure.what();
      break;
    }
    const int used = static_cast<int>(result.history.size());
    if (used >= options.max_evaluations || result.x.size() == 0) break;
    // Where the best point touches the temporary box (not an original bound), the box must grow.
    bool on_box_side = false;
    for (int i = 0; i < P; ++i) {
      const double yi = result.x(i) / problem.scale(i), tol = 1e-6 * (upper[i] - lower[i]);
      on_box_side |= (yi - box_lower[i] < tol && box_lower[i] > lower[i] + tol) ||
                     (box_upper[i] - yi < tol && box_upper[i] < upper[i] - tol);
    }
    if (!failed_point && !(result.success && on_box_side)) break;
    const double factor = failed_point ? 0.5 : 2.0;
    for (int i = 0; i < P; ++i) {
      const double centre = result.x(i) / problem.scale(i);
      const double half = std::min(0.5 * factor * (box_upper[i] - box_lower[i]), 0.5 * (upper[i] - lower[i]));
      box_lower[i] = std::max(lower[i], centre - half);
      box_upper[i] = std::min(upper[i], centre + half);
      y[i] = centre;
    }
    if (problem.epigraph()) y[n - 1] = result.objective;
    opt.set_lower_bounds(box_lower);
    opt.set_upper_bounds(box_upper);
    opt.set_maxeval(options.max_evaluations - used);
  }
  if (retries > 0)
    result.message += " (after " + std::to_string(retries) + " restart(s) in a trust-region box, because a design point could not be evaluated)";
  result.iterations = static_cast<int>(result.history.size());
}

// ---------------- Ipopt ----------------
class DesignTnlp final : public Ipopt::TNLP {
 public:
  DesignTnlp(ScaledProblem& problem, DesignEvaluator& evaluator, const PointEvaluation& first, int max_evaluations)
      : problem_(problem), evaluator_(evaluator), m_(problem.constraintCount(first)), first_objective_(first.objective),
        max_evaluations_(max_evaluations) {
    if (problem.epigraph()) {
      Vector c;
      Matrix J;
      problem.constraints(first, first.objective, c, J);
      const int P = evaluator.dimension();
      for (size_t row = 0; row < first.conditions.size(); ++row)
        epigraph_scale_ = std::max(epigraph_scale_, J.row(row).head(P).lpNorm<Eigen::Infinity>());
      epigraph_scale_ = std::min(std::max(epigraph_scale_, 1e-8), 1.0);
    }
  }

  // With several flight conditions: t moves by a measure's change while the design variables move
  // by O(1), so t, the objective and the rows t ≤ measure_c are scaled by the measures' largest
  // gradient (in the scaled design variables) at the first point. Unscaled, Ipopt's steps in the
  // design crawled (2 conditions of the trimmed rotor: 1e-5 per iteration).
  bool get_scaling_parameters(Ipopt::Number& obj_scaling, bool& use_x_scaling, Ipopt::Index n, Ipopt::Number* x_scaling,
                              bool& use_g_scaling, Ipopt::Index m, Ipopt::Number* g_scaling) override {
    use_x_scaling = use_g_scaling = problem_.epigraph();
    obj_scaling = problem_.epigraph() ? 1.0 / epigraph_scale_ : 1.0;
    if (!problem_.epigraph()) return true;
    for (int i = 0; i < n; ++i) x_scaling[i] = i == n - 1 ? 1.0 / epigraph_scale_ : 1.0;
    const int rows = static_cast<int>(evaluator_.problem().conditions.size());
    for (int j = 0; j < m; ++j) g_scaling[j] = j < rows ? 1.0 / epigraph_scale_ : 1.0;
    return true;
  }

  // max_iter bounds Ipopt's iterations, not its evaluations (a line search may take several): the
  // evaluation budget is enforced here, at the end of an iteration.
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    return static_cast<int>(problem_.result().history.size()) < max_evaluations_;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = problem_.variables();
    m = m_;
    nnz_jac = n * m;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    const int P = evaluator_.dimension();
    for (int i = 0; i < P; ++i) {
      xl[i] = evaluator_.lowerBounds()(i) / problem_.scale(i);
      xu[i] = evaluator_.upperBounds()(i) / problem_.scale(i);
    }
    if (problem_.epigraph()) xl[n - 1] = -2e19, xu[n - 1] = 2e19;
    for (int j = 0; j < m; ++j) gl[j] = 0.0, gu[j] = 2e19;
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool, Ipopt::Number*) override {
    if (!init_x) return false;
    for (int i = 0; i < evaluator_.dimension(); ++i) x[i] = evaluator_.initialPoint()(i) / problem_.scale(i);
    if (problem_.epigraph()) x[n - 1] = first_objective_;
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* y, bool, Ipopt::Number& f) override {
    const PointEvaluation* e = problem_.evaluate(y, true);
    if (!e) return false;  // Ipopt cuts its step
    f = -problem_.objective(*e, problem_.epigraph() ? y[n - 1] : 0.0);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* y, bool, Ipopt::Number* g) override {
    const PointEvaluation* e = problem_.evaluate(y);
    if (!e) return false;
    const Vector grad = problem_.objectiveGradient(*e);
    for (int i = 0; i < n; ++i) g[i] = -grad(i);
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* y, bool, Ipopt::Index m, Ipopt::Number* g) override {
    const PointEvaluation* e = problem_.evaluate(y);
    if (!e || problem_.constraintCount(*e) != m) return false;
    Vector c;
    Matrix J;
    problem_.constraints(*e, problem_.epigraph() ? y[n - 1] : 0.0, c, J);
    for (int j = 0; j < m; ++j) g[j] = c(j);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* y, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    if (!values) {
      for (int j = 0, k = 0; j < m; ++j)
        for (int i = 0; i < n; ++i, ++k) rows[k] = j, cols[k] = i;
      return true;
    }
    const PointEvaluation* e = problem_.evaluate(y);
    if (!e || problem_.constraintCount(*e) != m) return false;
    Vector c;
    Matrix J;
    problem_.constraints(*e, problem_.epigraph() ? y[n - 1] : 0.0, c, J);
    for (int j = 0, k = 0; j < m; ++j)
      for (int i = 0; i < n; ++i, ++k) values[k] = J(j, i);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
  }
  Ipopt::SolverReturn status() const { return status_; }

 private:
  ScaledProblem& problem_;
  DesignEvaluator& evaluator_;
  int m_;
  double first_objective_;
  int max_evaluations_;
  double epigraph_scale_ = 0;  ///< the measures' largest gradient at the first point (epigraph only)
  Ipopt::SolverReturn status_ = Ipopt::UNASSIGNED;
};

const char* ipoptStatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    default: return "Ipopt_Other_Status";
  }
}

void runIpopt(ScaledProblem& problem, DesignEvaluator& evaluator, const OptimizerOptions& options,
              const PointEvaluation& first) {
  Ipopt::SmartPtr<DesignTnlp> tnlp = new DesignTnlp(problem, evaluator, first, options.max_evaluations);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", options.relative_tolerance);
  app->Options()->SetNumericValue("constr_viol_tol", options.constraint_tolerance);
  app->Options()->SetIntegerValue("max_iter", options.max_evaluations);
  // Evaluate inside the bounds only (Ipopt relaxes them by 1e-8 by default) and return a point in them.
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetStringValue("honor_original_bounds", "yes");
  if (problem.epigraph()) app->Options()->SetStringValue("nlp_scaling_method", "user-scaling");
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  OptimizationResult& result = problem.result();
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    result.status = "Ipopt_Initialize_Failed";
    result.message = "Ipopt could not be initialized";
    return;
  }
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  result.status = ipoptStatusName(status);
  result.success = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  result.message = result.success ? "converged"
                   : status == Ipopt::User_Requested_Stop
                       ? "stopped: the evaluation budget (" + std::to_string(options.max_evaluations) + ") is used up"
                       : "stopped: " + result.status;
  if (Ipopt::IsValid(app->Statistics())) result.iterations = app->Statistics()->IterationCount();
}

}  // namespace

const char* algorithmName(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::NloptSlsqp: return "nlopt_slsqp";
    case Algorithm::NloptMma: return "nlopt_mma";
    case Algorithm::NloptCcsaq: return "nlopt_ccsaq";
    case Algorithm::NloptCobyla: return "nlopt_cobyla";
    case Algorithm::Ipopt: return "ipopt";
  }
  return "?";
}

PointEvaluation recordedEvaluation(const HistoryEntry& entry) {
  PointEvaluation e;
  e.ok = entry.ok;
  e.failure = entry.failure;
  e.x = entry.x;
  e.objective = entry.objective;
  e.values_complete = entry.ok || std::isfinite(entry.objective);
  e.constraints = entry.constraints;
  e.constraint_names = entry.constraint_names;
  e.constraint_gradients = entry.constraint_gradients;
  e.wall_seconds = entry.wall_seconds;
  e.carried = entry.carried;
  for (size_t c = 0; c < entry.measures.size(); ++c) {
    ConditionResult condition;
    condition.measure = entry.measures[c];
    condition.measure_gradient = c < entry.measure_gradients.size() ? entry.measure_gradients[c] : Vector();
    if (c < entry.exponents.size()) condition.exponents = entry.exponents[c];
    if (c < entry.labels.size()) condition.labels = entry.labels[c];
    e.conditions.push_back(std::move(condition));
  }
  return e;
}

bool parseAlgorithm(const std::string& name, Algorithm* algorithm) {
  for (auto a : {Algorithm::NloptSlsqp, Algorithm::NloptMma, Algorithm::NloptCcsaq, Algorithm::NloptCobyla,
                 Algorithm::Ipopt})
    if (name == algorithmName(a)) {
      *algorithm = a;
      return true;
    }
  return false;
}

OptimizationResult optimize(DesignEvaluator& evaluator, const OptimizerOptions& options,
                            const std::function<void(const HistoryEntry&)>& on_evaluation) {
  const auto start = Clock::now();
  const long trims0 = evaluator.trims(), floquet0 = evaluator.floquetAnalyses();
  const bool gradients = options.algorithm != Algorithm::NloptCobyla;
  ScaledProblem problem(evaluator, options, on_evaluation, gradients);
  std::vector<double> y0(problem.variables());
  for (int i = 0; i < evaluator.dimension(); ++i) y0[i] = evaluator.initialPoint()(i) / problem.scale(i);
  const PointEvaluation* first = problem.evaluate(y0.data());
  OptimizationResult& result = problem.result();
  if (!first && !evaluator.lastEvaluation().unknown_mode_path.empty()) {
    const PointEvaluation& failed = evaluator.lastEvaluation();
    throw UnknownModeError(failed.unknown_mode_path, failed.failure);
  }
  if (!first) {
    result.status = "initial_point_failed";
    result.message = "the initial design cannot be evaluated: " + result.history.back().failure;
  } else {
    const PointEvaluation first_copy = *first;
    problem.fixConstraintCount(problem.constraintCount(first_copy));
    if (gradients) problem.fixFunctionScaling(first_copy);
    if (options.algorithm == Algorithm::Ipopt)
      runIpopt(problem, evaluator, options, first_copy);
    else
      runNlopt(problem, evaluator, options, first_copy);
  }
  result.feasible = problem.foundFeasible();
  if (!result.feasible && result.x.size() > 0) {
    // A library may report convergence (e.g. NLOPT_FTOL_REACHED) at an infeasible point: that is
    // not a solution of the design problem.
    std::ostringstream why;
    why << "no evaluated design satisfies the constraints (largest violation at the least violating one: "
        << problem.leastViolation() << ", tolerance " << options.constraint_tolerance << "; the optimizer: "
        << result.message << ")";
    result.success = false;
    result.message = why.str();
  }
  result.evaluations = static_cast<int>(result.history.size());
  result.trims = evaluator.trims() - trims0;
  result.floquet_analyses = evaluator.floquetAnalyses() - floquet0;
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace rotorsens::design
