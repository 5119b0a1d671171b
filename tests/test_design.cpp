// Design optimization: closed-form optimum by NLopt and Ipopt, gradient sources agree, a failing
// design point is survived and recorded.

#include <chrono>
#include <cmath>

#include <gtest/gtest.h>

#include "rotorsens/design/optimality.hpp"
#include "rotorsens/floquet.hpp"
#include "rotorsens/design/optimizer.hpp"
#include "rotorsens/io/design_spec.hpp"
#include "rotorsens/io/optimization_history.hpp"
#include "rotorsens/model_registry.hpp"

namespace rotorsens::design {
namespace {

// Flapping blade in hover: decay rate γ/16, frequency √(1 + k_β − γ²/256). Maximize the decay
// with the frequency ≥ ω_min: γ* = 16√(1 + k_β − ω_min²).
DesignProblem closedFormProblem(double k_beta, double omega_min) {
  auto blade = makePeriodicModel("flapping_blade");
  blade->setParameter("advance_ratio", 0.0);
  blade->setParameter("k_beta", k_beta);
  DesignProblem problem;
  problem.model = makePeriodicDesignModel(std::move(blade));
  problem.variables = {{"lock_number", 1.0, 16.0, 4.0, 1.0}};  // below critical damping (γ = 16√(1+k_β))
  problem.objective.mode = "flap";
  problem.frequencies = {{"flap", omega_min, INFINITY}};
  problem.floquet.azimuth_steps = 64;
  return problem;
}

class ClosedForm : public ::testing::TestWithParam<Algorithm> {};

TEST_P(ClosedForm, OptimumFoundTo1e6) {
  for (auto [k, w] : {std::pair{0.21, 0.9}, std::pair{0.35, 0.8}}) {
    DesignEvaluator evaluator(closedFormProblem(k, w));
    OptimizerOptions options;
    options.algorithm = GetParam();
    options.max_evaluations = 100;
    options.relative_tolerance = 1e-10;
    const OptimizationResult result = optimize(evaluator, options);
    const double expected = 16.0 * std::sqrt(1.0 + k - w * w);
    EXPECT_TRUE(result.success) << result.message;
    ASSERT_EQ(result.x.size(), 1);
    EXPECT_NEAR(result.x(0), expected, 1e-6) << algorithmName(GetParam());
    EXPECT_NEAR(result.objective, expected / 16.0, 1e-7);
    EXPECT_EQ(static_cast<int>(result.history.size()), result.evaluations);
  }
}

TEST_P(ClosedForm, TheOptimumIsFirstOrderOptimalWithTheClosedFormMultiplier) {
  // At γ* the frequency constraint ν(γ) = √(1 + k_β − γ²/256) ≥ ω_min is active; stationarity
  // 1/16 + μ dν/dγ = 0 with dν/dγ = −γ/(256ν) gives the shadow price μ = 16 ω_min / γ*
  // (decay per unit of frequency margin). The start (γ = 4, nothing active) is not stationary.
  const double k = 0.21, w = 0.9, optimum = 16.0 * std::sqrt(1.0 + k - w * w);
  const DesignProblem problem = closedFormProblem(k, w);
  DesignEvaluator evaluator(problem);
  OptimizerOptions options;
  options.algorithm = GetParam();
  options.max_evaluations = 100;
  options.relative_tolerance = 1e-10;
  const OptimizationResult result = optimize(evaluator, options);
  const OptimalityCheck check = checkOptimality(problem, result, options.constraint_tolerance);
  ASSERT_TRUE(check.available) << check.reason;
  EXPECT_TRUE(check.first_order_optimal) << check.stationarity;
  EXPECT_LE(check.stationarity, 1e-5);
  ASSERT_EQ(check.active.size(), 1u);
  EXPECT_NEAR(check.active[0].multiplier, 16.0 * w / optimum, 1e-5 * 16.0 * w / optimum) << algorithmName(GetParam());

  OptimizationResult start = result;
  start.history.resize(1);
  start.x = start.history[0].x;
  const OptimalityCheck at_start = checkOptimality(problem, start, options.constraint_tolerance);
  ASSERT_TRUE(at_start.available);
  EXPECT_TRUE(at_start.active.empty());
  EXPECT_FALSE(at_start.first_order_optimal);
  EXPECT_NEAR(at_start.stationarity, (1.0 / 16.0) / (4.0 / 16.0), 1e-9);  // all of ∇f left, relative to f = γ/16
}

// checkOptimality on hand-made evaluations: an interior optimum that is the first design (∇f = 1e-9
// beside f = 0.25), a fixed variable (lower = upper) pushed either way, and a gradient against an
// inactive constraint's side.
TEST(Optimality, InteriorStartsFixedVariablesAndInactiveConstraints) {
  DesignProblem problem;
  problem.variables = {{"a", 0.0, 2.0, 1.0, 0.5}, {"b", 3.0, 3.0, 3.0, 1.0}};
  auto vec2 = [](double a, double b) {
    Vector v(2);
    v << a, b;
    return v;
  };
  auto entry = [](Vector x, double f, Vector gradient, Vector constraints, Matrix jacobian) {
    HistoryEntry h;
    h.ok = h.has_gradients = true;
    h.x = std::move(x);
    h.objective = f;
    h.measures = {f};
    h.measure_gradients = {std::move(gradient)};
    h.constraints = std::move(constraints);
    h.constraint_names.assign(h.constraints.size(), "g");
    h.constraint_gradients = std::move(jacobian);
    return h;
  };
  for (double push : {0.3, -0.3}) {
    OptimizationResult result;
    result.history = {entry(vec2(1.0, 3.0), 0.25, vec2(1e-9, push), Vector(), Matrix(0, 2))};
    result.x = result.history[0].x;
    const OptimalityCheck check = checkOptimality(problem, result, 1e-8);
    ASSERT_TRUE(check.available);
    EXPECT_TRUE(check.first_order_optimal) << push << ": " << check.stationarity;
    EXPECT_NEAR(check.stationarity, 0.5e-9 / 0.3, 1e-15);  // a's scaled gradient over the largest term
    ASSERT_EQ(check.active.size(), 2u);  // b's two bounds
    EXPECT_NEAR(check.active[push > 0 ? 1 : 0].multiplier, std::abs(push), 1e-12);
    EXPECT_NEAR(check.active[push > 0 ? 0 : 1].multiplier, 0.0, 1e-12);
  }
  // ∇f = (0.2, 0) pushes a up against a constraint that is not active (value 0.1, gradient −1 in
  // a): the whole scaled gradient, 0.1, is left, relative to f = 0.25.
  OptimizationResult moving;
  Matrix J(1, 2);
  J << -1.0, 0.0;
  moving.history = {entry(vec2(1.0, 3.0), 0.25, vec2(0.2, 0.0), Vector::Constant(1, 0.1), J)};
  moving.x = moving.history[0].x;
  const OptimalityCheck check = checkOptimality(problem, moving, 1e-8);
  EXPECT_FALSE(check.first_order_optimal);
  EXPECT_NEAR(check.stationarity, 0.1 / 0.25, 1e-12);
}

// A constraint whose gradient is round-off cannot balance the objective's gradient. The hover
// rotor-body under a decay margin of 0 (its free body's roots are zero: −Re λ = −1.06e-16 and
// −3.5e-17, gradients −1.8e-17 and −3.5e-17 per unit of Lock number), at γ = 5 where the objective
// (the least damped rotor flap root, 0.1519) grows at 0.0269 per unit: the fit gave them
// multipliers of 3e14 and 6e14, and this start passed as a first-order optimum. All of ∇f is left,
// relative to f: 0.0269 / 0.1519. A constraint whose gradient is small but real (1e-3) still takes
// its multiplier, ∇f / 1e-3 = 26.9.
TEST(Optimality, AConstraintWithARoundOffGradientTakesNoMultiplier) {
  DesignProblem problem;
  problem.variables = {{"lock_number", 1.0, 10.0, 5.0, 1.0}};
  HistoryEntry h;
  h.ok = h.has_gradients = true;
  h.x = Vector::Constant(1, 5.0);
  h.objective = 0.15192022035027314;
  h.measures = {h.objective};
  h.measure_gradients = {Vector::Constant(1, 0.026917549563849823)};
  h.constraints = Vector(2);
  h.constraints << -1.060184893821172e-16, -3.5339496460705737e-17;
  h.constraint_names = {"decay_rate[body pitch 0]", "decay_rate[body roll 0]"};
  h.constraint_gradients = Matrix(2, 1);
  h.constraint_gradients << -1.817045277210773e-17, -3.5216570548926424e-17;
  OptimizationResult result;
  result.history = {h};
  result.x = h.x;
  const OptimalityCheck check = checkOptimality(problem, result, 1e-8);
  ASSERT_TRUE(check.available);
  EXPECT_FALSE(check.first_order_optimal) << check.stationarity;
  EXPECT_NEAR(check.stationarity, 0.026917549563849823 / 0.15192022035027314, 1e-12);
  ASSERT_EQ(check.active.size(), 2u);  // at their boundary, reported, with no multiplier
  for (const auto& a : check.active) EXPECT_EQ(a.multiplier, 0.0) << a.name;

  result.history[0].constraint_gradients(1, 0) = -1e-3;
  const OptimalityCheck real = checkOptimality(problem, result, 1e-8);
  EXPECT_TRUE(real.first_order_optimal) << real.stationarity;
  ASSERT_EQ(real.active.size(), 2u);
  EXPECT_EQ(real.active[0].name, "decay_rate[body roll 0]");
  EXPECT_NEAR(real.active[0].multiplier, 0.026917549563849823 / 1e-3, 1e-9);
  EXPECT_EQ(real.active[1].multiplier, 0.0);
}

// NLopt's relative-change tests also pass when its steps stall: a run "converged" at a design the
// first-order check rejects is not a success (here every step from the start was infeasible, so
// the start itself is the reported design); a confirmed one, or a gradient-free one, is left alone.
// Ipopt stops a little inside a weakly active bound: 7.7e-5 of b's range from its lower bound,
// whose multiplier (6.4e-6) is far below a's (3e-2). The KKT conditions hold to within
// complementarity ν·distance = 5e-10 (relative 1.6e-8); a window of 1e-6 of the range left the
// bound out, and the check failed (2.1e-4) at the design every NLopt algorithm reached exactly.
// A bound as near whose multiplier would be large is not excused: ∂f/∂b = −1e-2 at 7.5e-4 of the
// range leaves complementarity 7.5e-6 (relative 2.5e-4), a design still moving; nor is a bound
// outside the candidate window (1e-2 of the range away).
TEST(Optimality, ABoundAnInteriorPointStopsJustInsideOfIsActiveWithinComplementarity) {
  DesignProblem problem;
  problem.variables = {{"a", 0.0, 2.0, 1.0, 1.0}, {"b", 2.5, 4.0, 3.0, 1.0}};
  auto check = [&](double b_distance, double df_db) {
    HistoryEntry h;
    h.ok = h.has_gradients = true;
    h.x = Vector(2);
    h.x << 2.0, 2.5 + b_distance * 1.5;
    h.objective = 0.0284;
    h.measures = {h.objective};
    Vector gradient(2);
    gradient << 3e-2, df_db;
    h.measure_gradients = {gradient};
    h.constraint_gradients = Matrix(0, 2);
    OptimizationResult result;
    result.history = {h};
    result.x = h.x;
    return checkOptimality(problem, result, 1e-8);
  };
  const OptimalityCheck weak = check(7.7e-5 / 1.5, -6.4e-6);
  ASSERT_TRUE(weak.available);
  EXPECT_TRUE(weak.first_order_optimal) << weak.stationarity;
  EXPECT_NEAR(weak.stationarity, 6.4e-6 * 7.7e-5 / 3e-2, 1e-10);
  ASSERT_EQ(weak.active.size(), 2u);
  EXPECT_EQ(weak.active[0].name, "a upper bound");
  EXPECT_NEAR(weak.active[0].multiplier, 3e-2, 1e-12);
  EXPECT_EQ(weak.active[1].name, "b lower bound");
  EXPECT_NEAR(weak.active[1].multiplier, 6.4e-6, 1e-9);

  const OptimalityCheck moving = check(5e-4, -1e-2);
  EXPECT_FALSE(moving.first_order_optimal) << moving.stationarity;
  EXPECT_GT(moving.stationarity, 1e-4);
  const OptimalityCheck far = check(1e-2, -6.4e-6);
  EXPECT_FALSE(far.first_order_optimal) << far.stationarity;
  EXPECT_NEAR(far.stationarity, 6.4e-6 / 3e-2, 1e-9);
}

// NLopt's max_evaluations counts its objective requests, repeats included: at the budget's end the
// distinct designs (history lines) and the requests served from an earlier result add up to it.
// The hover blade's flap decay rate peaks in a cusp at critical damping (γ = 16√(1 + k_β) = 17.6),
// where SLSQP asks for its last design again and again; those repeats were not counted (4 of 11
// here), so 19 + 4 of the 30 requests were accounted for and the message blamed repeats for a
// budget that was merely spent. The message now gives both counts.
TEST(Budget, NloptsEvaluationBudgetIsTheDistinctDesignsPlusTheRepeatedRequests) {
  const auto spec = io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade",
      "parameters": {"advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 32},
      "design": {"variables": [{"name": "lock_number", "lower": 14, "upper": 20, "initial": 15}],
                 "objective": {"maximize": "decay_rate", "mode": "flap"}},
      "optimizer": {"algorithm": "nlopt_slsqp", "max_evaluations": 30, "relative_tolerance": 1e-12}})", "t"));
  DesignEvaluator evaluator(spec.problem);
  const OptimizationResult result = optimize(evaluator, spec.optimizer);
  ASSERT_EQ(result.status, "NLOPT_MAXEVAL_REACHED") << result.message;
  EXPECT_GT(result.reused_evaluations, 0);
  EXPECT_EQ(result.evaluations + result.reused_evaluations, 30) << result.message;
  EXPECT_NE(result.message.find(std::to_string(result.evaluations) + " distinct designs and " +
                                std::to_string(result.reused_evaluations) + " requests"),
            std::string::npos) << result.message;
  // The cusp is where the optimizer ended: the pair coalesces at γ = 16√1.21 = 17.6.
  EXPECT_NEAR(result.x(0), 17.6, 0.05);
}

TEST(Optimality, AConvergenceTheCheckContradictsIsNotASuccess) {
  const auto spec = io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade",
      "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 64},
      "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4},
                               {"name": "k_beta", "lower": 0, "upper": 1, "initial": 0.21},
                               {"name": "advance_ratio", "lower": 0, "upper": 0.5, "initial": 0.1}],
                 "objective": {"maximize": "decay_rate", "mode": "flap"},
                 "constraints": {"frequencies": [{"mode": "flap", "at_least": 0.9}]}},
      "optimizer": {"algorithm": "nlopt_slsqp", "max_evaluations": 40, "relative_tolerance": 1e-10}})", "t"));
  DesignEvaluator evaluator(spec.problem);
  OptimizationResult result = optimize(evaluator, spec.optimizer);
  ASSERT_TRUE(result.success) << "the library no longer stalls here: " << result.message;
  const OptimalityCheck check = checkOptimality(spec.problem, result, spec.optimizer.constraint_tolerance);
  ASSERT_TRUE(check.available) << check.reason;
  ASSERT_FALSE(check.first_order_optimal);
  EXPECT_TRUE(rejectUnconfirmedConvergence(check, result));
  EXPECT_FALSE(result.success);
  EXPECT_NE(result.message.find("not a first-order optimum"), std::string::npos) << result.message;
  // Where it stalls depends on the path; the message says whether that is the initial design.
  const bool at_start = result.history.front().x == result.x;
  EXPECT_EQ(result.message.find("initial design") != std::string::npos, at_start) << result.message;

  OptimizationResult stalled_at_start;
  stalled_at_start.success = true;
  stalled_at_start.x = Vector::Constant(2, 0.5);
  HistoryEntry start;
  start.x = stalled_at_start.x;
  stalled_at_start.history.push_back(start);
  OptimalityCheck not_optimal;
  not_optimal.available = true;
  not_optimal.first_order_optimal = false;
  not_optimal.stationarity = 1;
  EXPECT_TRUE(rejectUnconfirmedConvergence(not_optimal, stalled_at_start));
  EXPECT_FALSE(stalled_at_start.success);
  EXPECT_NE(stalled_at_start.message.find("initial design"), std::string::npos) << stalled_at_start.message;

  OptimizationResult confirmed;
  confirmed.success = true;
  confirmed.message = "converged";
  OptimalityCheck optimal;
  optimal.available = optimal.first_order_optimal = true;
  EXPECT_FALSE(rejectUnconfirmedConvergence(optimal, confirmed));
  OptimalityCheck unavailable;  // gradient-free: nothing to contradict
  EXPECT_FALSE(rejectUnconfirmedConvergence(unavailable, confirmed));
  EXPECT_TRUE(confirmed.success);
}

