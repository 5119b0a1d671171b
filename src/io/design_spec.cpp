#include "rotorsens/io/design_spec.hpp"

#include <algorithm>
#include <cmath>

namespace rotorsens::io {

namespace {

// The lift acts from the root cutout to the tip-loss station, outboard of the hinge:
// hinge_offset <= root_cutout < tip_loss must hold at every design the optimizer may evaluate
// (anywhere within the bounds) at every flight condition, as analyze requires of one rotor.
void checkBladeStations(const trim::RotorParameters& base, const design::DesignProblem& problem,
                        const std::string& design_path, SpecIssues& issues) {
  struct Station {
    double lower, upper;
    std::string lower_path, upper_path;  // where the smallest / largest value comes from
  };
  std::vector<design::FlightCondition> conditions = problem.conditions;
  if (conditions.empty()) conditions.push_back({"nominal", {}});
  std::vector<std::string> reported;
  auto add = [&](const std::string& path, const std::string& found, const std::string& expected) {
    if (std::find(reported.begin(), reported.end(), path) != reported.end()) return;
    reported.push_back(path);
    issues.add(path, found, expected);
  };
  for (size_t c = 0; c < conditions.size(); ++c) {
    auto station = [&](const std::string& name) {
      for (size_t i = 0; i < problem.variables.size(); ++i)
        if (problem.variables[i].name == name) {
          const std::string at = design_path + "/variables/" + std::to_string(i);
          return Station{problem.variables[i].lower, problem.variables[i].upper, at + "/lower", at + "/upper"};
        }
      for (const auto& [key, value] : conditions[c].values)
        if (key == name) {
          const std::string at = design_path + "/conditions/" + std::to_string(c) + "/" + name;
          return Station{value, value, at, at};
        }
      const double value = trim::rotorParameter(base, name);
      return Station{value, value, "/model/parameters/" + name, "/model/parameters/" + name};
    };
    const Station hinge = station("hinge_offset"), cutout = station("root_cutout"), tip = station("tip_loss");
    // The design side is named: a variable's bound, else a condition's value (the model's own
    // values were checked with the model).
    auto inDesign = [&](const std::string& path) { return path.rfind(design_path + "/", 0) == 0; };
    auto designSide = [&](const std::string& first, const std::string& second) {
      return inDesign(first) ? first : second;
    };
    const std::string hinge_conflict = hingeCutoutConflict(hinge.upper, cutout.lower);
    if (!hinge_conflict.empty() && (inDesign(cutout.lower_path) || inDesign(hinge.upper_path))) {
      const std::string path = designSide(cutout.lower_path, hinge.upper_path);
      add(path, formatNumber(path == cutout.lower_path ? cutout.lower : hinge.upper),
          "bounds within which the span is valid everywhere; at their extremes it needs " + hinge_conflict);
    }
    const std::string tip_conflict = cutoutTipConflict(cutout.upper, tip.lower);
    if (!tip_conflict.empty() && (inDesign(cutout.upper_path) || inDesign(tip.lower_path))) {
      const std::string path = designSide(cutout.upper_path, tip.lower_path);
      add(path, formatNumber(path == cutout.upper_path ? cutout.upper : tip.lower),
          "bounds within which the span is valid everywhere; at their extremes it needs " + tip_conflict);
    }
  }
}

}  // namespace

OptimizeSpec parseOptimizeSpec(const Json& json) {
  SpecIssues issues;
  OptimizeSpec spec;
  spec.base = readAnalyzeSpec(json, issues, {"design", "optimizer", "check_gradients"});
  JsonReader root(json, "", issues);
  design::DesignProblem& problem = spec.problem;
  problem.floquet = spec.base.request.floquet;
  problem.finite_difference = spec.base.request.finite_difference;
  std::vector<std::string> known;
  if (spec.base.rotor) {
    problem.model = design::makeRotorDesignModel(spec.base.rotor->parameters, spec.base.rotor->trim);
    known = trim::rotorParameterNames();
  } else if (spec.base.system) {
    known = spec.base.system->parameterNames();
    problem.model = design::makePeriodicDesignModel(spec.base.system->clone());
  }

  JsonReader d = root.object("design", true);
  d.rejectUnknownKeys({"variables", "conditions", "objective", "constraints"});
  if (!d.has("variables") || !d.raw().at("variables").is_array() || d.raw().at("variables").empty())
    d.issue("variables", "a non-empty array of {name, lower, upper, initial, scale}");
  else {
    const Json& list = d.raw().at("variables");
    for (size_t i = 0; i < list.size(); ++i) {
      JsonReader v(list[i], d.path() + "/variables/" + std::to_string(i), issues);
      if (!list[i].is_object()) {
        issues.add(v.path(), describeValue(list[i]), "an object {name, lower, upper, initial, scale}");
        continue;
      }
      v.rejectUnknownKeys({"name", "lower", "upper", "initial", "scale"});
      design::DesignVariable var;
      var.name = v.text("name", "", known, true);
      // The optimizers move every variable continuously: a blade count between whole numbers is
      // never a valid rotor (as in analyze and sweep, where a fractional one is rejected). Nor
      // would one optimization per count differ: at a given solidity N has no effect at all.
      if (var.name == "number_of_blades" && spec.base.rotor)
        v.issue("name", "a continuous rotor parameter (number_of_blades is a whole number, and it has no effect: " +
                            trim::bladeCountNote() + ")");
      // The bounds stay inside the parameter's physical range, as a spec's parameter value must
      // (analyze, sweep): the optimizer evaluates the bounds themselves.
      const bool rotor = spec.base.rotor.has_value();
      const double fallback = (!var.name.empty() && problem.model) ? problem.model->parameter(var.name) : 0.0;
      var.lower = v.number("lower", 0, -INFINITY, INFINITY, true);
      var.upper = v.number("upper", 0, -INFINITY, INFINITY, true);
      // Required (docs/spec_format.md): the parameter's model value may lie outside the bounds, and a
      // silent default would start the optimizer somewhere the spec never said.
      if (!v.has("initial")) v.issue("initial", "the starting value, a number within [lower, upper]");
      var.initial = v.number("initial", fallback);
      // Checked as given (not replaced by a fallback), so one bad bound is one issue.
      for (const auto& [key, value] : {std::pair{"lower", var.lower}, {"upper", var.upper}, {"initial", var.initial}})
        if (v.has(key)) checkParameterValue(v, key, rotor, var.name, value);
      // The optimizers see x / scale. A fixed variable (lower = upper) has no width to scale by:
      // scaling it by 1e-12 made it ~1e12 in the optimizer's units, which swamped NLopt's
      // relative step test ‖Δy‖ < tol·‖y‖ (it stopped after 2-4 evaluations, far from the optimum).
      const double width = std::abs(var.upper - var.lower);
      constexpr double kScaleRatio = 1e6;
      var.scale = v.number("scale", width > 0 ? width : std::max(std::abs(var.initial), 1.0), 0.0, INFINITY, false, true);
      // Checked only where both bounds were read: a missing or bad one is its own issue (it was
      // reported again, as "upper >= lower" and "initial within [lower, upper]", against the
      // fallback 0).
      const bool bounds_read = v.has("lower") && v.has("upper") && v.raw().at("lower").is_number() && v.raw().at("upper").is_number();
      if (bounds_read && var.lower > var.upper) v.issue("upper", "upper >= lower (" + formatNumber(var.lower) + ")");
      // The optimizer's unit: bounds a width of 1e308 apart overflowed to an infinite scale, and
      // every design the optimizer asked for was NaN (CVODES failed on it, exit 1).
      else if (bounds_read && !std::isfinite(width))
        v.issue("upper", "bounds whose width upper - lower is a finite number (it overflows: lower " +
                             formatNumber(var.lower) + ")");
      else if (bounds_read && v.has("initial") && (var.initial < var.lower || var.initial > var.upper))
        v.issue("initial", "a value within [lower, upper] = [" + formatNumber(var.lower) + ", " + formatNumber(var.upper) + "]");
      // A unit far from the design range leaves the optimizer nothing to resolve: scale 1e308 made
      // NLopt fail on subnormal bounds (3e-308) and check-gradients' steps all collapse onto the
      // bounds' room, so that it failed a correct gradient.
      else if (bounds_read && v.has("scale") && std::isfinite(var.scale) && var.scale > 0) {
        const double unit = width > 0 ? width : std::max(std::abs(var.initial), 1.0);
        if (var.scale > kScaleRatio * unit || var.scale < unit / kScaleRatio)
          v.issue("scale", "a unit within a factor of 1e6 of the variable's " +
                               std::string(width > 0 ? "range upper - lower = " : "magnitude max(|initial|, 1) = ") +
                               formatNumber(unit));
      }
      for (const auto& other : problem.variables)
        if (other.name == var.name) v.issue("name", "a parameter not already a design variable");
      problem.variables.push_back(var);
    }
  }
  if (d.has("conditions")) {
    const Json& list = d.raw().at("conditions");
    if (!list.is_array()) d.issue("conditions", "an array of {name, parameter: value, ...}");
    else
      for (size_t i = 0; i < list.size(); ++i) {
        JsonReader c(list[i], d.path() + "/conditions/" + std::to_string(i), issues);
        if (!list[i].is_object()) {
          issues.add(c.path(), describeValue(list[i]), "an object {name, parameter: value, ...}");
          continue;
        }
        design::FlightCondition condition;
        condition.name = c.text("name", "condition " + std::to_string(i));
        for (const auto& other : problem.conditions)
          if (other.name == condition.name) c.issue("name", "a name not already used by another condition");
        std::vector<std::string> keys = known;
        keys.push_back("name");
        c.rejectUnknownKeys(keys);
        for (const auto& name : known)
          if (c.has(name)) {
            for (const auto& variable : problem.variables)
              if (variable.name == name)
                c.issue(name, "no value for " + name + ": it is a design variable, which the optimizer sets");
            condition.values.emplace_back(name, readParameterValue(c, name, spec.base.rotor.has_value(), name, 0.0));
          }
        problem.conditions.push_back(condition);
      }
  }
  if (spec.base.rotor) checkBladeStations(spec.base.rotor->parameters, problem, d.path(), issues);
  JsonReader objective = d.object("objective");
  objective.rejectUnknownKeys({"maximize", "mode"});
  problem.objective.measure = objective.text("maximize", "decay_rate", {"decay_rate", "damping_ratio"}) == "damping_ratio"
                                  ? design::DampingMeasure::DampingRatio
                                  : design::DampingMeasure::DecayRate;
  // Mode labels are checked against the model's own (possibleModeLabels) here, before anything
  // runs or is written: "lag" of the flapping blade was found only by the first evaluation, which
  // had already written the run's spec.json and a history line. The default is the rotor's lag or
  // a model's flap; a model with neither (the rotor-body's flap is "rotor flap" or a multiblade
  // one) must be told which.
  const std::vector<std::string> labels = problem.model ? problem.model->possibleModeLabels() : std::vector<std::string>{};
  const std::string default_mode = spec.base.rotor ? "lag" : "flap";
  const bool has_default = std::find(labels.begin(), labels.end(), default_mode) != labels.end();
  problem.objective.mode = objective.text("mode", default_mode, labels, !has_default && !labels.empty());
  JsonReader constraints = d.object("constraints");
  constraints.rejectUnknownKeys({"decay_margin", "frequencies", "control_limits"});
  if (constraints.has("decay_margin")) problem.decay_margin = constraints.number("decay_margin", 0.0, -10.0, 10.0);
  if (constraints.has("frequencies")) {
    const Json& list = constraints.raw().at("frequencies");
    if (!list.is_array()) constraints.issue("frequencies", "an array of {mode, at_least, at_most}");
    for (size_t i = 0; list.is_array() && i < list.size(); ++i) {
      JsonReader f(list[i], constraints.path() + "/frequencies/" + std::to_string(i), issues);
      f.rejectUnknownKeys({"mode", "at_least", "at_most"});
      design::FrequencyConstraint fc;
      fc.mode = f.text("mode", "", labels, true);
      fc.at_least = f.number("at_least", -INFINITY);
      fc.at_most = f.number("at_most", INFINITY);
      if (!f.has("at_least") && !f.has("at_most")) f.issue("at_least", "at_least and/or at_most");
      else if (fc.at_least > fc.at_most)
        f.issue("at_most", "at_most >= at_least (" + formatNumber(fc.at_least) + "): no frequency satisfies both");
      problem.frequencies.push_back(fc);
    }
  }
  if (constraints.has("control_limits")) {
    JsonReader limits = constraints.object("control_limits");
    if (!spec.base.rotor) constraints.issue("control_limits", "no control limits: only the trimmed rotor has controls");
    const char* names[3] = {"collective", "cosine_cyclic", "sine_cyclic"};
    limits.rejectUnknownKeys({names[0], names[1], names[2]});
    for (int c = 0; c < 3; ++c) {
      if (!limits.has(names[c])) continue;
      const Json& pair = limits.raw().at(names[c]);
      if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number() || !pair[1].is_number() || pair[0] > pair[1]) {
        limits.issue(names[c], "[lower, upper] in rad with lower <= upper");
        continue;
      }
      problem.control_limits.push_back({c, pair[0].get<double>(), pair[1].get<double>()});
    }
  }

