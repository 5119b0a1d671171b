#include "rotorsens/io/sweep_json.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "rotorsens/io/csv.hpp"
#include "rotorsens/io/result_json.hpp"

namespace rotorsens::io {
namespace {

using study::SweepPointResult;
using study::SweepRequest;

Json finiteOrNull(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

double numberOrNaN(const Json& j) { return j.is_number() ? j.get<double>() : NAN; }

Complex complexFrom(const Json& j) {
  if (!j.is_array() || j.size() != 2) throw std::runtime_error("a complex number must be [re, im]");
  return {numberOrNaN(j[0]), numberOrNaN(j[1])};
}

double frequencyPerRev(Complex lambda, double period) { return lambda.imag() * period / kTwoPi; }

}  // namespace

Json sweepPointJson(const SweepPointResult& point, const SweepRequest& request) {
  const auto& plan = request.plan;
  Json values = Json::object();
  for (size_t a = 0; a < plan.axes.size(); ++a) values[plan.axes[a].name] = point.values(a);
  Json out = {{"point", point.index}, {"values", values}, {"ok", point.ok}};
  if (!point.ok) out["failure"] = point.failure;
  if (point.trim)
    out["trim"] = {{"converged", point.trim->converged}, {"reason", point.trim->reason},
                   {"iterations", point.trim->iterations}, {"collective", point.trim->collective},
                   {"cosine_cyclic", point.trim->cosine_cyclic}, {"sine_cyclic", point.trim->sine_cyclic},
                   {"inflow_ratio", point.trim->inflow_ratio}};
  if (!point.ok) return out;
  out["max_condition_number"] = finiteOrNull(point.max_condition_number);
  out["rhs_evaluations"] = point.rhs_evaluations;
  out["floquet_notes"] = point.floquet_notes;
  Json methods = Json::object();
  for (const auto& m : point.methods) {
    methods[methodName(m.method)] = {{"ok", m.ok}};
    if (!m.ok) methods[methodName(m.method)]["error"] = m.error;
    else methods[methodName(m.method)]["notes"] = m.notes;  // as analyze's: why a derivative is null
  }
  out["methods"] = methods;
  Json modes = Json::array();
  const auto& parameters = request.analysis.parameters;
  for (size_t k = 0; k < point.modes.size(); ++k) {
    const auto& mode = point.modes[k];
    Json d = Json::object();
    for (const auto& m : point.methods) {
      if (!m.ok) continue;
      Json per = Json::object();
      for (size_t i = 0; i < parameters.size(); ++i) per[parameters[i]] = complexJson(m.d_exponent(k, i));
      d[methodName(m.method)] = per;
    }
    Json shape = Json::array();
    for (Eigen::Index i = 0; i < mode.shape.size(); ++i) shape.push_back(complexJson(mode.shape(i)));
    modes.push_back({{"index", k}, {"label", mode.label}, {"exponent", complexJson(mode.exponent)},
                     {"multiplier", complexJson(mode.multiplier)},
                     {"frequency_per_rev", finiteOrNull(frequencyPerRev(mode.exponent, request.period))},
                     {"decay_rate", finiteOrNull(-mode.exponent.real())},
                     {"damping_ratio", finiteOrNull(mode.damping_ratio)},
                     {"real_multiplier", mode.real_multiplier}, {"locked", mode.locked},
                     {"defective", mode.defective},
                     {"periodic_condition_number", finiteOrNull(mode.periodic_condition_number)},
                     {"eigenvector_range", finiteOrNull(mode.eigenvector_range)},
                     {"dominant_harmonic_fraction", finiteOrNull(mode.dominant_harmonic_fraction)},
                     {"d_exponent", d}, {"shape", shape}});
  }
  out["modes"] = modes;
  return out;
}

SweepPointResult sweepPointFromJson(const Json& line, const SweepRequest& request) {
  const auto& plan = request.plan;
  SweepPointResult point;
  point.index = line.at("point").get<int>();
  if (point.index < 0 || point.index >= static_cast<int>(plan.points.size()))
    throw std::runtime_error("point " + std::to_string(point.index) + " is not in this study (it has " +
                             std::to_string(plan.points.size()) + " points)");
  point.values = plan.points[point.index];
  const Json& values = line.at("values");
  for (size_t a = 0; a < plan.axes.size(); ++a) {
    const double v = values.at(plan.axes[a].name).get<double>();
    if (v != point.values(a))
      throw std::runtime_error("point " + std::to_string(point.index) + " has " + plan.axes[a].name + " = " +
                               std::to_string(v) + ", the spec puts it at " + std::to_string(point.values(a)));
  }
  point.ok = line.at("ok").get<bool>();
  if (line.contains("failure")) point.failure = line.at("failure").get<std::string>();
  if (line.contains("trim")) {
    const Json& t = line.at("trim");
    point.trim = study::SweepTrim{t.at("converged").get<bool>(), t.at("reason").get<std::string>(),
                                  t.at("iterations").get<int>(), numberOrNaN(t.at("collective")),
                                  numberOrNaN(t.at("cosine_cyclic")), numberOrNaN(t.at("sine_cyclic")),
                                  numberOrNaN(t.at("inflow_ratio"))};
  }
  if (!point.ok) return point;
  point.max_condition_number = numberOrNaN(line.at("max_condition_number"));
  point.rhs_evaluations = line.at("rhs_evaluations").get<long>();
  if (line.contains("floquet_notes"))  // journals before it: none
    point.floquet_notes = line.at("floquet_notes").get<std::vector<std::string>>();
  const Json& modes = line.at("modes");
  const auto& parameters = request.analysis.parameters;
  for (const auto& [name, m] : line.at("methods").items()) {
    study::SweepMethodResult method;
    if (!parseMethod(name, &method.method)) throw std::runtime_error("unknown method \"" + name + "\"");
    method.ok = m.at("ok").get<bool>();
    if (m.contains("error")) method.error = m.at("error").get<std::string>();
    if (m.contains("notes")) method.notes = m.at("notes").get<std::vector<std::string>>();
    if (method.ok) {
      method.d_exponent.resize(modes.size(), parameters.size());
      for (size_t k = 0; k < modes.size(); ++k)
        for (size_t i = 0; i < parameters.size(); ++i)
          method.d_exponent(k, i) = complexFrom(modes[k].at("d_exponent").at(name).at(parameters[i]));
    }
    point.methods.push_back(method);
  }
  // The JSON object orders methods by name; the study's order is the request's.
  std::vector<study::SweepMethodResult> ordered;
  for (SensitivityMethod wanted : request.analysis.methods)
    for (const auto& m : point.methods)
      if (m.method == wanted) ordered.push_back(m);
  point.methods = ordered;
  for (const auto& m : modes) {
    study::SweepMode mode;
    mode.exponent = complexFrom(m.at("exponent"));
    mode.multiplier = complexFrom(m.at("multiplier"));
    mode.label = m.at("label").get<std::string>();
    mode.real_multiplier = m.at("real_multiplier").get<bool>();
    mode.locked = m.at("locked").get<bool>();
    if (m.contains("damping_ratio")) {  // journals before it: computed from the exponent
      mode.damping_ratio = numberOrNaN(m.at("damping_ratio"));
      mode.damping_ratio_known = true;
    }
    if (m.contains("defective")) mode.defective = m.at("defective").get<bool>();  // journals before it: false
    if (m.contains("periodic_condition_number")) mode.periodic_condition_number = numberOrNaN(m.at("periodic_condition_number"));
    if (m.contains("eigenvector_range")) mode.eigenvector_range = numberOrNaN(m.at("eigenvector_range"));
    if (m.contains("dominant_harmonic_fraction")) mode.dominant_harmonic_fraction = numberOrNaN(m.at("dominant_harmonic_fraction"));
    const Json& shape = m.at("shape");
    mode.shape.resize(shape.size());
    for (size_t i = 0; i < shape.size(); ++i) mode.shape(i) = complexFrom(shape[i]);
    point.modes.push_back(mode);
  }
  return point;
}

std::string sweepCsvHeader(const SweepRequest& request) {
  std::string header = "point";
  for (const auto& a : request.plan.axes) header += "," + a.name;
  header += ",status,mode,label,exponent_re,exponent_im,multiplier_re,multiplier_im,frequency_per_rev,decay_rate,locked";
  for (SensitivityMethod m : request.analysis.methods)
    for (const auto& p : request.analysis.parameters)
      header += ",d_" + std::string(methodName(m)) + "_" + p + "_re,d_" + methodName(m) + "_" + p + "_im";
  return header + ",failure\n";
}

std::string sweepPointCsv(const SweepPointResult& point, const SweepRequest& request) {
  std::string prefix = std::to_string(point.index);
  for (Eigen::Index a = 0; a < point.values.size(); ++a) prefix += "," + csvNumber(point.values(a));
  const size_t derivative_columns = 2 * request.analysis.methods.size() * request.analysis.parameters.size();
  if (!point.ok) return prefix + ",failed,,,,,,,,," + std::string(derivative_columns, ',') + "," + csvText(point.failure) + "\n";
  std::string rows;
  for (size_t k = 0; k < point.modes.size(); ++k) {
    const auto& mode = point.modes[k];
    std::string row = prefix + ",ok," + std::to_string(k) + "," + csvText(mode.label) + "," +
                      csvNumber(mode.exponent.real()) + "," + csvNumber(mode.exponent.imag()) + "," +
                      csvNumber(mode.multiplier.real()) + "," + csvNumber(mode.multiplier.imag()) + "," +
                      csvNumber(frequencyPerRev(mode.exponent, request.period)) + "," +
                      csvNumber(-mode.exponent.real()) + "," + (mode.locked ? "1" : "0");
    for (SensitivityMethod wanted : request.analysis.methods) {
      const study::SweepMethodResult* found = nullptr;
      for (const auto& m : point.methods)
        if (m.method == wanted && m.ok) found = &m;
      for (size_t i = 0; i < request.analysis.parameters.size(); ++i)
        row += found ? "," + csvNumber(found->d_exponent(k, i).real()) + "," + csvNumber(found->d_exponent(k, i).imag())
                     : std::string(",,");
    }
    rows += row + ",\n";
  }
  return rows;
}

std::string tracksCsv(const SweepRequest& request, const std::vector<SweepPointResult>& points,
                      const study::ModeTracks& tracks) {
  std::string out = "point";
  for (const auto& a : request.plan.axes) out += "," + a.name;
  out += ",track,label,label_at_point,mode,exponent_re,exponent_im,frequency_per_rev,decay_rate,damping_ratio,locked,branch_shift,least_damped_decay_rate";
  const char* method = request.analysis.methods.empty() ? "" : methodName(request.analysis.methods.front());
  for (const auto& p : request.analysis.parameters)
    out += std::string(",d_") + method + "_" + p + "_re,d_" + method + "_" + p + "_im";
  out += "\n";
  for (size_t i = 0; i < tracks.at.size(); ++i) {
    if (tracks.at[i].empty()) continue;
    const SweepPointResult& point = points[i];
    std::string prefix = std::to_string(i);
    for (Eigen::Index a = 0; a < point.values.size(); ++a) prefix += "," + csvNumber(point.values(a));
    const study::SweepMethodResult* first = nullptr;
    if (!point.methods.empty() && point.methods.front().ok) first = &point.methods.front();
    for (size_t t = 0; t < tracks.at[i].size(); ++t) {
      const auto& tm = tracks.at[i][t];
      const Complex z = tm.exponent;
      // The point's own ratio on its branch (null for a root that is zero to the integration's
      // accuracy, where −Re λ/|λ| is the sign of round-off); shifted branches have their own.
      const study::SweepMode& at_point = point.modes[tm.mode];
      const double damping_ratio =
          tm.branch_shift == 0 && at_point.damping_ratio_known ? at_point.damping_ratio : -z.real() / std::abs(z);
      std::string row = prefix + "," + std::to_string(t) + "," + csvText(tracks.labels[t]) + "," +
                        csvText(point.modes[tm.mode].label) + "," + std::to_string(tm.mode) + "," +
                        csvNumber(z.real()) + "," + csvNumber(z.imag()) + "," +
                        csvNumber(frequencyPerRev(z, request.period)) + "," + csvNumber(-z.real()) + "," +
                        csvNumber(damping_ratio) + "," + (tm.locked ? "1" : "0") + "," +
                        std::to_string(tm.branch_shift) + "," + csvNumber(-tm.least_damped.real());
      for (size_t p = 0; p < request.analysis.parameters.size(); ++p)
        row += first ? "," + csvNumber(first->d_exponent(tm.mode, p).real()) + "," + csvNumber(first->d_exponent(tm.mode, p).imag())
                     : std::string(",,");
      out += row + "\n";
    }
  }
  return out;
}

Json sweepSummaryJson(const Json& spec, const SweepRequest& request, const std::vector<SweepPointResult>& points,
                      const study::ModeTracks& tracks, bool complete) {
  const auto& plan = request.plan;
  Json axes = Json::array();
  for (const auto& a : plan.axes) {
    Json axis = {{"name", a.name}, {"lower", a.lower}, {"upper", a.upper}};
    if (plan.design == study::SweepDesign::Grid) axis["values"] = a.values;
    axes.push_back(axis);
  }
  int finished = 0;
  Json failed = Json::array();
  Json notes = Json::array();
  Json floquet_notes = Json::array();
  Json values = Json::array();
  for (size_t i = 0; i < plan.points.size(); ++i) {
    values.push_back(std::vector<double>(plan.points[i].data(), plan.points[i].data() + plan.points[i].size()));
    if (i >= points.size() || points[i].index < 0) continue;
    ++finished;
    if (!points[i].ok) failed.push_back({{"point", i}, {"failure", points[i].failure}});
    for (const auto& m : points[i].methods)  // the explanation of a null derivative at a point
      for (const auto& note : m.notes) notes.push_back({{"point", i}, {"method", methodName(m.method)}, {"note", note}});
    for (const auto& note : points[i].floquet_notes) floquet_notes.push_back({{"point", i}, {"note", note}});
  }
  Json track_list = Json::array();
  for (size_t t = 0; t < tracks.labels.size(); ++t) {
    Json exponent = Json::array(), locked = Json::array(), label_at_point = Json::array();
    Json condition = Json::array(), range = Json::array(), least_damped = Json::array();
    for (size_t i = 0; i < plan.points.size(); ++i) {
      if (tracks.at[i].empty()) {
        exponent.push_back(nullptr), locked.push_back(nullptr), label_at_point.push_back(nullptr);
        condition.push_back(nullptr), range.push_back(nullptr), least_damped.push_back(nullptr);
        continue;
      }
      const auto& tm = tracks.at[i][t];
      exponent.push_back(complexJson(tm.exponent));
      least_damped.push_back(complexJson(tm.least_damped));
      locked.push_back(tm.locked);
      label_at_point.push_back(points[i].modes[tm.mode].label);
      condition.push_back(finiteOrNull(points[i].modes[tm.mode].periodic_condition_number));
      range.push_back(finiteOrNull(points[i].modes[tm.mode].eigenvector_range));
    }
    Json changes = Json::array();
    for (const auto& c : tracks.label_changes)
      if (c.track == static_cast<int>(t))
        changes.push_back({{"point", c.point}, {"from_point", c.from_point}, {"from", c.from}, {"to", c.to}});
    track_list.push_back({{"track", t}, {"label", tracks.labels[t]}, {"exponent", exponent}, {"locked", locked},
                          {"least_damped_exponent", least_damped}, {"label_at_point", label_at_point},
                          {"label_changes", changes}, {"periodic_condition_number", condition},
                          {"eigenvector_range", range}});
  }
  Json regions = Json::array();
  for (const auto& r : tracks.locked_regions)
    regions.push_back({{"track", r.track}, {"label", tracks.labels[r.track]}, {"points", r.points},
                       {"lower", std::vector<double>(r.lower.data(), r.lower.data() + r.lower.size())},
                       {"upper", std::vector<double>(r.upper.data(), r.upper.data() + r.upper.size())}});
  Json out = {{"rotorsens", programJson("sweep")},
              {"complete", complete},
              {"design", study::sweepDesignName(plan.design)},
              {"axes", axes},
              {"period", request.period},
              {"parameters", request.analysis.parameters},
              {"points", plan.points.size()},
              {"finished", finished},
              {"failed", failed},
              {"notes", notes},
              {"floquet_notes", floquet_notes},
              {"point_values", values},
              {"tracking_root", tracks.root},
              {"tracking_parent", tracks.parent},
              {"tracks", track_list},
              {"locked_regions", regions},
              {"spec", spec}};
  return out;
}

}  // namespace rotorsens::io