// An overdamped flap pair (hover blade, γ = 40: λ² + 5λ + 1.21 = 0, roots −0.2616 and −4.7384)
// is two real roots of one label: the objective is the stability margin, the least damped root,
// decay γ/16 − √((γ/16)² − 1.21), with d(decay)/dγ = 1/16 − (γ/256)/√((γ/16)² − 1.21). Tracking the
// eigenvector could follow the other root, and maximizing damping then "improved" the one that
// does not limit stability.
TEST(ObjectiveMode, AnOverdampedPairIsMeasuredByItsLeastDampedRoot) {
  const auto spec = io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade",
      "parameters": {"k_beta": 0.21, "advance_ratio": 0.0}},
      "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 50, "initial": 17}],
                 "objective": {"maximize": "decay_rate", "mode": "flap"}}})", "t"));
  DesignEvaluator evaluator(spec.problem);
  // From the complex pair (γ = 17) across critical damping (γ = 17.6) into the overdamped region:
  // the tracked eigenvector reaches the split roots from their coalescence.
  for (double lock : {17.0, 18.0, 20.0, 30.0, 40.0}) {
    const auto& point = evaluator.evaluate(Vector::Constant(1, lock));
    ASSERT_TRUE(point.ok) << point.failure;
    ASSERT_EQ(point.conditions.size(), 1u);
    if (lock < 17.6) {
      EXPECT_NEAR(point.objective, lock / 16, 1e-10);
      continue;
    }
    const double root = std::sqrt(lock * lock / 256 - 1.21);
    EXPECT_NEAR(point.objective, lock / 16 - root, 1e-10) << "γ " << lock;
    EXPECT_NEAR(point.conditions[0].measure_gradient(0), 1.0 / 16 - (lock / 256) / root, 1e-8) << "γ " << lock;
  }
}

