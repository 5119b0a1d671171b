#include "rotorsens/io/result_json.hpp"

#include <cmath>

#include "rotorsens/damping_ratio.hpp"
#include "rotorsens/io/csv.hpp"
#include "rotorsens/io/spec.hpp"
#include "rotorsens/periodic_interpolant.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::io {
namespace {

Json finiteOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

Json vectorJson(const ComplexVector& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(complexJson(v(i)));
  return out;
}

// The per-mode numbers the JSON and the CSV both give (one expression each, so they agree).
double frequencyPerRev(const FloquetAnalysis& floquet, int k) {
  return floquet.modes[k].exponent.imag() * floquet.period / kTwoPi;
}
double decayRate(const FloquetAnalysis& floquet, int k) { return -floquet.modes[k].exponent.real(); }

}  // namespace

Json rotorModelJson(const trim::RotorParameters& parameters) {
  Json values = Json::object();
  for (const auto& name : trim::rotorParameterNames()) values[name] = trim::rotorParameter(parameters, name);
  return {{"type", kRotorModel},
          {"parameters", values},
          {"hinge_sequence",
           parameters.hinge_sequence == models::HingeSequence::kFlapLagPitch ? "flap_lag_pitch" : "flap_pitch_lag"},
          {"states", trim::TrimmedBladeSystem::bladeStateNames()}};
}

Json modelJson(const std::string& model_type, const PeriodicSystem& system) {
  if (const auto* rotor = dynamic_cast<const trim::TrimmedBladeSystem*>(&system))
    return rotorModelJson(rotor->rotorParameters());
  Json parameters = Json::object();
  for (const auto& name : system.parameterNames()) parameters[name] = system.parameter(name);
  return {{"type", model_type}, {"parameters", parameters}, {"states", system.stateNames()}};
}

Json trimRunJson(const std::string& command, const trim::RotorParameters& parameters, const trim::TrimResult& trim,
                 const trim::TrimOptions& options) {
  Json out;
  out["rotorsens"] = programJson(command);
  out["model"] = rotorModelJson(parameters);
  out["trim"] = trimResultJson(trim, options);
  // The model's caveats, which analyze writes in floquet.notes: a trim alone was given without
  // them (μ = 0.9 trimmed to a 45.7° collective with no word).
  out["notes"] = trim::rotorModelNotes(parameters);
  return out;
}

Json failedAnalysisJson(const std::string& model_type, const PeriodicSystem& system, const std::string& error) {
  Json out;
  out["rotorsens"] = programJson("analyze");
  out["model"] = modelJson(model_type, system);
  out["floquet"] = {{"ok", false}, {"error", error}};
  return out;
}

Json trimResultJson(const trim::TrimResult& trim, const trim::TrimOptions& options) {
  Json history = Json::array();
  for (const auto& it : trim.history)
    history.push_back({{"iteration", it.iteration}, {"residual_norm", finiteOrNull(it.residual_norm)},
                       {"step_norm", finiteOrNull(it.step_norm)}, {"step_fraction", it.step_fraction}});
  Json out = {{"converged", trim.converged},
              {"reason", trim.reason},
              {"tolerance", options.tolerance},
              {"iterations", trim.history.empty() ? 0 : trim.history.back().iteration},
              {"history", history},
              {"rhs_evaluations", trim.rhs_evaluations},
              {"continuation_trims", trim.continuation_trims},
              {"residual_norm", finiteOrNull(trim.residual.lpNorm<Eigen::Infinity>())}};
  if (!trim.start.empty()) out["start"] = trim.start;
  out["controls"] = {{"collective", finiteOrNull(trim.unknowns(0))},
                     {"cosine_cyclic", finiteOrNull(trim.unknowns(1))},
                     {"sine_cyclic", finiteOrNull(trim.unknowns(2))},
                     {"unit", "rad"}};
  out["inflow_ratio"] = finiteOrNull(trim.inflow_ratio);
  out["rotor_loads"] = {{"thrust_coefficient", finiteOrNull(trim.rotor_loads(0))},
                        {"roll_moment_coefficient", finiteOrNull(trim.rotor_loads(1))},
                        {"pitch_moment_coefficient", finiteOrNull(trim.rotor_loads(2))}};
  if (!trim.response.empty()) {
    const PeriodicInterpolant response(trim.response, kTwoPi);
    const char* names[trim::kStates] = {"beta_dot", "beta", "zeta_dot", "zeta", "theta_e_dot", "theta_e"};
    Json harmonics = Json::object();
    const int shown = std::min<int>(4, static_cast<int>(response.cosines().size()));
    for (int r = 0; r < trim::kStates; ++r) {
      Json cosines = Json::array(), sines = Json::array();
      for (int m = 0; m < shown; ++m) {
        cosines.push_back(finiteOrNull(response.cosines()[m](r)));
        sines.push_back(finiteOrNull(response.sines()[m](r)));
      }
      harmonics[names[r]] = {{"mean", finiteOrNull(response.mean()(r))}, {"cos", cosines}, {"sin", sines}};
    }
    out["response_harmonics"] = harmonics;
  }
  return out;
}

