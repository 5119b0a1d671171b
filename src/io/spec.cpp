#include "rotorsens/io/spec.hpp"

#include <algorithm>
#include <cmath>

#include "rotorsens/model_registry.hpp"

namespace rotorsens::io {
namespace {

using Range = ParameterRange;

Range periodicRange(const std::string& name) {
  const double inf = std::numeric_limits<double>::infinity();
  if (name == "lock_number") return {0.0, 50.0, false};
  if (name == "nu_beta") return {0.0, 10.0, true};
  if (name == "roll_inertia" || name == "pitch_inertia") return {0.0, inf, true};
  if (name == "k_beta") return {-1.0, 100.0, true};
  if (name == "advance_ratio") return {0.0, 1.0, false};
  if (name.rfind("frequency_", 0) == 0) return {0.0, 100.0, true};
  if (name.rfind("damping_", 0) == 0) return {-1.0, 1.0, true};
  return {-inf, inf, false};
}

std::vector<std::string> methodNames() {
  return {methodName(SensitivityMethod::Adjoint), methodName(SensitivityMethod::ChainRule),
          methodName(SensitivityMethod::FiniteDifference)};
}

Range rotorRange(const std::string& name) {
  const double inf = std::numeric_limits<double>::infinity();
  if (name == "lock_number") return {0.0, 50.0, true};  // hub loads scale with 1/γ
  if (name == "tip_loss") return {0.0, 1.0, true};
  if (name == "advance_ratio") return {0.0, 0.9, false};
  if (name == "thrust_coefficient") return {0.0, 0.05, true};
  // The count enters the thrust and hub moments through N/(2π) per blade; with the solidity an input
  // of its own it cancels from C_T/σ, but a fraction of a blade is never a valid rotor.
  if (name == "number_of_blades") return {1.0, 12.0, false, true};
  if (name == "structural_damping") return {0.0, 1.0, false};
  for (const char* positive : {"solidity", "lift_curve_slope", "chord", "radius_of_gyration", "flap_frequency",
                               "lag_frequency", "pitch_frequency"})
    if (name == positive) return {0.0, inf, true};
  if (name == "root_cutout" || name == "hinge_offset") return {0.0, 0.5, false};
  if (name == "drag_coefficient") return {0.0, 1.0, false};
  // α enters only through λ = μ tan α + λ_i (FF-11, FF-23): tan is π-periodic, so an angle beyond
  // ±π/2 would silently fly as α ∓ π, and ±π/2 itself has no forward speed μ = V cos α.
  if (name == "shaft_angle") return {-kPi / 2, kPi / 2, true, false, true};
  return {-inf, inf, false};
}

}  // namespace

ParameterRange parameterRange(bool rotor, const std::string& name) {
  return rotor ? rotorRange(name) : periodicRange(name);
}

bool checkParameterValue(JsonReader& where, const std::string& key, bool rotor, const std::string& name, double value) {
  const ParameterRange range = parameterRange(rotor, name);
  if (range.contains(value)) return true;
  where.issue(key, range.describe() + (key == name ? "" : " (the range of " + name + ")"));
  return false;
}

double readParameterValue(JsonReader& where, const std::string& key, bool rotor, const std::string& name,
                          double fallback, bool required) {
  const bool given = where.has(key) && where.raw().at(key).is_number();
  const double value = where.number(key, fallback, -INFINITY, INFINITY, required);
  return given && !checkParameterValue(where, key, rotor, name, value) ? fallback : value;
}

bool ParameterRange::contains(double value) const {
  return std::isfinite(value) && (open_lower ? value > lower : value >= lower) &&
         (open_upper ? value < upper : value <= upper) &&
         (!integer || value == std::round(value));
}

std::string ParameterRange::describe() const {
  return (integer ? "an integer, " : "") + rangeDescription(lower, upper, open_lower, open_upper);
}

std::string hingeCutoutConflict(double hinge_offset, double root_cutout) {
  if (root_cutout >= hinge_offset) return {};
  return "a root cutout >= hinge_offset: root_cutout " + formatNumber(root_cutout) + " < hinge_offset " +
         formatNumber(hinge_offset) + ", and the lifting blade starts outboard of the hinge";
}

std::string cutoutTipConflict(double root_cutout, double tip_loss) {
  // The lift is integrated from the root cutout to the tip-loss station B: a cutout at or beyond B
  // leaves no lifting blade, and the trim would fail (exit 1) instead of the spec (exit 2).
  if (root_cutout < tip_loss) return {};
  return "a root cutout < tip_loss: root_cutout " + formatNumber(root_cutout) + " >= tip_loss " +
         formatNumber(tip_loss) + ", and the lifting blade ends at the tip-loss station";
}

std::string spanLayoutConflict(const trim::RotorParameters& p) {
  const std::string first = hingeCutoutConflict(p.hinge_offset, p.root_cutout);
  return first.empty() ? cutoutTipConflict(p.root_cutout, p.tip_loss) : first;
}

bool entersSpanLayout(const std::string& name) {
  return name == "hinge_offset" || name == "root_cutout" || name == "tip_loss";
}

RotorSpec readRotorSpec(JsonReader parameters, JsonReader trim) {
  RotorSpec rotor;
  const auto known = trim::rotorParameterNames();
  std::vector<std::string> keys = known;
  keys.push_back("hinge_sequence");  // a configuration, not a differentiable parameter
  parameters.rejectUnknownKeys(keys);
  for (const auto& name : known) {
    if (!parameters.has(name)) continue;
    trim::setRotorParameter(rotor.parameters, name,
                            readParameterValue(parameters, name, true, name, trim::rotorParameter(rotor.parameters, name)));
  }
  if (parameters.has("hinge_sequence")) {
    const std::string sequence = parameters.text("hinge_sequence", "flap_pitch_lag", {"flap_pitch_lag", "flap_lag_pitch"});
    rotor.parameters.hinge_sequence = sequence == "flap_lag_pitch" ? models::HingeSequence::kFlapLagPitch
                                                                   : models::HingeSequence::kFlapPitchLag;
  }
  if (const std::string conflict = spanLayoutConflict(rotor.parameters); !conflict.empty())
    parameters.issue("root_cutout", conflict);
  trim.rejectUnknownKeys({"tolerance", "max_iterations", "continuation", "samples", "integrator"});
  rotor.trim.tolerance = trim.number("tolerance", rotor.trim.tolerance, 1e-14, 1e-3);
  rotor.trim.max_iterations = static_cast<int>(trim.integer("max_iterations", rotor.trim.max_iterations, 1, 1000));
  rotor.trim.continuation = trim.boolean("continuation", rotor.trim.continuation);
  rotor.trim.samples = static_cast<int>(trim.integer("samples", rotor.trim.samples, 8, 4096));
  JsonReader integrator = trim.object("integrator");
  integrator.rejectUnknownKeys({"relative_tolerance", "absolute_tolerance", "max_steps"});
  IntegratorOptions& io = rotor.trim.integrator;
  io.relative_tolerance = integrator.number("relative_tolerance", io.relative_tolerance, 1e-15, 1e-2);
  io.absolute_tolerance = integrator.number("absolute_tolerance", io.absolute_tolerance, 1e-20, 1e-2, false, true);
  io.max_steps = integrator.integer("max_steps", io.max_steps, 10, 100000000);
  return rotor;
}

FloquetOptions readFloquetOptions(JsonReader floquet) {
  FloquetOptions options;
  floquet.rejectUnknownKeys({"azimuth_steps", "branch", "integrator", "lock_tolerance", "normalization"});
  const std::string normalization =
      floquet.text("normalization", "automatic", {"automatic", "equation_28", "hermitian"});
  options.normalization = normalization == "equation_28" ? NormalizationRule::Equation28
                          : normalization == "hermitian" ? NormalizationRule::Hermitian
                                                         : NormalizationRule::Automatic;
  options.azimuth_steps = static_cast<int>(floquet.integer("azimuth_steps", options.azimuth_steps, 8, 65536));
  options.branch = floquet.text("branch", "dominant", {"dominant", "principal"}) == "principal"
                       ? BranchRule::Principal
                       : BranchRule::Dominant;
  options.lock_tolerance = floquet.number("lock_tolerance", options.lock_tolerance, 0.0, 1e-2, false, true);
  JsonReader integrator = floquet.object("integrator");
  integrator.rejectUnknownKeys({"method", "relative_tolerance", "absolute_tolerance", "max_steps"});
  IntegratorOptions& io = options.integrator;
  io.method = integrator.text("method", "adams", {"adams", "bdf"}) == "bdf"
                  ? IntegratorOptions::Method::Bdf
                  : IntegratorOptions::Method::Adams;
  io.relative_tolerance = integrator.number("relative_tolerance", io.relative_tolerance, 1e-15, 1e-2);
  io.absolute_tolerance = integrator.number("absolute_tolerance", io.absolute_tolerance, 1e-20, 1e-2, false, true);
  io.max_steps = integrator.integer("max_steps", io.max_steps, 10, 100000000);
  return options;
}

AnalyzeSpec parseAnalyzeSpec(const Json& json) {
  SpecIssues issues;
  AnalyzeSpec spec = readAnalyzeSpec(json, issues, {});
  // dU/dp asked for where no method will give it is bad input, as parameters without a method
  // are: the result would hold an empty d_eigenvector and no reason. Only the adjoint (Eqs. 25–27)
  // and finite differences give eigenvector derivatives; the chain rule's forward sensitivities
  // of Φ(T) give dλ/dp alone. (A sweep rejects eigenvectors altogether, an optimization reads no
  // sensitivity section: this is analyze's.)
  const auto& methods = spec.request.methods;
  const bool gives_du = std::find(methods.begin(), methods.end(), SensitivityMethod::Adjoint) != methods.end() ||
                        std::find(methods.begin(), methods.end(), SensitivityMethod::FiniteDifference) != methods.end();
  if (spec.request.eigenvector_derivatives && spec.request.parameters.empty())
    issues.add("/sensitivity/eigenvectors", "true",
               "false without \"sensitivity.parameters\" (dU/dp needs parameters to differentiate by; "
               "\"output\": {\"eigenvectors\": true} writes U(psi) alone)");
  else if (spec.request.eigenvector_derivatives && !gives_du && !methods.empty())
    issues.add("/sensitivity/eigenvectors", "true",
               "false with methods [\"chain_rule\"]: the chain rule gives no eigenvector derivatives (list "
               "\"adjoint\" or \"finite_difference\" for dU/dp; \"output\": {\"eigenvectors\": true} writes U(psi) alone)");
  issues.throwIfAny();
  return spec;
}

AnalyzeSpec readAnalyzeSpec(const Json& json, SpecIssues& issues, const std::vector<std::string>& more_keys) {
  if (!json.is_object()) {
    issues.add("", describeValue(json), "a JSON object (the spec)");
    issues.throwIfAny();
  }
  JsonReader root(json, "", issues);
  std::vector<std::string> keys = {"model", "floquet", "sensitivity", "output", "description", "trim"};
  keys.insert(keys.end(), more_keys.begin(), more_keys.end());
  root.rejectUnknownKeys(keys);
  root.text("description", "");  // free text, but text: a number there is a mistake
  AnalyzeSpec spec;

  JsonReader model = root.object("model", true);
  model.rejectUnknownKeys({"type", "parameters"});
  std::vector<std::string> types = periodicModelNames();
  types.push_back(kRotorModel);
  spec.model_type = model.text("type", "", types, true);
  const bool is_rotor = spec.model_type == kRotorModel;
  if (!spec.model_type.empty() && !is_rotor) spec.system = makePeriodicModel(spec.model_type);
  std::vector<std::string> known = spec.system ? spec.system->parameterNames() : std::vector<std::string>{};
  JsonReader parameters = model.object("parameters");
  if (is_rotor) {
    spec.rotor = readRotorSpec(parameters, root.object("trim"));
    known = trim::rotorParameterNames();
  } else if (root.has("trim")) {
    root.issue("trim", "no \"trim\" section: only the " + std::string(kRotorModel) + " model is trimmed");
  }
  if (spec.system) {
    parameters.rejectUnknownKeys(known);
    for (const auto& name : known) {
      if (!parameters.has(name)) continue;
      spec.system->setParameter(name, readParameterValue(parameters, name, false, name, spec.system->parameter(name)));
    }
  }

  spec.request.floquet = readFloquetOptions(root.object("floquet"));

  JsonReader sensitivity = root.object("sensitivity");
  sensitivity.rejectUnknownKeys({"parameters", "methods", "eigenvectors", "eigenvector_diagonal",
                                 "finite_difference"});
  if (sensitivity.has("parameters") && sensitivity.raw().at("parameters") == "all") {
    spec.request.parameters = known;
  } else if (sensitivity.has("parameters") && sensitivity.raw().at("parameters").is_string()) {
    // A string other than "all" ("ALL", a single name): the message names both accepted forms.
    sensitivity.issue("parameters", "an array of parameter names, or the string \"all\"");
  } else if (!known.empty()) {
    spec.request.parameters = sensitivity.textList("parameters", known);
  }
  const auto methods = sensitivity.has("methods") ? sensitivity.textList("methods", methodNames())
                                                  : std::vector<std::string>{"adjoint"};
  for (const auto& name : methods) {
    SensitivityMethod method;
    if (parseMethod(name, &method)) spec.request.methods.push_back(method);
  }
  if (sensitivity.has("methods") && sensitivity.raw().at("methods").is_array() &&
      sensitivity.raw().at("methods").empty() && !spec.request.parameters.empty())
    sensitivity.issue("methods", "at least one of \"adjoint\", \"chain_rule\", \"finite_difference\" for the "
                                 "parameters listed (or no \"parameters\")");
  spec.request.eigenvector_derivatives = sensitivity.boolean("eigenvectors", false);
  spec.request.eigenvector_diagonal =
      sensitivity.text("eigenvector_diagonal", "exact", {"exact", "paper_constant"}) == "paper_constant"
          ? EigenvectorDiagonal::PaperConstant
          : EigenvectorDiagonal::Exact;
  JsonReader fd = sensitivity.object("finite_difference");
  fd.rejectUnknownKeys({"scheme", "relative_step"});
  const std::string scheme = fd.text("scheme", "central", {"central", "forward", "richardson"});
  spec.request.finite_difference.scheme = scheme == "forward" ? FiniteDifferenceOptions::Scheme::Forward
                                          : scheme == "richardson"
                                              ? FiniteDifferenceOptions::Scheme::Richardson
                                              : FiniteDifferenceOptions::Scheme::Central;
  spec.request.finite_difference.relative_step = fd.number("relative_step", 0.0, 0.0, 0.1);

  JsonReader output = root.object("output");
  output.rejectUnknownKeys({"eigenvectors"});
  spec.include_eigenvectors = output.boolean("eigenvectors", spec.request.eigenvector_derivatives);
  return spec;
}

const char* defaultAnalyzeSpec() {
  return R"({
  "description": "Coupled rotor-body in hover (paper Table 1, Fig. 1): periodic in blade coordinates",
  "model": {"type": "rotor_body_hover",
            "parameters": {"lock_number": 5.0, "nu_beta": 1.1, "roll_inertia": 3.0, "pitch_inertia": 4.0}},
  "floquet": {"azimuth_steps": 128, "integrator": {"relative_tolerance": 1e-12, "absolute_tolerance": 1e-14}},
  "sensitivity": {"parameters": ["lock_number", "nu_beta", "roll_inertia", "pitch_inertia"],
                  "methods": ["adjoint", "chain_rule", "finite_difference"]}
})";
}

}  // namespace rotorsens::io
