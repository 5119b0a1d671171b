#include "rotorsens/io/sweep_spec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace rotorsens::io {
namespace {

// from + (to − from)·v/(count − 1) in binary: 0.1 to 0.5 in 5 gives 0.30000000000000004, which
// the study's CSVs print as 0.3, and `analyze` at 0.3 then differs from that point (by 7e-13). A
// value within round-off of a decimal of 12 significant digits at the axis' scale is that
// decimal, the number a user would type; any other (1/3) is left as computed. The round-off is
// that of the axis' ends, a few ulps of scale = max(|from|, |to|), not of the value: an axis
// across zero gave 2.8e-17 for 0 (−0.2 to 0.1 in 4) and 0.0020000000000000018 for 0.002 (−0.03
// to 0.05 in 6), which a tolerance relative to the value itself kept.
double decimalGridValue(double x, double scale) {
  if (!(scale > 0) || !std::isfinite(scale) || !std::isfinite(x)) return x;
  const int decimals = std::clamp(11 - static_cast<int>(std::floor(std::log10(scale))), 0, 330);
  char text[400];  // %.330f of a value up to scale (or %.0f of 1.8e308) fits
  std::snprintf(text, sizeof text, "%.*f", decimals, x);
  const double decimal = std::strtod(text, nullptr);
  if (!(std::abs(decimal - x) <= 4 * std::numeric_limits<double>::epsilon() * scale)) return x;
  return decimal == 0 ? 0.0 : decimal;  // not −0 from a round-off below zero
}

}  // namespace