// The free body of rotor_body_hover has no stiffness: its roll and pitch roots are zero (to
// round-off, −7e-17 here), and −Re λ/|λ| of round-off is ±1 or 0/0. Maximizing that "damping
// ratio" measured 1 and stopped at the start as a converged success; the design fails instead,
// with the reason, as `analyze` writes null for it. Its decay rate is defined: zero.
TEST(ObjectiveMode, TheDampingRatioOfARootZeroToTheIntegrationsAccuracyIsUndefined) {
  const auto problem = [](const std::string& measure) {
    return io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "rotor_body_hover"},
        "floquet": {"azimuth_steps": 64},
        "design": {"variables": [{"name": "nu_beta", "lower": 1.0, "upper": 1.3, "initial": 1.2}],
                   "objective": {"maximize": ")" + measure + R"(", "mode": "body roll"}}})", "t")).problem;
  };
  DesignEvaluator ratio(problem("damping_ratio"));
  const auto& point = ratio.evaluate(Vector::Constant(1, 1.2));
  EXPECT_FALSE(point.ok);
  EXPECT_NE(point.failure.find("damping ratio of the 'body roll' mode is undefined"), std::string::npos) << point.failure;
  EXPECT_NE(point.failure.find("decay_rate"), std::string::npos) << point.failure;
  ASSERT_EQ(point.conditions.size(), 1u);  // its exponents and labels are kept
  EXPECT_EQ(point.conditions[0].exponents.size(), 10);

  DesignEvaluator decay(problem("decay_rate"));
  const auto& neutral = decay.evaluate(Vector::Constant(1, 1.2));
  ASSERT_TRUE(neutral.ok) << neutral.failure;
  EXPECT_NEAR(neutral.objective, 0.0, 1e-12);
}

// A label several pairs share (the hover rotor-body's four "rotor flap" pairs): the objective
// starts on the label's least damped root, and a frequency constraint of another label than the
// objective's is on that label's least damped root, at every design: the largest Re λ of the
// label's modes in the analysis itself. The analysis's first (highest |Im λ|) had been taken: at
// γ = 7.5 and 9.3 the collective's, −γ/16 (0.469 at 7.5, where the least damped decays at 0.196).
TEST(ObjectiveMode, ALabelSeveralPairsShareIsMeasuredOnItsLeastDampedRoot) {
  for (double gamma : {5.0, 7.5, 9.3}) {
    auto model = makePeriodicModel("rotor_body_hover");
    model->setParameter("lock_number", gamma);
    FloquetOptions options;
    options.azimuth_steps = 64;
    const FloquetAnalysis analysis = analyzeFloquet(*model, options);
    int least = -1;
    for (size_t k = 0; k < analysis.modes.size(); ++k)
      if (analysis.modes[k].label == "rotor flap" &&
          (least < 0 || analysis.modes[k].exponent.real() > analysis.modes[least].exponent.real()))
        least = static_cast<int>(k);
    ASSERT_GE(least, 0);
    const Complex root = analysis.modes[least].exponent;
    const auto problem = [gamma](const std::string& objective, const std::string& constraint) {
      return io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "rotor_body_hover"},
          "floquet": {"azimuth_steps": 64},
          "design": {"variables": [{"name": "lock_number", "lower": 1.0, "upper": 10.0, "initial": )" +
                                                         std::to_string(gamma) + R"(}],
                     "objective": {"maximize": "decay_rate", "mode": ")" + objective + R"("},
                     "constraints": {"frequencies": [{"mode": ")" + constraint + R"(", "at_least": 0}]}}})",
                                                     "t")).problem;
    };
    DesignEvaluator flap(problem("rotor flap", "body pitch"));
    const auto& start = flap.evaluate(Vector::Constant(1, gamma));
    ASSERT_TRUE(start.ok) << start.failure;
    EXPECT_NEAR(start.objective, -root.real(), 1e-9) << "γ " << gamma;
    DesignEvaluator body(problem("body pitch", "rotor flap"));
    const auto& other = body.evaluate(Vector::Constant(1, gamma));
    ASSERT_TRUE(other.ok) << other.failure;
    ASSERT_EQ(other.constraints.size(), 1);
    EXPECT_NEAR(other.constraints(0), std::abs(root.imag()), 1e-9) << "γ " << gamma;
  }
}

INSTANTIATE_TEST_SUITE_P(Optimizers, ClosedForm,
                         ::testing::Values(Algorithm::NloptSlsqp, Algorithm::NloptMma, Algorithm::NloptCcsaq,
                                           Algorithm::Ipopt));

TEST(ClosedForm, GradientFreeCobylaReachesTheSameOptimum) {
  DesignEvaluator evaluator(closedFormProblem(0.21, 0.9));
  OptimizerOptions options;
  options.algorithm = Algorithm::NloptCobyla;
  options.max_evaluations = 200;
  options.relative_tolerance = 1e-10;
  const OptimizationResult result = optimize(evaluator, options);
  EXPECT_NEAR(result.x(0), 16.0 * std::sqrt(0.4), 1e-4);
  const OptimalityCheck check = checkOptimality(closedFormProblem(0.21, 0.9), result, options.constraint_tolerance);
  EXPECT_FALSE(check.available);
  EXPECT_NE(check.reason.find("no gradients"), std::string::npos) << check.reason;
}

TEST(GradientSources, AllThreeGiveTheSameTotalGradients) {
  DesignProblem problem = closedFormProblem(0.21, 0.9);
  problem.model = makePeriodicDesignModel([] {
    auto blade = makePeriodicModel("flapping_blade");
    return blade;
  }());  // μ = 0.3: periodic
  problem.variables = {{"lock_number", 1.0, 20.0, 6.0, 1.0}, {"k_beta", 0.0, 1.0, 0.21, 0.1}};
  problem.decay_margin = 0.1;
  DesignEvaluator evaluator(problem);
  const Vector x = evaluator.initialPoint();
  const auto adjoint = evaluator.evaluateWith(x, SensitivityMethod::Adjoint);
  const auto chain = evaluator.evaluateWith(x, SensitivityMethod::ChainRule);
  const auto fd = evaluator.evaluateWith(x, SensitivityMethod::FiniteDifference);
  ASSERT_TRUE(adjoint.ok && chain.ok && fd.ok);
  EXPECT_LE((adjoint.conditions[0].measure_gradient - chain.conditions[0].measure_gradient).norm(), 1e-8);
  EXPECT_LE((adjoint.conditions[0].measure_gradient - fd.conditions[0].measure_gradient).norm(), 1e-6);
  EXPECT_LE((adjoint.constraint_gradients - chain.constraint_gradients).norm(), 1e-8);
  // And against central differences of the whole evaluation.
  for (int i = 0; i < 2; ++i) {
    Vector plus = x, minus = x;
    const double h = 1e-5;
    plus(i) += h;
    minus(i) -= h;
    const double d = (evaluator.evaluateWith(plus, SensitivityMethod::Adjoint, false).conditions[0].measure -
                      evaluator.evaluateWith(minus, SensitivityMethod::Adjoint, false).conditions[0].measure) / (2 * h);
    EXPECT_NEAR(adjoint.conditions[0].measure_gradient(i), d, 1e-6);
  }
}

// A model whose build fails in part of the design space: the optimizers survive it.
class FailingModel final : public DesignModel {
 public:
  explicit FailingModel(double fail_above) : fail_above_(fail_above) {
    auto blade = makePeriodicModel("flapping_blade");
    blade->setParameter("advance_ratio", 0.0);
    base_ = std::move(blade);
  }
  std::unique_ptr<PeriodicSystem> build(const std::vector<std::pair<std::string, double>>& values, int,
                                        std::string* failure) override {
    for (const auto& [name, value] : values)
      if (name == "lock_number" && value > fail_above_) {
        *failure = "trim did not converge: injected failure above lock_number " + std::to_string(fail_above_);
        return nullptr;
      }
    auto system = base_->clone();
    for (const auto& [name, value] : values) system->setParameter(name, value);
    return system;
  }
  bool isTrimmed() const override { return false; }
  std::vector<std::string> parameterNames() const override { return base_->parameterNames(); }
  std::vector<std::string> possibleModeLabels() const override { return base_->possibleModeLabels(); }
  double parameter(const std::string& name) const override { return base_->parameter(name); }
  std::unique_ptr<DesignModel> clone() const override { return std::make_unique<FailingModel>(fail_above_); }