Json programJson(const std::string& command) { return {{"version", ROTORSENS_VERSION}, {"command", command}}; }

Json complexJson(Complex z) { return Json::array({finiteOrNull(z.real()), finiteOrNull(z.imag())}); }

Json analysisResultJson(const std::string& model_type, const PeriodicSystem& system,
                        const AnalysisReport& report, const AnalysisRequest& request,
                        bool include_eigenvectors) {
  const FloquetAnalysis& floquet = report.floquet;
  Json out;
  out["rotorsens"] = programJson("analyze");
  out["model"] = modelJson(model_type, system);

  const auto& d = floquet.diagnostics;
  Json locked = Json::array();
  for (const auto& pair : floquet.locked_pairs)
    locked.push_back({{"modes", {pair.first, pair.second}}, {"harmonic", pair.harmonic},
                      {"distance", pair.distance}});
  out["floquet"] = {
      {"period", floquet.period},
      {"azimuth_steps", floquet.azimuths.size()},
      {"branch", request.floquet.branch == BranchRule::Dominant ? "dominant" : "principal"},
      {"locked_pairs", locked},
      {"notes", floquet.notes},
      {"diagnostics",
       {{"periodicity_residual", finiteOrNull(d.periodicity_residual)},
        {"normalization_quadrature_error", finiteOrNull(d.normalization_quadrature)},
        {"max_condition_number", finiteOrNull(d.max_condition_number)},
        {"max_periodic_condition_number", finiteOrNull(d.max_periodic_condition_number)},
        {"max_eigenvector_range", finiteOrNull(d.max_eigenvector_range)},
        {"modal_matrix_condition", finiteOrNull(d.modal_matrix_condition)},
        {"rhs_evaluations", d.rhs_evaluations},
        {"steps", d.steps},
        {"segments", d.segments},
        {"wall_seconds", d.wall_seconds}}}};

  Json methods = Json::object();
  for (const auto& outcome : report.methods) {
    Json m = {{"ok", outcome.ok}};
    if (!outcome.ok) {
      m["error"] = outcome.error;
    } else {
      m["wall_seconds"] = outcome.exponents.wall_seconds;
      m["rhs_evaluations"] = outcome.exponents.rhs_evaluations;
      if (outcome.method == SensitivityMethod::Adjoint) {
        m["quadrature_error"] = finiteOrNull(outcome.exponents.quadrature_error);
        m["quadrature_nodes"] = outcome.exponents.quadrature_nodes;
        m["quadrature_panels"] = outcome.exponents.quadrature_panels;
        if (outcome.has_eigenvectors)
          m["eigenvectors"] = {{"quadrature_error", finiteOrNull(outcome.eigenvectors.quadrature_error)},
                               {"quadrature_nodes", outcome.eigenvectors.quadrature_nodes},
                               {"quadrature_panels", outcome.eigenvectors.quadrature_panels},
                               {"rhs_evaluations", outcome.eigenvectors.rhs_evaluations},
                               {"wall_seconds", outcome.eigenvectors.wall_seconds}};
      }
      if (outcome.method == SensitivityMethod::FiniteDifference && std::isfinite(outcome.exponents.truncation_error))
        m["truncation_error"] = outcome.exponents.truncation_error;
      m["notes"] = outcome.exponents.notes;
    }
    methods[methodName(outcome.method)] = m;
  }
  out["sensitivity"] = {{"parameters", request.parameters}, {"methods", methods}};

  Json modes = Json::array();
  for (size_t k = 0; k < floquet.modes.size(); ++k) {
    const FloquetMode& mode = floquet.modes[k];
    Json m;
    m["index"] = k;
    m["label"] = mode.label;
    m["exponent"] = complexJson(mode.exponent);
    m["multiplier"] = complexJson(mode.multiplier);
    m["principal_exponent"] = complexJson(mode.principal_exponent);
    m["branch_shift"] = mode.branch_shift;
    m["frequency_per_rev"] = finiteOrNull(frequencyPerRev(floquet, static_cast<int>(k)));
    m["decay_rate"] = finiteOrNull(decayRate(floquet, static_cast<int>(k)));
    // null for a root that is zero to the integration's accuracy (its sign is round-off)
    m["damping_ratio"] = finiteOrNull(dampingRatio(floquet, static_cast<int>(k)));
    m["condition_number"] = finiteOrNull(mode.condition_number);
    m["periodic_condition_number"] = finiteOrNull(mode.periodic_condition_number);
    m["eigenvector_range"] = finiteOrNull(mode.eigenvector_range);
    m["real_multiplier"] = mode.real_multiplier;
    if (!floquet.U.empty()) {
      m["normalization"] = mode.normalization.kind == EigenvectorNormalization::Kind::Transpose
                               ? "equation_28"
                               : "hermitian";
      if (mode.normalization.kind == EigenvectorNormalization::Kind::Hermitian)
        m["phase_reference"] = {{"state", system.stateNames()[mode.normalization.phase_state]},
                                {"harmonic", mode.normalization.phase_harmonic}};
    }
    Json derivative = Json::object();
    for (const auto& outcome : report.methods) {
      if (!outcome.ok) continue;
      Json per = Json::object();
      for (size_t i = 0; i < outcome.exponents.parameters.size(); ++i)
        per[outcome.exponents.parameters[i]] = complexJson(outcome.exponents.d_exponent(k, i));
      derivative[methodName(outcome.method)] = per;
    }
    m["d_exponent"] = derivative;
    if (include_eigenvectors && !floquet.U.empty()) {
      Json u = Json::array();
      for (const auto& U : floquet.U) u.push_back(vectorJson(U.col(k)));
      m["eigenvector"] = u;
    }
    // dU/dp only where it was asked for (sensitivity.eigenvectors; the spec then lists a method
    // that gives it, adjoint or finite_difference): never an empty object without a reason.
    if (include_eigenvectors && !floquet.U.empty() && request.eigenvector_derivatives) {
      Json du = Json::object();
      for (const auto& outcome : report.methods) {
        if (!outcome.ok || !outcome.has_eigenvectors) continue;
        Json per = Json::object();
        if (!outcome.eigenvectors.available[k]) {
          per["unavailable"] = outcome.eigenvectors.unavailable_reason[k];
        } else {
          for (size_t i = 0; i < outcome.eigenvectors.parameters.size(); ++i) {
            Json series = Json::array();
            for (const auto& dU : outcome.eigenvectors.dU[i]) series.push_back(vectorJson(dU.col(k)));
            per[outcome.eigenvectors.parameters[i]] = series;
          }
        }
        du[methodName(outcome.method)] = per;
      }
      m["d_eigenvector"] = du;
    }
    modes.push_back(m);
  }
  out["modes"] = modes;
  if (include_eigenvectors) out["azimuths"] = floquet.azimuths;
  return out;
}

