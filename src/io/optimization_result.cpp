#include "rotorsens/io/optimization_result.hpp"

#include <algorithm>
#include <cmath>

#include "rotorsens/io/optimization_history.hpp"
#include "rotorsens/io/result_json.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::io {

Json designConditionsJson(OptimizeSpec& spec, const Vector& x) {
  auto& problem = spec.problem;
  Json conditions = Json::array();
  std::vector<std::string> names;
  for (const auto& v : problem.variables) names.push_back(v.name);
  for (size_t c = 0; c < std::max<size_t>(1, problem.conditions.size()); ++c) {
    std::vector<std::pair<std::string, double>> values;
    std::string name = "nominal";
    if (c < problem.conditions.size()) values = problem.conditions[c].values, name = problem.conditions[c].name;
    for (size_t i = 0; i < names.size(); ++i) values.emplace_back(names[i], x(i));
    std::string failure;
    auto system = problem.model->build(values, static_cast<int>(c), &failure);
    if (!system) {
      conditions.push_back({{"name", name}, {"failure", failure}});
      continue;
    }
    AnalysisRequest request = spec.base.request;
    request.floquet = problem.floquet;
    request.parameters = names;
    request.methods = {problem.gradient};
    const auto report = runAnalysis(*system, request);
    Json entry = {{"name", name}, {"analysis", analysisResultJson(spec.base.model_type, *system, report, request, false)}};
    if (auto* trimmed = dynamic_cast<trim::TrimmedBladeSystem*>(system.get()))
      entry["trim"] = trimResultJson(trimmed->trim(), spec.base.rotor->trim);
    conditions.push_back(entry);
  }
  return conditions;
}

Json optimizationResultJson(OptimizeSpec& spec, const design::OptimizationResult& result,
                            const design::OptimalityCheck& optimality, const std::optional<ResumedRun>& resumed) {
  Json out;
  out["rotorsens"] = programJson("optimize");
  out["optimizer"] = {{"algorithm", design::algorithmName(spec.optimizer.algorithm)},
                      {"gradient", methodName(spec.problem.gradient)},
                      {"success", result.success}, {"feasible", result.feasible}, {"status", result.status},
                      {"message", result.message},
                      {"evaluations", result.evaluations}, {"reused_evaluations", result.reused_evaluations},
                      {"iterations", result.iterations},
                      {"trims", result.trims}, {"floquet_analyses", result.floquet_analyses},
                      {"wall_seconds", result.wall_seconds}};
  if (resumed)
    out["optimizer"]["resumed"] = {{"replayed_evaluations", resumed->replayed_evaluations},
                                   {"left_the_record_early", resumed->left_the_record_early}};
  if (!result.history.empty()) {
    const auto& initial = result.history.front();
    out["initial"] = {{"design", designJson(spec.problem, initial.x)},
                      {"objective", std::isfinite(initial.objective) ? Json(initial.objective) : Json(nullptr)}};
  }
  if (result.x.size() > 0) {
    out["optimum"] = {{"design", designJson(spec.problem, result.x)}, {"objective", result.objective},
                      {"feasible", result.feasible}};
    out["conditions"] = designConditionsJson(spec, result.x);
  }
  Json check = Json::object();
  if (optimality.available) {
    Json active = Json::array();
    for (const auto& a : optimality.active)
      active.push_back({{"name", a.name}, {"value", a.value}, {"multiplier", a.multiplier}});
    check["first_order_optimal"] = optimality.first_order_optimal;
    check["stationarity"] = optimality.stationarity;
    check["constraint_violation"] = optimality.constraint_violation;
    check["active"] = active;
  } else {
    check["unavailable"] = optimality.reason;
  }
  out["optimality"] = check;
  return out;
}

}  // namespace rotorsens::io