 private:
  double fail_above_;
  std::unique_ptr<PeriodicSystem> base_;
};

TEST(Failures, ADesignPointThatFailsIsSurvivedAndRecorded) {
  for (Algorithm algorithm : {Algorithm::NloptSlsqp, Algorithm::Ipopt}) {
    DesignProblem problem = closedFormProblem(0.21, 0.9);
    problem.model = std::make_shared<FailingModel>(8.0);  // the optimum (10.12) lies in the failing region
    DesignEvaluator evaluator(problem);
    OptimizerOptions options;
    options.algorithm = algorithm;
    options.max_evaluations = 50;
    const OptimizationResult result = optimize(evaluator, options);
    bool failure_recorded = false;
    for (const auto& h : result.history) failure_recorded |= !h.ok && h.failure.find("injected") != std::string::npos;
    EXPECT_TRUE(failure_recorded) << algorithmName(algorithm);
    ASSERT_EQ(result.x.size(), 1);
    EXPECT_LE(result.x(0), 8.0);  // the best point kept is an evaluated, feasible one
    EXPECT_GT(result.objective, 4.0 / 16.0);  // better than the start
    EXPECT_FALSE(result.message.empty());
  }
}

TEST(Failures, AFailedDesignPointRecordsTheTimeItTook) {
  // A design that fails after its Floquet analysis (here: no mode has the objective's label)
  // returned before its time was taken, and history.jsonl said wall_seconds 0.
  DesignProblem problem = closedFormProblem(0.21, 0.9);
  problem.objective.mode = "no such mode";
  problem.floquet.azimuth_steps = 512;
  DesignEvaluator evaluator(problem);
  const auto start = std::chrono::steady_clock::now();
  const PointEvaluation failed = evaluator.evaluateWith(evaluator.initialPoint(), SensitivityMethod::Adjoint);
  const double outside = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(failed.ok);
  EXPECT_NE(failed.failure.find("no mode labelled"), std::string::npos) << failed.failure;
  EXPECT_GT(failed.wall_seconds, 0.0);
  EXPECT_LE(failed.wall_seconds, outside);
  EXPECT_EQ(evaluator.floquetAnalyses(), 1);  // the time is the analysis's, which was done
  // Its history line has no gradient norm (it was written 0, as for a stationary point).
  HistoryEntry entry;
  entry.x = failed.x;
  entry.ok = false;
  entry.failure = failed.failure;
  entry.wall_seconds = failed.wall_seconds;
  const auto line = io::historyLineJson(problem, entry);
  EXPECT_TRUE(line.at("gradient_norm").is_null()) << line.dump();
  EXPECT_EQ(line.at("wall_seconds").get<double>(), failed.wall_seconds);
}

TEST(Failures, ADesignWhoseObjectiveModeHasNoDerivativeSaysWhichFunctionAndWhy) {
  // The hover blade at γ = 16√(1 + k_β) (closed form) is critically damped: its flap root is
  // defective and has no derivative. The design fails, naming the function whose gradient is not a
  // number and the cause, not "the objective or a constraint".
  DesignProblem problem = closedFormProblem(0.0, 0.0);
  problem.frequencies.clear();
  problem.decay_margin = 0.01;
  problem.variables = {{"lock_number", 1.0, 20.0, 16.0 * std::sqrt(1.0 + 0.0), 1.0}};
  problem.floquet.azimuth_steps = 128;
  DesignEvaluator evaluator(problem);
  const PointEvaluation failed = evaluator.evaluateWith(evaluator.initialPoint(), SensitivityMethod::Adjoint);
  ASSERT_FALSE(failed.ok);
  EXPECT_NE(failed.failure.find("non-finite gradient of the objective, decay_rate[flap 0]"), std::string::npos) << failed.failure;
  EXPECT_NE(failed.failure.find("defective root"), std::string::npos) << failed.failure;
  // Off critical damping (γ = 12) the same design problem evaluates.
  EXPECT_TRUE(evaluator.evaluateWith(Vector::Constant(1, 12.0), SensitivityMethod::Adjoint).ok);

  // Only the gradient failed: the analysis's values are kept with the failure, in the evaluation
  // and in its history line (they were dropped: objective null). Closed form at γ = 16√(1 + k_β)
  // with k_β = 0: the double root λ = −γ/16 = −1, so the decay rate 1 (a defective root moves by
  // about the square root of the integration error: 1e-4 here), the decay margin 1 − 0.01.
  EXPECT_TRUE(failed.values_complete);
  EXPECT_NEAR(failed.objective, 1.0, 1e-4);
  ASSERT_EQ(failed.conditions.size(), 1u);
  ASSERT_EQ(failed.conditions[0].exponents.size(), 2);
  EXPECT_EQ(failed.conditions[0].labels, (std::vector<std::string>{"flap", "flap"}));
  for (int k = 0; k < 2; ++k) EXPECT_LE(std::abs(failed.conditions[0].exponents(k) - Complex(-1.0, 0.0)), 1e-4);
  DesignEvaluator optimizing(problem);
  const OptimizationResult run = optimize(optimizing, OptimizerOptions{});
  ASSERT_EQ(run.history.size(), 1u);  // the initial design fails
  const io::Json line = io::historyLineJson(problem, run.history[0]);
  EXPECT_FALSE(line.at("ok").get<bool>());
  EXPECT_NE(line.at("failure").get<std::string>().find("defective root"), std::string::npos);
  ASSERT_TRUE(line.at("objective").is_number()) << line.dump();
  EXPECT_NEAR(line.at("objective").get<double>(), 1.0, 1e-4);
  ASSERT_EQ(line.at("constraints").size(), 1u);
  EXPECT_NEAR(line.at("constraints")[0].get<double>(), 1.0 - 0.01, 1e-4);
  const io::Json& condition = line.at("conditions").at(0);
  EXPECT_NEAR(condition.at("measure").get<double>(), 1.0, 1e-4);
  EXPECT_TRUE(condition.at("gradient").at(0).is_null());  // the gradient alone is missing
  ASSERT_EQ(condition.at("exponents").size(), 2u);
  EXPECT_NEAR(condition.at("exponents")[0][0].get<double>(), -1.0, 1e-4);
  EXPECT_EQ(condition.at("labels"), io::Json({"flap", "flap"}));
  // And read back for a resume, the same.
  const PointEvaluation back = io::historyLineEvaluation(problem, line);
  EXPECT_EQ(back.objective, run.history[0].objective);
  EXPECT_EQ(back.conditions[0].exponents, failed.conditions[0].exponents);
  EXPECT_EQ(back.conditions[0].labels, failed.conditions[0].labels);
}

TEST(Failures, AfterAFailedDesignTheRestartReusesTheBestDesignInsteadOfEvaluatingItAgain) {
  // NLopt stops at a failed design and restarts from the best one so far: that design was
  // evaluated again (a second trim and analysis, a second history line). Each design once now:
  // the history has no repeated design and every line is one Floquet analysis.
  DesignProblem problem = closedFormProblem(0.21, 0.9);
  problem.model = std::make_shared<FailingModel>(8.0);
  OptimizerOptions options;
  options.algorithm = Algorithm::NloptSlsqp;
  options.max_evaluations = 50;
  DesignEvaluator evaluator(problem);
  const OptimizationResult result = optimize(evaluator, options);
  int failures = 0;
  for (size_t i = 0; i < result.history.size(); ++i) {
    failures += !result.history[i].ok;
    EXPECT_EQ(result.history[i].evaluation, static_cast<int>(i) + 1);
    for (size_t j = 0; j < i; ++j) EXPECT_NE(result.history[i].x, result.history[j].x) << "evaluations " << j + 1 << ", " << i + 1;
  }
  ASSERT_GE(failures, 1);
  EXPECT_GE(result.reused_evaluations, 1);  // the restart's start
  EXPECT_EQ(evaluator.floquetAnalyses(), static_cast<long>(result.history.size() - failures));
  EXPECT_EQ(result.evaluations, static_cast<int>(result.history.size()));
  ASSERT_EQ(result.x.size(), 1);
  EXPECT_LE(result.x(0), 8.0);
  EXPECT_GT(result.objective, 4.0 / 16.0);

  // A run resumed from its history serves the repeats the same way: the same designs, numbered
  // the same, nothing evaluated up to the cut.
  int first_failure = 0;
  while (result.history[first_failure].ok) ++first_failure;
  for (int cut : {first_failure + 1, static_cast<int>(result.history.size()) - 1}) {
    std::vector<PointEvaluation> record;
    for (int i = 0; i < cut; ++i)
      record.push_back(io::historyLineEvaluation(problem, io::historyLineJson(problem, result.history[i])));
    DesignEvaluator resumed_evaluator(problem);
    resumed_evaluator.replay(record);
    const OptimizationResult resumed = optimize(resumed_evaluator, options);
    EXPECT_FALSE(resumed_evaluator.replayDiverged()) << "cut " << cut;
    EXPECT_EQ(resumed_evaluator.replayed(), cut);
    ASSERT_EQ(resumed.history.size(), result.history.size()) << "cut " << cut;
    for (size_t i = 0; i < result.history.size(); ++i) {
      EXPECT_EQ(resumed.history[i].x, result.history[i].x) << "evaluation " << i + 1;
      EXPECT_EQ(resumed.history[i].ok, result.history[i].ok) << "evaluation " << i + 1;
    }
    EXPECT_EQ(resumed.reused_evaluations, result.reused_evaluations);
    EXPECT_EQ(resumed.x, result.x);
    EXPECT_EQ(resumed.objective, result.objective);
  }
}