SweepSpec parseSweepSpec(const Json& json) {
  SpecIssues issues;
  SweepSpec spec;
  spec.base = readAnalyzeSpec(json, issues, {"sweep"});
  JsonReader root(json, "", issues);
  const bool rotor = spec.base.rotor.has_value();
  std::vector<std::string> known;
  if (rotor) {
    spec.request.model = design::makeRotorDesignModel(spec.base.rotor->parameters, spec.base.rotor->trim);
    known = trim::rotorParameterNames();
  } else if (spec.base.system) {
    known = spec.base.system->parameterNames();
    spec.request.model = design::makePeriodicDesignModel(spec.base.system->clone());
    spec.request.period = spec.base.system->period();
  }

  JsonReader sweep = root.object("sweep", true);
  sweep.rejectUnknownKeys({"design", "parameters", "points", "samples", "seed", "threads"});
  const std::string design = sweep.text("design", "grid", {"grid", "points", "latin_hypercube"});
  spec.request.threads = static_cast<int>(sweep.integer("threads", 0, 0, 256));
  std::vector<study::SweepAxis> axes;
  const bool lhs = design == "latin_hypercube", listed = design == "points";
  if (!sweep.has("parameters") || !sweep.raw().at("parameters").is_array() || sweep.raw().at("parameters").empty()) {
    sweep.issue("parameters", listed ? "a non-empty array of parameter names"
                                     : lhs ? "a non-empty array of {name, from, to}"
                                           : "a non-empty array of {name, values} or {name, from, to, count}");
  } else {
    const Json& list = sweep.raw().at("parameters");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string path = sweep.path() + "/parameters/" + std::to_string(i);
      study::SweepAxis axis;
      if (list[i].is_string()) {
        axis.name = list[i].get<std::string>();
        if (std::find(known.begin(), known.end(), axis.name) == known.end()) {
          const std::string close = didYouMean(axis.name, known);
          issues.add(path, list[i].dump(), close.empty() ? "a parameter of the model" : "a parameter of the model (did you mean \"" + close + "\"?)");
          axis.name.clear();
        }
        if (!listed) issues.add(path, list[i].dump(), lhs ? "an object {name, from, to}" : "an object {name, values} or {name, from, to, count}");
      } else if (!list[i].is_object()) {
        issues.add(path, describeValue(list[i]), "an object with the parameter's name");
        continue;
      } else {
        JsonReader p(list[i], path, issues);
        p.rejectUnknownKeys(listed ? std::vector<std::string>{"name"}
                                   : lhs ? std::vector<std::string>{"name", "from", "to"}
                                         : std::vector<std::string>{"name", "values", "from", "to", "count"});
        axis.name = p.text("name", "", known, true);
        if (!listed && p.has("values")) {
          const Json& values = p.raw().at("values");
          if (!values.is_array() || values.empty()) p.issue("values", "a non-empty array of numbers");
          for (size_t v = 0; values.is_array() && v < values.size(); ++v) {
            const Json wrapped = {{std::to_string(v), values[v]}};
            JsonReader holder(wrapped, path + "/values", issues);
            const double x = holder.number(std::to_string(v), NAN, -INFINITY, INFINITY, true);
            if (!std::isfinite(x)) continue;
            if (!axis.name.empty()) checkParameterValue(holder, std::to_string(v), rotor, axis.name, x);
            axis.values.push_back(x);
          }
          if (p.has("from") || p.has("to") || p.has("count")) p.issue("values", "either values or from/to/count, not both");
        } else if (!listed) {
          axis.lower = p.number("from", 0, -INFINITY, INFINITY, true);
          axis.upper = p.number("to", 0, -INFINITY, INFINITY, true);
          if (!axis.name.empty() && p.has("from")) checkParameterValue(p, "from", rotor, axis.name, axis.lower);
          if (!axis.name.empty() && p.has("to")) checkParameterValue(p, "to", rotor, axis.name, axis.upper);
          if (lhs) {
            if (p.has("from") && p.has("to") && !(axis.upper > axis.lower)) p.issue("to", "a value > from (" + formatNumber(axis.lower) + ")");
            // A Latin hypercube draws every axis continuously: a blade count would be fractional.
            if (!axis.name.empty() && parameterRange(rotor, axis.name).integer)
              p.issue("name", "a continuous parameter (" + axis.name +
                                  " is a whole number: sweep it in a grid or with values, e.g. \"values\": [2, 3, 4, 5])");
          } else {
            const long count = p.integer("count", 0, 1, kMaxSweepPoints);
            if (!p.has("count")) p.issue("count", "the number of values from `from` to `to` (or give values)");
            if (count == 1 && axis.upper != axis.lower) p.issue("count", "at least 2 when from != to");
            const double scale = std::max(std::abs(axis.lower), std::abs(axis.upper));
            for (long v = 0; v < count; ++v)
              axis.values.push_back(count == 1 ? axis.lower
                                               : decimalGridValue(axis.lower + (axis.upper - axis.lower) * v / (count - 1), scale));
            // A whole-number parameter (the blade count) checked at from and to only ran the
            // values between them as fractions of a blade (from 2 to 5 with count 3: 3.5 blades).
            if (!axis.name.empty() && parameterRange(rotor, axis.name).integer)
              for (double x : axis.values)
                if (x != std::round(x)) {
                  p.issue("count", "a count that makes every value of " + axis.name + " a whole number (" +
                                       formatNumber(x) + " is not; from " + formatNumber(axis.lower) + " to " +
                                       formatNumber(axis.upper) + " in whole steps: count " +
                                       std::to_string(static_cast<long>(std::abs(axis.upper - axis.lower)) + 1) + ")");
                  break;
                }
          }
        }
      }
      for (const auto& other : axes)
        if (!axis.name.empty() && other.name == axis.name) issues.add(path + "/name", "\"" + axis.name + "\"", "a parameter not already swept");
      axes.push_back(axis);
    }
  }

  if (listed) {
    if (!sweep.has("points") || !sweep.raw().at("points").is_array() || sweep.raw().at("points").empty())
      sweep.issue("points", "a non-empty array of {parameter: value, ...} objects");
    else {
      const Json& list = sweep.raw().at("points");
      if (list.size() > static_cast<size_t>(kMaxSweepPoints))
        sweep.issue("points", "at most " + std::to_string(kMaxSweepPoints) + " points (this list has " +
                                  std::to_string(list.size()) + ")");
      std::vector<Vector> points;
      std::vector<std::string> names;
      for (const auto& a : axes) names.push_back(a.name);
      for (size_t i = 0; i < list.size() && i < static_cast<size_t>(kMaxSweepPoints); ++i) {
        JsonReader point(list[i], sweep.path() + "/points/" + std::to_string(i), issues);
        if (!list[i].is_object()) {
          issues.add(point.path(), describeValue(list[i]), "an object {parameter: value, ...}");
          continue;
        }
        point.rejectUnknownKeys(names);
        Vector values(axes.size());
        for (size_t a = 0; a < axes.size(); ++a) {
          values(a) = point.number(axes[a].name, NAN, -INFINITY, INFINITY, true);
          if (std::isfinite(values(a)) && !axes[a].name.empty()) checkParameterValue(point, axes[a].name, rotor, axes[a].name, values(a));
        }
        points.push_back(values);
      }
      spec.request.plan = study::listPlan(axes, points);
    }
    if (sweep.has("samples") || sweep.has("seed")) sweep.issue("samples", "no samples/seed: they belong to design \"latin_hypercube\"");
  } else if (lhs) {
    const long samples = sweep.integer("samples", 0, 2, kMaxSweepPoints);
    if (!sweep.has("samples")) sweep.issue("samples", "the number of Latin-hypercube points (>= 2)");
    const long seed = sweep.integer("seed", 1, 0, std::numeric_limits<long>::max());
    if (sweep.has("points")) sweep.issue("points", "no points: they belong to design \"points\"");
    if (samples >= 2) spec.request.plan = study::latinHypercubePlan(axes, static_cast<int>(samples), static_cast<std::uint64_t>(seed));
  } else {
    if (sweep.has("points")) sweep.issue("points", "no points: they belong to design \"points\"");
    if (sweep.has("samples") || sweep.has("seed")) sweep.issue("samples", "no samples/seed: they belong to design \"latin_hypercube\"");
    double count = 1;
    for (const auto& a : axes) count *= static_cast<double>(a.values.size());
    if (count > kMaxSweepPoints)
      sweep.issue("parameters", "at most " + std::to_string(kMaxSweepPoints) + " grid points (this grid has " +
                                    std::to_string(static_cast<long long>(count)) + ")");
    else
      spec.request.plan = study::gridPlan(axes);
  }

  // Every point will be trimmed: one whose span layout is invalid is bad input, found before any
  // point runs (not a failed point after the earlier ones have).
  if (rotor) {
    const auto& plan = spec.request.plan;
    bool varies_span = false;
    for (const auto& a : plan.axes) varies_span = varies_span || entersSpanLayout(a.name);
    int invalid = 0;
    std::string first;
    for (size_t i = 0; varies_span && i < plan.points.size(); ++i) {
      trim::RotorParameters p = spec.base.rotor->parameters;
      std::string where;
      for (size_t a = 0; a < plan.axes.size(); ++a) {
        if (plan.axes[a].name.empty() || !std::isfinite(plan.points[i](a))) continue;
        trim::setRotorParameter(p, plan.axes[a].name, plan.points[i](a));
        if (entersSpanLayout(plan.axes[a].name))
          where += (where.empty() ? "" : ", ") + plan.axes[a].name + " = " + formatNumber(plan.points[i](a));
      }
      const std::string conflict = spanLayoutConflict(p);
      if (conflict.empty()) continue;
      if (invalid++ == 0) first = "point " + std::to_string(i) + " (" + where + "): " + conflict;
    }
    if (invalid > 0)
      issues.add(sweep.path() + "/parameters", std::to_string(invalid) + " point(s) with an invalid span layout",
                 "values inside the valid span layout at every point; the first: " + first);
  }

  // The tracking predicts each mode from its derivatives along the axes: they are always computed.
  spec.request.analysis = spec.base.request;
  auto& parameters = spec.request.analysis.parameters;
  for (const auto& a : axes)
    if (!a.name.empty() && std::find(parameters.begin(), parameters.end(), a.name) == parameters.end())
      parameters.push_back(a.name);
  // A sweep always differentiates along its axes, so an explicit empty method list is the same
  // mistake `analyze` rejects for listed parameters (the default, no "methods", is the adjoint).
  const Json* sensitivity = json.contains("sensitivity") ? &json.at("sensitivity") : nullptr;
  if (sensitivity && sensitivity->is_object() && sensitivity->contains("methods") &&
      sensitivity->at("methods").is_array() && sensitivity->at("methods").empty() &&
      spec.base.request.parameters.empty())  // with parameters listed, readAnalyzeSpec has said so
    issues.add("/sensitivity/methods", "[]",
               "at least one of \"adjoint\", \"chain_rule\", \"finite_difference\": a sweep differentiates "
               "along its swept parameters for the mode tracking (or no \"methods\": the adjoint)");
  // A study's files hold no eigenvectors (each mode's unit `shape` only): eigenvector output or
  // derivatives asked for here were computed at every point and thrown away, with exit 0.
  const Json* output = json.contains("output") ? &json.at("output") : nullptr;
  const char* no_eigenvectors = "false or absent: a sweep writes no eigenvectors (its points have each mode's unit "
                                "`shape`); run `rotorsens analyze` at a point for U(ψ) and dU/dp";
  if (spec.base.request.eigenvector_derivatives) issues.add("/sensitivity/eigenvectors", "true", no_eigenvectors);
  if (output && output->is_object() && output->contains("eigenvectors") && output->at("eigenvectors") == true)
    issues.add("/output/eigenvectors", "true", no_eigenvectors);
  if (spec.request.analysis.methods.empty()) spec.request.analysis.methods = {SensitivityMethod::Adjoint};
  issues.throwIfAny();
  return spec;
}

}  // namespace rotorsens::io