  JsonReader optimizer = root.object("optimizer");
  optimizer.rejectUnknownKeys({"algorithm", "max_evaluations", "relative_tolerance", "constraint_tolerance", "gradient"});
  const std::string algorithm = optimizer.text("algorithm", "nlopt_slsqp",
                                               {"nlopt_slsqp", "nlopt_mma", "nlopt_ccsaq", "nlopt_cobyla", "ipopt"});
  design::parseAlgorithm(algorithm, &spec.optimizer.algorithm);
  spec.optimizer.max_evaluations = static_cast<int>(optimizer.integer("max_evaluations", 60, 1, 100000));
  spec.optimizer.relative_tolerance = optimizer.number("relative_tolerance", 1e-7, 1e-14, 0.1, false, true);
  spec.optimizer.constraint_tolerance = optimizer.number("constraint_tolerance", 1e-8, 0.0, 0.1, false, true);
  const std::string gradient = optimizer.text("gradient", "adjoint", {"adjoint", "chain_rule", "finite_difference"});
  parseMethod(gradient, &problem.gradient);

  JsonReader check = root.object("check_gradients");
  check.rejectUnknownKeys({"steps", "tolerance"});
  spec.check_steps = {1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
  if (check.has("steps")) {
    const Json& steps = check.raw().at("steps");
    if (!steps.is_array() || steps.empty()) check.issue("steps", "a non-empty array of positive relative steps");
    else {
      spec.check_steps.clear();
      // One issue per bad step, at its own path: [-1e-3, 0] is two problems, not one said twice.
      for (size_t i = 0; i < steps.size(); ++i)
        if (steps[i].is_number() && steps[i].get<double>() > 0 && std::isfinite(steps[i].get<double>()))
          spec.check_steps.push_back(steps[i].get<double>());
        else
          issues.add(check.path() + "/steps/" + std::to_string(i), describeValue(steps[i]), "a positive relative step");
    }
  }
  spec.check_tolerance = check.number("tolerance", 1e-5, 0.0, 1.0, false, true);
  issues.throwIfAny();
  return spec;
}

const char* defaultOptimizeSpec() {
  return R"({
  "description": "Maximize the lag decay rate of the forward-flight rotor at mu = 0.3 over precone, torque offset, cg offset and Lock number, re-trimming at every design point. The rotor uses the flap-lag-pitch hinge sequence: with the paper's literal flap-pitch-lag sequence the soft pitch spring of Table 2 carries sin(zeta) times the flap moment, and the design space is riddled with frequency-locked flap and lag roots (results/forward_flight.md). The frequency constraints keep flap and lag apart and away from the locks.",
  "model": {"type": "flap_lag_torsion_rotor",
            "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005, "hinge_sequence": "flap_lag_pitch"}},
  "floquet": {"azimuth_steps": 1024},
  "design": {
    "variables": [
      {"name": "precone", "lower": -0.03, "upper": 0.05, "initial": 0.0},
      {"name": "torque_offset", "lower": -0.005, "upper": 0.005, "initial": 0.0},
      {"name": "cg_offset", "lower": -0.005, "upper": 0.005, "initial": -0.00006},
      {"name": "lock_number", "lower": 4.5, "upper": 7.0, "initial": 5.5}
    ],
    "objective": {"maximize": "decay_rate", "mode": "lag"},
    "constraints": {"decay_margin": 0.01,
                    "frequencies": [{"mode": "flap", "at_least": 1.05}, {"mode": "lag", "at_least": 0.6, "at_most": 0.9}],
                    "control_limits": {"collective": [0.0, 0.26]}}
  },
  "optimizer": {"algorithm": "nlopt_slsqp", "max_evaluations": 100, "relative_tolerance": 1e-6, "gradient": "adjoint"}
})";
}

}  // namespace rotorsens::io