// Every design above the start fails (the objective γ/16 climbs with γ): each NLopt run stops at its
// first step, and the restarts run out with the budget unspent: 10 runs, the start's and 9 restarts
// (docs/failure_modes.md). The message counted 10 restarts, one that was set up and never ran.
TEST(Failures, TheMessageCountsTheRestartsThatRan) {
  DesignProblem problem = closedFormProblem(0.21, 0.9);
  problem.model = std::make_shared<FailingModel>(4.0);
  DesignEvaluator evaluator(problem);
  OptimizerOptions options;
  options.algorithm = Algorithm::NloptSlsqp;
  options.max_evaluations = 50;
  const OptimizationResult result = optimize(evaluator, options);
  EXPECT_EQ(result.status, "NLOPT_FORCED_STOP");
  ASSERT_LT(static_cast<int>(result.history.size()), options.max_evaluations);  // the runs ran out, not the budget
  for (size_t i = 1; i < result.history.size(); ++i) EXPECT_FALSE(result.history[i].ok);  // every step failed
  EXPECT_NE(result.message.find("(after 9 restart(s)"), std::string::npos) << result.message;
}

// The flapping blade in hover at γ = 6 with k_β the design variable and the flap frequency ≥
// omega_min: decay γ/16 whatever k_β, frequency √(1 + k_β − (6/16)²).
DesignProblem flapStiffnessProblem(double lower, double upper, double initial, double omega_min) {
  auto blade = makePeriodicModel("flapping_blade");
  blade->setParameter("advance_ratio", 0.0);
  blade->setParameter("lock_number", 6.0);
  DesignProblem problem;
  problem.model = makePeriodicDesignModel(std::move(blade));
  problem.variables = {{"k_beta", lower, upper, initial, 1.0}};
  problem.objective.mode = "flap";
  problem.frequencies = {{"flap", omega_min, INFINITY}};
  problem.floquet.azimuth_steps = 64;
  return problem;
}

// The constraint cannot hold: the largest flap frequency on k_β ≤ 0.5 is √(1.5 − (6/16)²) ≈ 1.166
// < 1.5. NLopt reports convergence all the same (the objective γ/16 is flat in k_β); the result
// must say infeasible, and keep the least violating design, the upper bound.
TEST(Feasibility, AnInfeasibleProblemIsNotASuccessAndKeepsTheLeastViolatingDesign) {
  const DesignProblem problem = flapStiffnessProblem(-0.5, 0.5, 0.0, 1.5);
  for (Algorithm algorithm : {Algorithm::NloptSlsqp, Algorithm::Ipopt}) {
    DesignEvaluator evaluator(problem);
    OptimizerOptions options;
    options.algorithm = algorithm;
    options.max_evaluations = 60;
    const OptimizationResult result = optimize(evaluator, options);
    EXPECT_FALSE(result.success) << algorithmName(algorithm) << ": " << result.message;
    EXPECT_FALSE(result.feasible) << algorithmName(algorithm);
    ASSERT_EQ(result.x.size(), 1);
    EXPECT_NEAR(result.x(0), 0.5, 1e-4) << algorithmName(algorithm);
    EXPECT_NE(result.message.find("no evaluated design satisfies the constraints"), std::string::npos) << result.message;
    // Not a KKT point either, though the objective is flat there (stationarity 0): the design
    // violates the constraint, by 1.5 − √(1.5 − (6/16)²) (closed form). The check said
    // first_order_optimal, with a multiplier on the violated constraint.
    const OptimalityCheck check = checkOptimality(problem, result, options.constraint_tolerance);
    ASSERT_TRUE(check.available) << check.reason;
    EXPECT_FALSE(check.first_order_optimal) << algorithmName(algorithm) << ": stationarity " << check.stationarity;
    EXPECT_NEAR(check.constraint_violation, 1.5 - std::sqrt(1.5 - 36.0 / 256.0), 1e-4) << algorithmName(algorithm);
  }
}

// Starting overdamped (k_β = −0.9, γ = 6: both flap roots real, frequency 0), the first step of
// SLSQP jumps to a 0.98/rev pair. The constraint must see that frequency, not the branch nearest
// the start's 0 (−0.02/rev): the dominant harmonic is unambiguous (the hover blade is time
// invariant). Every feasible k_β ≥ 0.9² − 1 + (6/16)² = −0.049 is optimal (γ/16 does not depend on
// k_β), so the run must end feasible, and every recorded constraint value must equal the closed
// form √(1 + k_β − γ²/256) − 0.9 where the roots are complex.
TEST(Feasibility, AFrequencyConstraintFollowsTheDominantBranchAcrossALargeStep) {
  DesignEvaluator evaluator(flapStiffnessProblem(-0.95, 0.5, -0.9, 0.9));
  OptimizerOptions options;
  options.algorithm = Algorithm::NloptSlsqp;
  options.max_evaluations = 60;
  const OptimizationResult result = optimize(evaluator, options);
  EXPECT_TRUE(result.success) << result.message;
  EXPECT_TRUE(result.feasible);
  ASSERT_EQ(result.x.size(), 1);
  EXPECT_GE(result.x(0), 0.81 - 1.0 + 36.0 / 256.0 - 1e-6);
  int complex_points = 0;
  for (const auto& h : result.history) {
    const double square = 1.0 + h.x(0) - 36.0 / 256.0;
    if (!h.ok || square <= 0) continue;
    ++complex_points;
    ASSERT_EQ(h.constraints.size(), 1);
    EXPECT_NEAR(h.constraints(0), std::sqrt(square) - 0.9, 1e-9) << "k_beta = " << h.x(0);
  }
  EXPECT_GE(complex_points, 1);
}

// Two flight conditions (the objective is then the epigraph t ≤ every condition's measure): two
// identical hover conditions must give the single-condition closed form γ* = 16√(1 + k_β − ω²).
TEST(Epigraph, TwoConditionsReachTheClosedFormOptimumWithEveryAlgorithm) {
  DesignProblem problem = closedFormProblem(0.21, 0.9);
  problem.conditions = {{"hover a", {{"advance_ratio", 0.0}}}, {"hover b", {{"advance_ratio", 0.0}}}};
  const double expected = 16.0 * std::sqrt(1.0 + 0.21 - 0.81);
  for (Algorithm algorithm : {Algorithm::NloptSlsqp, Algorithm::NloptMma, Algorithm::NloptCcsaq}) {
    DesignEvaluator evaluator(problem);
    OptimizerOptions options;
    options.algorithm = algorithm;
    options.max_evaluations = 100;
    options.relative_tolerance = 1e-8;
    const OptimizationResult result = optimize(evaluator, options);
    EXPECT_TRUE(result.success) << algorithmName(algorithm) << ": " << result.message;
    ASSERT_EQ(result.x.size(), 1);
    EXPECT_NEAR(result.x(0), expected, 1e-5) << algorithmName(algorithm);
  }
}

// The optimum of the flap decay γ/16 is the upper bound of γ: Ipopt (which relaxes bounds by 1e-8
// unless told not to) must evaluate only designs inside the bounds and report the bound itself.
TEST(Bounds, NoDesignOutsideTheBoundsIsEvaluatedOrReported) {
  DesignProblem problem = closedFormProblem(0.21, 0.0);
  problem.variables = {{"lock_number", 3.0, 8.0, 5.0, 1.0}};
  for (Algorithm algorithm : {Algorithm::Ipopt, Algorithm::NloptSlsqp, Algorithm::NloptMma}) {
    DesignEvaluator evaluator(problem);
    OptimizerOptions options;
    options.algorithm = algorithm;
    options.max_evaluations = 40;
    const OptimizationResult result = optimize(evaluator, options);
    ASSERT_EQ(result.x.size(), 1);
    EXPECT_LE(result.x(0), 8.0) << algorithmName(algorithm);
    EXPECT_NEAR(result.x(0), 8.0, 1e-6) << algorithmName(algorithm);
    for (const auto& h : result.history) {
      EXPECT_GE(h.x(0), 3.0) << algorithmName(algorithm) << " evaluation " << h.evaluation;
      EXPECT_LE(h.x(0), 8.0) << algorithmName(algorithm) << " evaluation " << h.evaluation;
    }
    EXPECT_LE(result.evaluations, options.max_evaluations) << algorithmName(algorithm);
    // The optimum is the bound: its multiplier is d(γ/16)/dγ = 1/16 per unit of γ.
    const OptimalityCheck check = checkOptimality(problem, result, options.constraint_tolerance);
    EXPECT_TRUE(check.first_order_optimal) << algorithmName(algorithm) << " " << check.stationarity;
    ASSERT_EQ(check.active.size(), 1u) << algorithmName(algorithm);
    EXPECT_EQ(check.active[0].name, "lock_number upper bound");
    EXPECT_NEAR(check.active[0].multiplier, 1.0 / 16.0, 1e-9) << algorithmName(algorithm);
  }
}

