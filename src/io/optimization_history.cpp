#include "rotorsens/io/optimization_history.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

namespace rotorsens::io {
namespace {

Json finiteOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }
double numberOrNaN(const Json& j) { return j.is_number() ? j.get<double>() : NAN; }

Json vectorJson(const Vector& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(finiteOrNull(v(i)));
  return out;
}

Vector vectorFrom(const Json& j) {
  Vector v(j.size());
  for (size_t i = 0; i < j.size(); ++i) v(i) = numberOrNaN(j[i]);
  return v;
}

}  // namespace

Json designJson(const design::DesignProblem& problem, const Vector& x) {
  Json out = Json::object();
  for (size_t i = 0; i < problem.variables.size(); ++i) out[problem.variables[i].name] = x(i);
  return out;
}

Json historyLineJson(const design::DesignProblem& problem, const design::HistoryEntry& h) {
  Json line = {{"evaluation", h.evaluation}, {"design", designJson(problem, h.x)}, {"ok", h.ok},
               {"objective", finiteOrNull(h.objective)}, {"constraints", vectorJson(h.constraints)},
               {"gradient_norm", h.has_gradients ? Json(h.gradient_norm) : Json(nullptr)}, {"feasible", h.feasible}, {"wall_seconds", h.wall_seconds}};
  if (!h.ok) line["failure"] = h.failure;
  Json measures = Json::array();
  for (size_t c = 0; c < h.measures.size(); ++c) {
    Json condition = {{"measure", finiteOrNull(h.measures[c])},
                      {"gradient", c < h.measure_gradients.size() ? vectorJson(h.measure_gradients[c]) : Json::array()}};
    Json exponents = Json::array();
    if (c < h.exponents.size())
      for (Eigen::Index k = 0; k < h.exponents[c].size(); ++k)
        exponents.push_back({finiteOrNull(h.exponents[c](k).real()), finiteOrNull(h.exponents[c](k).imag())});
    condition["exponents"] = exponents;
    condition["labels"] = c < h.labels.size() ? Json(h.labels[c]) : Json::array();
    measures.push_back(condition);
  }
  Json jacobian = Json::array();
  for (Eigen::Index i = 0; i < h.constraint_gradients.rows(); ++i) jacobian.push_back(vectorJson(h.constraint_gradients.row(i).transpose()));
  line["conditions"] = measures;
  Json carried = Json::array();
  for (const auto& state : h.carried) {
    Json mode = Json::array();
    for (Eigen::Index i = 0; i < state.mode_vector.size(); ++i)
      mode.push_back({finiteOrNull(state.mode_vector(i).real()), finiteOrNull(state.mode_vector(i).imag())});
    Json frequencies = Json::object(), designs = Json::object(), gradients = Json::object();
    for (const auto& [label, tracked] : state.frequencies) {
      frequencies[label] = tracked.value;
      if (tracked.design.size() > 0) designs[label] = vectorJson(tracked.design);
      if (tracked.design.size() > 0) gradients[label] = vectorJson(tracked.gradient);
    }
    carried.push_back({{"trim_unknowns", vectorJson(state.trim_unknowns)}, {"mode_vector", mode},
                       {"frequencies", frequencies}, {"frequency_designs", designs},
                       {"frequency_gradients", gradients}});
  }
  line["carried"] = carried;
  line["constraint_names"] = h.constraint_names;
  line["constraint_gradients"] = jacobian;
  return line;
}

design::PointEvaluation historyLineEvaluation(const design::DesignProblem& problem, const Json& line) {
  design::PointEvaluation e;
  const Json& design = line.at("design");
  e.x.resize(problem.variables.size());
  for (size_t i = 0; i < problem.variables.size(); ++i) {
    if (!design.contains(problem.variables[i].name))
      throw std::runtime_error("evaluation " + line.at("evaluation").dump() + " has no design variable \"" +
                               problem.variables[i].name + "\"");
    e.x(i) = design.at(problem.variables[i].name).get<double>();
  }
  if (design.size() != problem.variables.size())
    throw std::runtime_error("evaluation " + line.at("evaluation").dump() + " has other design variables than the spec");
  e.ok = line.at("ok").get<bool>();
  if (line.contains("failure")) e.failure = line.at("failure").get<std::string>();
  e.objective = numberOrNaN(line.at("objective"));
  e.values_complete = e.ok || std::isfinite(e.objective);
  e.constraints = vectorFrom(line.at("constraints"));
  e.wall_seconds = line.at("wall_seconds").get<double>();
  e.constraint_names = line.at("constraint_names").get<std::vector<std::string>>();
  const Json& jacobian = line.at("constraint_gradients");
  e.constraint_gradients.resize(jacobian.size(), problem.variables.size());
  for (size_t i = 0; i < jacobian.size(); ++i) e.constraint_gradients.row(i) = vectorFrom(jacobian[i]).transpose();
  for (const auto& state : line.at("carried")) {
    design::CarriedState carried;
    carried.trim_unknowns = vectorFrom(state.at("trim_unknowns"));
    const Json& mode = state.at("mode_vector");
    carried.mode_vector.resize(mode.size());
    for (size_t i = 0; i < mode.size(); ++i) carried.mode_vector(i) = {numberOrNaN(mode[i][0]), numberOrNaN(mode[i][1])};
    for (const auto& [label, value] : state.at("frequencies").get<std::map<std::string, double>>())
      carried.frequencies[label].value = value;
    // Absent in a history written before they were recorded: the continuity rule then applies
    // across any step, as it did.
    if (state.contains("frequency_designs"))
      for (const auto& [label, x] : state.at("frequency_designs").items())
        if (carried.frequencies.count(label)) carried.frequencies[label].design = vectorFrom(x);
    if (state.contains("frequency_gradients"))
      for (const auto& [label, g] : state.at("frequency_gradients").items())
        if (carried.frequencies.count(label)) carried.frequencies[label].gradient = vectorFrom(g);
    e.carried.push_back(std::move(carried));
  }
  for (const auto& c : line.at("conditions")) {
    design::ConditionResult condition;
    condition.measure = numberOrNaN(c.at("measure"));
    condition.measure_gradient = vectorFrom(c.at("gradient"));
    if (c.contains("exponents")) {  // absent in a history written before they were recorded
      const Json& exponents = c.at("exponents");
      condition.exponents.resize(exponents.size());
      for (size_t k = 0; k < exponents.size(); ++k)
        condition.exponents(k) = {numberOrNaN(exponents[k][0]), numberOrNaN(exponents[k][1])};
    }
    if (c.contains("labels")) condition.labels = c.at("labels").get<std::vector<std::string>>();
    e.conditions.push_back(std::move(condition));
  }
  return e;
}

std::vector<Json> readHistoryLines(const std::string& path, int* dropped) {
  std::vector<Json> lines;
  int bad = 0;
  std::ifstream in(path);
  std::string text;
  while (std::getline(in, text)) {
    if (text.empty()) continue;
    if (bad > 0) {
      ++bad;
      continue;
    }
    try {
      lines.push_back(Json::parse(text));
    } catch (const Json::exception&) {
      ++bad;  // everything after an unreadable line is dropped: the replay needs an unbroken record
    }
  }
  if (dropped) *dropped = bad;
  return lines;
}

}  // namespace rotorsens::io