std::string modesCsv(const AnalysisReport& report, const AnalysisRequest& request) {
  const FloquetAnalysis& floquet = report.floquet;
  constexpr int kDigits = 17;  // the double itself: the CSV's numbers are the JSON's
  auto number = [](double x) { return "," + csvNumber(x, kDigits); };
  std::string out =
      "index,label,exponent_re,exponent_im,multiplier_re,multiplier_im,decay_rate,frequency_per_rev,damping_ratio";
  for (const auto& outcome : report.methods)
    for (const auto& p : request.parameters)
      out += std::string(",d_") + methodName(outcome.method) + "_" + p + "_re,d_" + methodName(outcome.method) + "_" +
             p + "_im";
  out += "\n";
  for (size_t k = 0; k < floquet.modes.size(); ++k) {
    const FloquetMode& mode = floquet.modes[k];
    const int index = static_cast<int>(k);
    std::string row = std::to_string(k) + "," + csvText(mode.label) + number(mode.exponent.real()) +
                      number(mode.exponent.imag()) + number(mode.multiplier.real()) + number(mode.multiplier.imag()) +
                      number(decayRate(floquet, index)) + number(frequencyPerRev(floquet, index)) +
                      number(dampingRatio(floquet, index));
    for (const auto& outcome : report.methods)
      for (size_t i = 0; i < request.parameters.size(); ++i) {
        // A failed method keeps its columns, empty (its error is in the JSON).
        const bool has = outcome.ok && i < outcome.exponents.parameters.size();
        const Complex d = has ? outcome.exponents.d_exponent(index, static_cast<Eigen::Index>(i)) : Complex(NAN, NAN);
        row += number(d.real()) + number(d.imag());
      }
    out += row + "\n";
  }
  return out;
}

std::string modesCsvPath(const std::string& result_path) {
  const std::string suffix = ".json";
  const bool json = result_path.size() > suffix.size() &&
                    result_path.compare(result_path.size() - suffix.size(), suffix.size(), suffix) == 0;
  return (json ? result_path.substr(0, result_path.size() - suffix.size()) : result_path) + ".modes.csv";
}

}  // namespace rotorsens::io