// The trimmed rotor at two advance ratios: the max-min of the lag decay. A test on the relative
// change of the epigraph variable used to stop SLSQP (and MMA) at a non-stationary design, its
// torque offset near 0 while the optimum is at the bound −0.005, and Ipopt, with t unscaled, crawled
// (1e-5 per iteration in precone): all three must reach the same optimum.
TEST(Epigraph, TwoFlightConditionsOfTheTrimmedRotorGiveOneOptimumBySlsqpMmaAndIpopt) {
  auto spec_of = [](const char* algorithm) {
    auto json = io::parseJsonText(R"({"model": {"type": "flap_lag_torsion_rotor",
                "parameters": {"hinge_sequence": "flap_lag_pitch"}},
      "floquet": {"azimuth_steps": 128},
      "design": {"variables": [{"name": "precone", "lower": -0.03, "upper": 0.05, "initial": 0.0},
                               {"name": "torque_offset", "lower": -0.005, "upper": 0.005, "initial": 0.0}],
                 "objective": {"maximize": "decay_rate", "mode": "lag"},
                 "constraints": {"decay_margin": 0.01, "frequencies": [{"mode": "flap", "at_least": 1.05},
                                 {"mode": "lag", "at_least": 0.6, "at_most": 0.9}],
                                 "control_limits": {"collective": [0.0, 0.26]}},
                 "conditions": [{"name": "slow", "advance_ratio": 0.2}, {"name": "fast", "advance_ratio": 0.35}]},
      "optimizer": {"max_evaluations": 60, "relative_tolerance": 1e-6}})", "t");
    json["optimizer"]["algorithm"] = algorithm;
    return io::parseOptimizeSpec(json);
  };
  OptimizationResult results[3];
  const char* names[3] = {"nlopt_slsqp", "nlopt_mma", "ipopt"};
  for (int a = 0; a < 3; ++a) {
    auto spec = spec_of(names[a]);
    DesignEvaluator evaluator(spec.problem);
    results[a] = optimize(evaluator, spec.optimizer);
    EXPECT_TRUE(results[a].success) << names[a] << ": " << results[a].message;
    ASSERT_EQ(results[a].x.size(), 2);
    // Each reaches a first-order optimum of the max-min: the active conditions' weights sum to 1.
    const OptimalityCheck check = checkOptimality(spec.problem, results[a], spec.optimizer.constraint_tolerance);
    EXPECT_TRUE(check.first_order_optimal) << names[a] << ": stationarity " << check.stationarity;
    double weights = 0;
    for (const auto& active : check.active)
      if (active.name.rfind("condition ", 0) == 0) weights += active.multiplier;
    EXPECT_NEAR(weights, 1.0, kFirstOrderOptimalStationarity) << names[a];
  }
  for (int a = 1; a < 3; ++a) {
    EXPECT_NEAR(results[0].objective, results[a].objective, 1e-7) << names[a];
    EXPECT_NEAR(results[0].x(0), results[a].x(0), 1e-4 * 0.08) << names[a];
    EXPECT_NEAR(results[0].x(1), results[a].x(1), 1e-4 * 0.01) << names[a];
  }
}

// The multiblade hover rotor's cyclic flap pair: its cos and sin halves trade the label between
// nearby designs. The objective follows the mode by eigenvector overlap when its label is gone,
// so maximizing its damping ratio climbs from 0.60 towards critical damping (ζ = 1, the largest a
// decaying mode can have: the maximum is a kink, so only its neighbourhood is asked for).
TEST(Tracking, TheObjectiveModeIsFollowedWhenItsLabelPassesToItsPartner) {
  auto rotor = makePeriodicModel("rotor_body_hover_multiblade");
  DesignProblem problem;
  problem.model = makePeriodicDesignModel(std::move(rotor));
  problem.variables = {{"lock_number", 2.0, 10.0, 5.0, 1.0}, {"nu_beta", 1.0, 1.3, 1.1, 1.0}};
  problem.objective.mode = "cyclic flap (cos)";
  problem.objective.measure = DampingMeasure::DampingRatio;
  problem.floquet.azimuth_steps = 64;
  DesignEvaluator evaluator(problem);
  OptimizerOptions options;
  options.algorithm = Algorithm::NloptSlsqp;
  options.max_evaluations = 80;
  options.relative_tolerance = 1e-8;
  const OptimizationResult result = optimize(evaluator, options);
  EXPECT_TRUE(result.success) << result.message;
  ASSERT_FALSE(result.history.empty());
  EXPECT_NEAR(result.history.front().objective, 0.604, 1e-3);
  EXPECT_GT(result.objective, 0.95);
  EXPECT_LE(result.objective, 1.0 + 1e-12);
  for (const auto& h : result.history) EXPECT_EQ(h.failure.find("no mode labelled"), std::string::npos) << h.failure;
}

TEST(Spec, DesignBoundsAndFlightConditionsMustBePhysical) {
  try {
    io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"},
      "design": {"variables": [{"name": "k_beta", "lower": -2, "upper": 0.5, "initial": 0},
                               {"name": "lock_number", "lower": 2, "upper": 60, "initial": 5}]}})", "t"));
    FAIL() << "no error";
  } catch (const io::SpecError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("/design/variables/0/lower"), std::string::npos) << text;
    EXPECT_NE(text.find("/design/variables/1/upper"), std::string::npos) << text;
  }
  try {
    io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "precone", "lower": 0, "upper": 0.05}],
                 "conditions": [{"name": "fast", "advance_ratio": 1.5}]}})", "t"));
    FAIL() << "no error";
  } catch (const io::SpecError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("/design/conditions/0/advance_ratio"), std::string::npos) << text;
  }
  try {
    io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "number_of_blades", "lower": 3, "upper": 5, "initial": 3.5},
                               {"name": "precone", "lower": 0, "upper": 0.05}],
                 "conditions": [{"name": "a", "precone": 0.01}, {"name": "b", "advance_ratio": 0.2}]}})", "t"));
    FAIL() << "no error";
  } catch (const io::SpecError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("/design/variables/0/initial"), std::string::npos) << text;
    EXPECT_NE(text.find("/design/conditions/0/precone"), std::string::npos) << text;
  }
}

// docs/spec_format.md: a variable's scale is within 1e6 of its range (or, fixed, of max(|initial|, 1)).
// scale 1e308 made NLopt fail on subnormal bounds and check-gradients fail a correct gradient.
TEST(Spec, AScaleFarFromTheDesignRangeIsBadInput) {
  auto issuePaths = [](const std::string& variables) {
    std::vector<std::string> paths;
    try {
      io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"}, "design": {"variables": [)" +
                                                  variables + "]}}",
                                              "t"));
    } catch (const io::SpecError& error) {
      for (const auto& issue : error.issues()) paths.push_back(issue.path);
    }
    return paths;
  };
  using Paths = std::vector<std::string>;
  // lock_number's range is 15: 1.6e7 and 1.4e-5 are beyond a factor of 1e6, 1.5e6 and 1.5e-5 are not.
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1e308})"),
            Paths{"/design/variables/0/scale"});
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1.6e7})"),
            Paths{"/design/variables/0/scale"});
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1.4e-5})"),
            Paths{"/design/variables/0/scale"});
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1.5e6})"), Paths{});
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1.5e-5})"), Paths{});
  // A fixed variable: against max(|initial|, 1) = 4.
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 4, "upper": 4, "initial": 4, "scale": 1e7})"),
            Paths{"/design/variables/0/scale"});
  EXPECT_EQ(issuePaths(R"({"name": "lock_number", "lower": 4, "upper": 4, "initial": 4, "scale": 1e6})"), Paths{});
}

// docs/spec_format.md: lower <= initial <= upper, all required; bad check steps one issue each.
TEST(Spec, ADesignVariableNeedsItsInitialValueAndEachBadStepIsNamed) {
  try {
    io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"},
      "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16}]},
      "check_gradients": {"steps": [-1e-3, 0, 1e-4]}})", "t"));
    FAIL() << "no error";
  } catch (const io::SpecError& error) {
    std::vector<std::string> paths;
    for (const auto& issue : error.issues()) paths.push_back(issue.path);
    EXPECT_EQ(paths, (std::vector<std::string>{"/design/variables/0/initial", "/check_gradients/steps/0",
                                               "/check_gradients/steps/1"}));
  }
}

// Wrong types of the design lists were silently dropped (a frequency constraint given as an
// object vanished from the problem; a condition that is a number became an empty condition), and a
// design space reaching hinge_offset > root_cutout or root_cutout >= tip_loss, or a fractional
// blade count, was evaluated although analyze rejects such a rotor (exit 2).
TEST(Spec, EveryDesignListIsTypedAndTheWholeDesignSpaceIsAValidRotor) {
  auto paths_of = [](const std::string& text) {
    std::vector<std::string> paths;
    try {
      io::parseOptimizeSpec(io::parseJsonText(text, "t"));
    } catch (const io::SpecError& error) {
      for (const auto& issue : error.issues()) paths.push_back(issue.path);
    }
    return paths;
  };
  using Paths = std::vector<std::string>;
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "precone", "lower": 0, "upper": 0.05, "initial": 0}],
                 "constraints": {"frequencies": {"mode": "lag", "at_least": 0.6}}}})"),
            (Paths{"/design/constraints/frequencies"}));
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "precone", "lower": 0, "upper": 0.05, "initial": 0}],
                 "constraints": {"frequencies": [{"mode": "lag", "at_least": 0.9, "at_most": 0.6}]}}})"),
            (Paths{"/design/constraints/frequencies/0/at_most"}));
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "precone", "lower": 0, "upper": 0.05, "initial": 0}],
                 "conditions": [5, {"name": "a", "advance_ratio": 0.2}, {"name": "a", "advance_ratio": 0.3}]}})"),
            (Paths{"/design/conditions/0", "/design/conditions/2/name"}));
  // Default stations: hinge_offset = root_cutout = 0.05, tip_loss = 0.97.
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "hinge_offset", "lower": 0, "upper": 0.1, "initial": 0.05},
                               {"name": "number_of_blades", "lower": 3, "upper": 5, "initial": 4}]}})"),
            (Paths{"/design/variables/1/name", "/design/variables/0/upper"}));
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "root_cutout", "lower": 0.02, "upper": 0.3, "initial": 0.1}],
                 "conditions": [{"name": "a", "tip_loss": 0.97}, {"name": "b", "tip_loss": 0.25}]}})"),
            (Paths{"/design/variables/0/lower", "/design/variables/0/upper"}));
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor"},
      "design": {"variables": [{"name": "precone", "lower": 0, "upper": 0.05, "initial": 0}],
                 "conditions": [{"name": "a", "root_cutout": 0.01}]}})"),
            (Paths{"/design/conditions/0/root_cutout"}));
  // A design space that is valid everywhere is accepted.
  EXPECT_EQ(paths_of(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"root_cutout": 0.1}},
      "design": {"variables": [{"name": "hinge_offset", "lower": 0, "upper": 0.1, "initial": 0.05},
                               {"name": "root_cutout", "lower": 0.1, "upper": 0.2, "initial": 0.1},
                               {"name": "tip_loss", "lower": 0.9, "upper": 1, "initial": 0.97}],
                 "constraints": {"frequencies": [{"mode": "lag", "at_least": 0.6, "at_most": 0.6}]}}})"),
            Paths{});
}

// A fixed design variable (lower = upper) with the default scale: it was scaled by 1e-12, so
// NLopt's relative step test ‖Δy‖ < tol·‖y‖ passed at once and SLSQP, MMA and CCSAQ stopped after
// 2-4 evaluations at a design the KKT check rejects. COBYLA's initial step, a tenth of the bounds'
// width, was 0, which NLopt refuses ("zero step size", thrown after the initial design: the run
// failed with no result). The closed form γ* = 16√(1 + k_β − ω²) holds with k_β at 0.21 (COBYLA to
// 1e-4, as ClosedForm.GradientFreeCobylaReachesTheSameOptimum; the others to 1e-6).
TEST(Spec, AFixedDesignVariableIsHeldByEveryAlgorithmWithoutStoppingIt) {
  for (const char* algorithm : {"nlopt_slsqp", "nlopt_mma", "nlopt_ccsaq", "nlopt_cobyla", "ipopt"}) {
    const std::string text = std::string(R"({"model": {"type": "flapping_blade", "parameters": {"advance_ratio": 0.0}},
      "floquet": {"azimuth_steps": 64},
      "design": {"variables": [{"name": "lock_number", "lower": 1, "upper": 16, "initial": 4, "scale": 1},
                               {"name": "k_beta", "lower": 0.21, "upper": 0.21, "initial": 0.21}],
                 "objective": {"maximize": "decay_rate", "mode": "flap"},
                 "constraints": {"frequencies": [{"mode": "flap", "at_least": 0.9}]}},
      "optimizer": {"algorithm": ")") + algorithm + R"(", "max_evaluations": 200, "relative_tolerance": 1e-10}})";
    const auto spec = io::parseOptimizeSpec(io::parseJsonText(text, "t"));
    DesignEvaluator evaluator(spec.problem);
    OptimizationResult result;
    ASSERT_NO_THROW(result = optimize(evaluator, spec.optimizer)) << algorithm;
    EXPECT_TRUE(result.success) << algorithm << ": " << result.message;
    ASSERT_EQ(result.x.size(), 2);
    EXPECT_NEAR(result.x(0), 16.0 * std::sqrt(1.21 - 0.81), std::string(algorithm) == "nlopt_cobyla" ? 1e-4 : 1e-6)
        << algorithm;
    EXPECT_EQ(result.x(1), 0.21) << algorithm;
  }
}

// A label the model never gives is found when the spec is read, before anything runs or is
// written (it was found by the first evaluation, after spec.json and a history line were written);
// the rotor-body, which has no "flap" (its flap is "rotor flap"), must be told its mode.
TEST(Spec, AnObjectiveModeTheModelDoesNotHaveIsBadInputNamedByPath) {
  const char* specs[][3] = {
      {R"({"model": {"type": "flapping_blade"}, "design": {"variables": [{"name": "lock_number", "lower": 2, "upper": 8, "initial": 5}],
          "objective": {"mode": "lag"}}})", "/design/objective/mode", "\"flap\""},
      {R"({"model": {"type": "flap_lag_torsion_rotor"}, "design": {"variables": [{"name": "lock_number", "lower": 2, "upper": 8, "initial": 5}],
          "objective": {"mode": "lag"}, "constraints": {"frequencies": [{"mode": "lagg", "at_least": 0.5}]}}})",
       "/design/constraints/frequencies/0/mode", "did you mean \"lag\""},
      {R"({"model": {"type": "rotor_body_hover"}, "design": {"variables": [{"name": "lock_number", "lower": 2, "upper": 8, "initial": 5}]}})",
       "/design/objective/mode", "one of \"rotor flap\" \"body roll\" \"body pitch\""}};
  for (const auto& [text, path, expected] : specs) {
    try {
      io::parseOptimizeSpec(io::parseJsonText(text, "t"));
      ADD_FAILURE() << "no error for " << text;
    } catch (const io::SpecError& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(expected), std::string::npos) << what;
    }
  }
  // The defaults where the model has them: the rotor's lag, the flapping blade's flap.
  EXPECT_EQ(io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"},
      "design": {"variables": [{"name": "lock_number", "lower": 2, "upper": 8, "initial": 5}]}})", "t")).problem.objective.mode, "flap");
}

// A problem built in code (no spec) is checked by its initial design's evaluation instead.
TEST(Spec, AnObjectiveModeTheModelDoesNotHaveFailsTheInitialDesignOfAProblemBuiltInCode) {
  const auto spec = io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"},
      "floquet": {"azimuth_steps": 32},
      "design": {"variables": [{"name": "lock_number", "lower": 2, "upper": 8, "initial": 5}]}})", "t"));
  DesignProblem problem = spec.problem;
  problem.objective.mode = "lag";
  DesignEvaluator evaluator(problem);
  try {
    optimize(evaluator, spec.optimizer);
    FAIL() << "no error";
  } catch (const UnknownModeError& error) {
    EXPECT_EQ(error.path, "/design/objective/mode");
    EXPECT_NE(std::string(error.what()).find("'flap'"), std::string::npos) << error.what();
  }
}

TEST(Spec, DefaultOptimizeSpecIsValidAndBadOnesAreNamed) {
  const auto spec = io::parseOptimizeSpec(io::parseJsonText(io::defaultOptimizeSpec(), "default"));
  EXPECT_EQ(spec.problem.variables.size(), 4u);
  EXPECT_TRUE(spec.problem.model->isTrimmed());
  try {
    io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flapping_blade"},
      "design": {"variables": [{"name": "lock_numbr", "lower": 1, "upper": 2}, {"name": "k_beta", "lower": 1, "upper": 0}]},
      "optimizer": {"algorithm": "slsqp"}})", "t"));
    FAIL() << "no error";
  } catch (const io::SpecError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find("/design/variables/0/name"), std::string::npos) << text;
    EXPECT_NE(text.find("/design/variables/1/upper"), std::string::npos) << text;
    EXPECT_NE(text.find("/optimizer/algorithm"), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace rotorsens::design

namespace rotorsens::design {
namespace {

// The default lag-damping problem (forward-flight rotor, re-trimmed at every point): NLopt SLSQP
// and Ipopt reach the same optimum, better than the start.
TEST(ForwardFlight, SlsqpAndIpoptReachTheSameOptimumBetterThanTheStart) {
  auto spec_of = [](const char* algorithm) {
    auto json = io::parseJsonText(io::defaultOptimizeSpec(), "default");
    json["floquet"]["azimuth_steps"] = 256;  // cheaper quadrature; the gradients stay ~1e-5 accurate
    json["optimizer"]["algorithm"] = algorithm;
    return io::parseOptimizeSpec(json);
  };
  OptimizationResult results[2];
  const char* names[2] = {"nlopt_slsqp", "ipopt"};
  double start = 0;
  for (int a = 0; a < 2; ++a) {
    auto spec = spec_of(names[a]);
    DesignEvaluator evaluator(spec.problem);
    results[a] = optimize(evaluator, spec.optimizer);
    EXPECT_TRUE(results[a].success) << names[a] << ": " << results[a].message;
    ASSERT_FALSE(results[a].history.empty());
    start = results[a].history.front().objective;
    EXPECT_GT(results[a].objective, start + 1e-3) << names[a];
    EXPECT_GT(results[a].trims, 1);
  }
  // Same optimum: objective to 1e-6, each design variable to 1e-4 of its range.
  EXPECT_NEAR(results[0].objective, results[1].objective, 1e-6);
  const auto spec = spec_of("ipopt");
  for (size_t i = 0; i < spec.problem.variables.size(); ++i) {
    const auto& v = spec.problem.variables[i];
    EXPECT_NEAR(results[0].x(i), results[1].x(i), 1e-4 * (v.upper - v.lower)) << v.name;
  }
}

// The pitch mode of the flap-lag-pitch rotor at μ = 0.3, γ = 8 climbs with the cg offset, about
// 370/rev per unit: 3.50/rev at cg 0.00114, 5.08/rev at 0.00568, where its harmonics are spread (the
// dominant one carries a third of them). Ipopt stepped between those two designs: the constraint
// took the branch nearest the previous frequency, 3.08/rev, two harmonics below the analysis's own
// and below the branch followed in small steps, and Ipopt ended at a design it took to meet
// pitch ≤ 3.5/rev whose pitch frequency was 5.5/rev.
TEST(ForwardFlight, AFrequencyConstraintAcrossALargeStepIsTheBranchSmallStepsFollow) {
  const io::OptimizeSpec spec = io::parseOptimizeSpec(io::parseJsonText(R"({"model": {"type": "flap_lag_torsion_rotor",
      "parameters": {"advance_ratio": 0.3, "lock_number": 8.0, "hinge_sequence": "flap_lag_pitch"}},
    "floquet": {"azimuth_steps": 256},
    "design": {"variables": [{"name": "cg_offset", "lower": -0.004, "upper": 0.009, "initial": 0.0}],
               "objective": {"maximize": "decay_rate", "mode": "lag"},
               "constraints": {"frequencies": [{"mode": "pitch", "at_most": 3.5}]}}})", "t"));
  auto fresh = [&] {
    DesignProblem problem = spec.problem;
    problem.model = spec.problem.model->clone();  // no warm start shared
    return problem;
  };
  auto pitchFrequency = [](const PointEvaluation& e) { return 3.5 - e.constraints(0); };
  const double from = 0.0011358787304501974, to = 0.005681798217642075;  // Ipopt's step
  DesignEvaluator stepping(fresh());
  ASSERT_TRUE(stepping.evaluate(Vector::Constant(1, from)).ok);
  const PointEvaluation across = stepping.evaluate(Vector::Constant(1, to));
  ASSERT_TRUE(across.ok) << across.failure;
  ASSERT_EQ(across.constraints.size(), 1);
  double analysed = NAN;  // the analysis's pitch frequency (dominant branch)
  for (Eigen::Index k = 0; k < across.conditions[0].exponents.size(); ++k)
    if (across.conditions[0].labels[k] == "pitch" && across.conditions[0].exponents(k).imag() >= 0)
      analysed = across.conditions[0].exponents(k).imag();
  // The same frequency followed in 20 steps of about 0.08/rev each (no branch question arises).
  DesignEvaluator walking(fresh());
  double followed = NAN;
  for (int i = 0; i <= 20; ++i) {
    const PointEvaluation e = walking.evaluate(Vector::Constant(1, from + (to - from) * i / 20.0), false);
    ASSERT_TRUE(e.ok) << e.failure;
    if (i > 0) EXPECT_LT(std::abs(pitchFrequency(e) - followed), 0.25) << "step " << i;
    followed = pitchFrequency(e);
  }
  EXPECT_GT(followed, 4.5);  // it climbed past 4.5/rev
  EXPECT_NEAR(pitchFrequency(across), followed, 1e-9);
  EXPECT_NEAR(pitchFrequency(across), analysed, 1e-12);
}

// An interrupted run resumed from its history (through the JSON lines) retraces the recorded
// evaluations without computing them and ends exactly where the uninterrupted run ended.
class Resume : public ::testing::TestWithParam<Algorithm> {};

TEST_P(Resume, ReplayingTheRecordedEvaluationsEndsAtTheUninterruptedOptimum) {
  const DesignProblem problem = closedFormProblem(0.21, 0.9);
  OptimizerOptions options;
  options.algorithm = GetParam();
  options.max_evaluations = 100;
  options.relative_tolerance = 1e-10;
  DesignEvaluator whole_evaluator(problem);
  const OptimizationResult whole = optimize(whole_evaluator, options);
  ASSERT_TRUE(whole.success) << whole.message;
  ASSERT_GE(whole.history.size(), 4u);
  for (int interrupted_after : {1, 3, static_cast<int>(whole.history.size()) - 1}) {
    std::vector<PointEvaluation> record;
    for (int i = 0; i < interrupted_after; ++i)
      record.push_back(io::historyLineEvaluation(problem, io::historyLineJson(problem, whole.history[i])));
    DesignEvaluator evaluator(problem);
    evaluator.replay(record);
    const OptimizationResult resumed = optimize(evaluator, options);
    EXPECT_EQ(evaluator.replayed(), interrupted_after);
    EXPECT_FALSE(evaluator.replayDiverged());
    ASSERT_EQ(resumed.history.size(), whole.history.size()) << "after " << interrupted_after;
    for (size_t i = 0; i < whole.history.size(); ++i) {
      EXPECT_EQ(resumed.history[i].x, whole.history[i].x) << "evaluation " << i + 1;
      EXPECT_EQ(resumed.history[i].replayed, static_cast<int>(i) < interrupted_after);
    }
    EXPECT_EQ(resumed.x, whole.x);
    EXPECT_EQ(resumed.objective, whole.objective);
    // Only the evaluations beyond the record are computed (the state comes with the record).
    EXPECT_EQ(evaluator.floquetAnalyses(), static_cast<long>(whole.history.size()) - interrupted_after);
  }
}

INSTANTIATE_TEST_SUITE_P(Optimizers, Resume, ::testing::Values(Algorithm::NloptSlsqp, Algorithm::Ipopt),
                         [](const auto& info) { return std::string(algorithmName(info.param)); });

TEST(ResumeRecord, TheTrimmedRotorResumesBitForBitWithItsWarmStartsAndTracking) {
  // The forward-flight problem warm-starts every trim from the previous one and tracks the lag
  // mode and the frequency branches: all of it travels in the history, so a run cut in the middle
  // and resumed evaluates exactly the points, and gets exactly the numbers, of the uninterrupted run.
  const io::Json spec = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/optimize_precone_torque_offset.json");
  const io::OptimizeSpec parsed = io::parseOptimizeSpec(spec);
  auto fresh = [&] {
    DesignProblem problem = parsed.problem;
    problem.model = parsed.problem.model->clone();  // no warm start shared between runs
    return problem;
  };
  DesignEvaluator whole_evaluator(fresh());
  const OptimizationResult whole = optimize(whole_evaluator, parsed.optimizer);
  ASSERT_GE(whole.history.size(), 3u);
  const int cut = static_cast<int>(whole.history.size()) / 2;
  std::vector<PointEvaluation> record;
  for (int i = 0; i < cut; ++i)
    record.push_back(io::historyLineEvaluation(parsed.problem, io::historyLineJson(parsed.problem, whole.history[i])));
  DesignEvaluator evaluator(fresh());
  evaluator.replay(record);
  const OptimizationResult resumed = optimize(evaluator, parsed.optimizer);
  ASSERT_EQ(resumed.history.size(), whole.history.size());
  for (size_t i = 0; i < whole.history.size(); ++i) {
    EXPECT_EQ(resumed.history[i].x, whole.history[i].x) << "evaluation " << i + 1;
    EXPECT_EQ(resumed.history[i].objective, whole.history[i].objective) << "evaluation " << i + 1;
  }
  EXPECT_EQ(resumed.x, whole.x);
  EXPECT_EQ(evaluator.trims(), static_cast<long>(whole.history.size()) - cut);
}

TEST(ResumeRecord, AHistoryOfAnotherProblemIsRefused) {
  const DesignProblem problem = closedFormProblem(0.21, 0.9);
  HistoryEntry entry;
  entry.evaluation = 1;
  entry.x = Vector::Constant(1, 4.0);
  entry.constraints = Vector::Zero(0);
  DesignProblem other = problem;
  other.variables[0].name = "k_beta";
  EXPECT_THROW(io::historyLineEvaluation(other, io::historyLineJson(problem, entry)), std::runtime_error);
}

}  // namespace
}  // namespace rotorsens::design
