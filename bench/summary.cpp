/// \file summary.cpp
/// rotorsens_bench_summary OUTDIR RAW_JSON
///
/// Reads the Google Benchmark JSON written by `rotorsens_bench --benchmark_out=RAW_JSON
/// --benchmark_out_format=json` (all timings come from that one run), computes the accuracy of
/// each method against a tight-tolerance reference, and writes into OUTDIR
///   bench_ratios.csv          system, method, P, time, ratio to one plain Floquet analysis
///   bench_<system>.csv        the same as a wide table per system (input of plot_benchmarks.gp)
///   bench_accuracy.csv        exponent and derivative errors per system and method
///   bench_tolerance.csv       one Floquet analysis: RHS evaluations and exponent error vs tolerance
///   benchmarks.md             the report (tables, targets, paper's 55% / 40%, machine, command)

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench_common.hpp"

namespace rb = rotorsens::bench;
using namespace rotorsens;
using Clock = std::chrono::steady_clock;

namespace {

struct Entry {
  double ms = NAN;            ///< real (manual) time per iteration
  long iterations = 0;
  std::map<std::string, double> counters;
};

using Key = std::tuple<std::string, std::string, int>;  // system, method, P

struct Timings {
  std::map<Key, Entry> entries;
  nlohmann::json context;

  const Entry* find(const std::string& s, const std::string& m, int P) const {
    auto it = entries.find({s, m, P});
    return it == entries.end() ? nullptr : &it->second;
  }
  double ms(const std::string& s, const std::string& m, int P) const {
    const Entry* e = find(s, m, P);
    return e ? e->ms : NAN;
  }
  double counter(const std::string& s, const std::string& m, int P, const std::string& c) const {
    const Entry* e = find(s, m, P);
    if (!e) return NAN;
    auto it = e->counters.find(c);
    return it == e->counters.end() ? NAN : it->second;
  }
  double unit(const std::string& s) const { return ms(s, "floquet_plain", 0); }
  double ratio(const std::string& s, const std::string& m, int P) const { return ms(s, m, P) / unit(s); }
  std::vector<int> counts(const std::string& s) const {
    std::vector<int> out;
    for (const auto& [key, e] : entries)
      if (std::get<0>(key) == s && std::get<1>(key) == "adjoint_total") out.push_back(std::get<2>(key));
    std::sort(out.begin(), out.end());
    return out;
  }
};

double toMilliseconds(double value, const std::string& unit) {
  if (unit == "ns") return value * 1e-6;
  if (unit == "us") return value * 1e-3;
  if (unit == "s") return value * 1e3;
  return value;
}

Timings readTimings(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  nlohmann::json json;
  in >> json;
  Timings t;
  t.context = json.value("context", nlohmann::json::object());
  static const std::vector<std::string> skip{"name", "run_name", "run_type", "repetitions",
                                             "repetition_index", "threads", "iterations", "real_time",
                                             "cpu_time", "time_unit", "family_index",
                                             "per_family_instance_index", "aggregate_name",
                                             "aggregate_unit", "error_occurred", "error_message"};
  std::map<std::string, long> repeated_iterations;
  // A repeated case (the units, bench/rotorsens_bench.cpp registerCase) is read from its median
  // aggregate, which Google Benchmark writes after the repetitions; every other from its one run.
  for (const auto& b : json.at("benchmarks")) {
    const std::string type = b.value("run_type", "iteration");
    const bool median = type == "aggregate" && b.value("aggregate_name", "") == "median";
    if (type != "iteration" && !median) continue;
    if (b.value("error_occurred", false)) continue;
    const std::string name = b.at("run_name").get<std::string>();
    if (type == "iteration" && b.value("repetitions", 1) > 1) {
      repeated_iterations[name] = b.value("iterations", 0L);  // per repetition (the median's is their count)
      continue;
    }
    std::vector<std::string> parts;
    std::stringstream ss(name);
    for (std::string item; std::getline(ss, item, '/');) parts.push_back(item);
    if (parts.size() < 3) continue;
    Entry e;
    const std::string unit = b.value("time_unit", "ms");
    e.ms = toMilliseconds(b.at("real_time").get<double>(), unit);
    e.iterations = median ? repeated_iterations[name] : b.value("iterations", 0L);
    for (auto it = b.begin(); it != b.end(); ++it)
      if (std::find(skip.begin(), skip.end(), it.key()) == skip.end() && it->is_number())
        e.counters[it.key()] = it->get<double>();
    t.entries[{parts[0], parts[1], std::stoi(parts[2])}] = e;
  }
  return t;
}

std::string fmt(double v, int precision = 3) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}
std::string fixed(double v, int digits = 2) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}
std::string percent(double v) { return std::isfinite(v) ? fixed(100 * v, 1) + "%" : "–"; }
std::string sci(double v) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream out;
  out << std::scientific << std::setprecision(1) << v;
  return out.str();
}

/// Least-squares slope of y(P).
double slope(const std::vector<int>& P, const std::vector<double>& y) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < P.size(); ++i) {
    if (!std::isfinite(y[i])) continue;
    n += 1, sx += P[i], sy += y[i], sxx += double(P[i]) * P[i], sxy += P[i] * y[i];
  }
  return n >= 2 ? (n * sxy - sx * sy) / (n * sxx - sx * sx) : NAN;
}

/// What each extra parameter adds to method m's time, as a share of one Floquet analysis.
double perParameter(const Timings& t, const std::string& s, const std::string& m) {
  const std::vector<int> counts = t.counts(s);
  std::vector<double> y;
  for (int P : counts) y.push_back(t.ms(s, m, P));
  return slope(counts, y) / t.unit(s);
}

// ---------------------------------------------------------------------------------------------
// Accuracy against a tight-tolerance reference.

FloquetOptions referenceOptions(bool modal) {
  FloquetOptions o = modal ? rb::modalOptions() : rb::plainOptions();
  o.integrator.relative_tolerance = 1e-13;
  o.integrator.absolute_tolerance = 1e-15;
  o.azimuth_steps = 256;
  return o;
}

struct Accuracy {
  std::string system;
  int P = 0;
  double exponent_error = NAN;            ///< max_k |λ_k − λ_k,ref| (mod i·2π/T), default options
  double exponent_magnitude = NAN;        ///< max_k |λ_k,ref|
  double reference_crosscheck = NAN;      ///< adjoint vs chain rule, both at the reference tolerance
  std::map<std::string, double> relative; ///< method -> max_i max_k|err| / max_k|ref| (column i)
  std::map<std::string, double> absolute;
  std::map<std::string, double> elementwise;  ///< method -> max over (k, i) of |err| / |ref(k, i)|
  long rhs_default = 0, rhs_reference = 0;
};

// Each derivative relative to itself: a small derivative (e.g. 1% of its parameter's largest) can
// be far less accurate than the per-parameter measure shows. Derivatives below 1e-3 of their
// parameter's largest (or of the largest of any parameter) are left out: they vanish by symmetry.
double elementwiseError(const ComplexMatrix& value, const ComplexMatrix& reference, const std::vector<int>& match) {
  double worst = 0, global = 0;
  for (int i = 0; i < reference.cols(); ++i)
    for (int k = 0; k < reference.rows(); ++k) global = std::max(global, std::abs(reference(k, i)));
  for (int i = 0; i < reference.cols(); ++i) {
    double mag = 0;
    for (int k = 0; k < reference.rows(); ++k) mag = std::max(mag, std::abs(reference(k, i)));
    for (int k = 0; k < reference.rows(); ++k) {
      const double size = std::abs(reference(k, i));
      if (size < 1e-3 * std::max(mag, global) || size == 0) continue;
      worst = std::max(worst, std::abs(value(match[k], i) - reference(k, i)) / size);
    }
  }
  return worst;
}

double relativeError(const ComplexMatrix& value, const ComplexMatrix& reference, const std::vector<int>& match,
                     double* absolute) {
  // Per parameter, relative to that parameter's largest derivative; a parameter whose derivatives
  // all vanish (e.g. by symmetry) is judged against 1e-3 of the largest derivative of any parameter.
  double worst = 0, worst_abs = 0, global = 0;
  for (int i = 0; i < reference.cols(); ++i)
    for (int k = 0; k < reference.rows(); ++k) global = std::max(global, std::abs(reference(k, i)));
  for (int i = 0; i < reference.cols(); ++i) {
    double err = 0, mag = 0;
    for (int k = 0; k < reference.rows(); ++k) {
      err = std::max(err, std::abs(value(match[k], i) - reference(k, i)));
      mag = std::max(mag, std::abs(reference(k, i)));
    }
    worst_abs = std::max(worst_abs, err);
    worst = std::max(worst, err / std::max({mag, 1e-3 * global, 1e-300}));
  }
  if (absolute) *absolute = worst_abs;
  return worst;
}

Accuracy accuracyFor(const std::string& label, const PeriodicSystem& system, const PeriodicSystem& reference_system,
                     const std::vector<std::string>& names) {
  Accuracy acc;
  acc.system = label;
  acc.P = static_cast<int>(names.size());
  const ParameterSelection sel = selectParameters(system, names);
  const FloquetOptions ref_options = referenceOptions(true);
  const FloquetAnalysis ref = analyzeFloquet(reference_system, ref_options);
  const ExponentSensitivity adj_ref = adjointExponentSensitivity(reference_system, ref, sel);
  const ExponentSensitivity chain_ref =
      chainRuleExponentSensitivity(reference_system, ref, sel, ref_options.integrator);
  std::vector<int> identity(ref.modes.size());
  for (size_t k = 0; k < identity.size(); ++k) identity[k] = static_cast<int>(k);
  // The reference is the chain rule (CVODES sensitivities, error-controlled, exact to its
  // tolerance); the adjoint at the reference settings is the cross-check (Eq. 24's quadrature
  // converges slowly on the forward-flight blade, docs/models.md N-5).
  acc.reference_crosscheck = relativeError(adj_ref.d_exponent, chain_ref.d_exponent, identity, nullptr);

  const FloquetAnalysis modal = analyzeFloquet(system, rb::modalOptions());
  const FloquetAnalysis plain = analyzeFloquet(system, rb::plainOptions());
  acc.rhs_default = plain.diagnostics.rhs_evaluations;
  acc.rhs_reference = ref.diagnostics.rhs_evaluations;
  const std::vector<int> match = matchModes(ref, plain);
  acc.exponent_error = 0;
  acc.exponent_magnitude = 0;
  for (size_t k = 0; k < ref.modes.size(); ++k) {
    acc.exponent_error = std::max(acc.exponent_error, distanceModuloHarmonics(plain.modes[match[k]].exponent,
                                                                              ref.modes[k].exponent, ref.period));
    acc.exponent_magnitude = std::max(acc.exponent_magnitude, std::abs(ref.modes[k].exponent));
  }
  const std::vector<int> match_modal = matchModes(ref, modal);
  auto record = [&](const std::string& method, const ExponentSensitivity& s, const std::vector<int>& m) {
    double abs_err = 0;
    acc.relative[method] = relativeError(s.d_exponent, chain_ref.d_exponent, m, &abs_err);
    acc.absolute[method] = abs_err;
    acc.elementwise[method] = elementwiseError(s.d_exponent, chain_ref.d_exponent, m);
  };
  record("adjoint", adjointExponentSensitivity(system, modal, sel), match_modal);
  // Fewer azimuth samples: fewer trapezoid nodes (one AD evaluation each); where the adaptive
  // panels take over (forward flight) they set the accuracy and most of the cost.
  for (int N : {16, 32, 64}) {
    FloquetOptions o = rb::modalOptions();
    o.azimuth_steps = N;
    const FloquetAnalysis coarse = analyzeFloquet(system, o);
    record("adjoint_N" + std::to_string(N), adjointExponentSensitivity(system, coarse, sel), matchModes(ref, coarse));
  }
  record("chain_rule", chainRuleExponentSensitivity(system, plain, sel, rb::plainOptions().integrator), match);
  for (auto scheme : {FiniteDifferenceOptions::Scheme::Central, FiniteDifferenceOptions::Scheme::Forward}) {
    FiniteDifferenceOptions fd;
    fd.scheme = scheme;
    record(scheme == FiniteDifferenceOptions::Scheme::Central ? "fd_central" : "fd_forward",
           finiteDifferenceExponentSensitivity(system, plain, sel, rb::plainOptions(), fd), match);
  }
  return acc;
}

// One Floquet analysis: cost and exponent error against the tolerance and the integrator.
struct ToleranceRow {
  std::string system, method;
  double rtol;
  long rhs;
  double ms, error;
};

std::vector<ToleranceRow> toleranceSweep(const std::string& label, const PeriodicSystem& system) {
  std::vector<ToleranceRow> rows;
  const FloquetAnalysis ref = analyzeFloquet(system, referenceOptions(false));
  for (auto method : {IntegratorOptions::Method::Adams, IntegratorOptions::Method::Bdf})
    for (double rtol : {1e-6, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12}) {
      FloquetOptions o = rb::plainOptions();
      o.integrator.method = method;
      o.integrator.relative_tolerance = rtol;
      o.integrator.absolute_tolerance = rtol * 1e-2;
      std::vector<double> times;
      FloquetAnalysis a;
      try {
        for (int r = 0; r < 3; ++r) {
          const auto start = Clock::now();
          a = analyzeFloquet(system, o);
          times.push_back(1e3 * rb::secondsSince(start));
        }
      } catch (const std::exception& error) {
        std::cerr << "tolerance sweep " << label << " rtol " << rtol << ": " << error.what() << "\n";
        continue;
      }
      std::sort(times.begin(), times.end());
      const auto match = matchModes(ref, a);
      double err = 0;
      for (size_t k = 0; k < ref.modes.size(); ++k)
        err = std::max(err, distanceModuloHarmonics(a.modes[match[k]].exponent, ref.modes[k].exponent, ref.period));
      rows.push_back({label, method == IntegratorOptions::Method::Adams ? "Adams" : "BDF", rtol,
                      a.diagnostics.rhs_evaluations, times[1], err});
    }
  return rows;
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// ---------------------------------------------------------------------------------------------

const std::vector<std::string> kMethods{"adjoint_total",   "adjoint_derivative", "adjoint_eigvec_total",
                                        "chain_rule_total", "fd_central_total",   "fd_forward_total"};

const std::map<std::string, std::string> kSystemTitles{
    {"hover", "hover rotor-body, 10 states (bench model: 4 real + 28 stiffness/damping parameters)"},
    {"hover_lib", "hover rotor-body, 10 states (library model AutoDiffSystem<RotorBodyHover>, 4 parameters)"},
    {"blade", "flapping blade, 2 states (bench model: 3 real + 29 harmonic stiffness parameters)"},
    {"blade_lib", "flapping blade, 2 states (library model AutoDiffSystem<FlappingBlade>, 3 parameters)"},
    {"forward", "forward-flight trimmed blade, 6 states, μ = 0.3, total derivatives (trim's share included)"},
    {"forward_frozen", "forward-flight blade at a frozen trim (trim's share excluded)"},
};
const std::vector<std::string> kSystems{"hover", "hover_lib", "blade", "blade_lib", "forward", "forward_frozen"};

struct TargetRow {
  std::string system, target, measured;
  bool met;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: rotorsens_bench_summary OUTDIR RAW_JSON [--no-accuracy]\n";
    return 2;
  }
  const std::string outdir = argv[1];
  const bool accuracy = !(argc > 3 && std::string(argv[3]) == "--no-accuracy");
  Timings t;
  try {
    t = readTimings(argv[2]);
  } catch (const std::exception& error) {
    std::cerr << "rotorsens_bench_summary: " << error.what() << "\n";
    return 2;
  }

  // ---- ratios: long and wide tables
  {
    std::ofstream csv(outdir + "/bench_ratios.csv");
    csv << "system,method,P,time_ms,ratio_to_floquet,derivative_ms,derivative_ratio,iterations\n";
    for (const auto& [key, e] : t.entries) {
      const auto& [s, m, P] = key;
      const double d = e.counters.count("derivative_ms") ? e.counters.at("derivative_ms") : NAN;
      csv << s << "," << m << "," << P << "," << e.ms << "," << e.ms / t.unit(s) << ","
          << (std::isfinite(d) ? std::to_string(d) : "") << ","
          << (std::isfinite(d) ? std::to_string(d / t.unit(s)) : "") << "," << e.iterations << "\n";
    }
  }
  for (const std::string& s : kSystems) {
    if (!std::isfinite(t.unit(s))) continue;
    std::ofstream csv(outdir + "/bench_" + s + ".csv");
    csv << "# ratios to one plain Floquet analysis of " << s << " (" << fixed(t.unit(s), 3) << " ms)\n";
    csv << "P";
    for (const auto& m : kMethods) csv << "," << m;
    csv << ",chain_rule,fd_central\n";
    for (int P : t.counts(s)) {
      csv << P;
      for (const auto& m : kMethods) csv << "," << (std::isfinite(t.ratio(s, m, P)) ? fmt(t.ratio(s, m, P), 6) : "NaN");
      csv << "," << fmt(t.counter(s, "chain_rule_total", P, "derivative_ms") / t.unit(s), 6) << ","
          << fmt(t.counter(s, "fd_central_total", P, "derivative_ms") / t.unit(s), 6) << "\n";
    }
  }

  // ---- targets
  std::vector<TargetRow> targets;
  auto atP = [&](const std::string& s, int wanted) {
    const auto c = t.counts(s);
    return std::find(c.begin(), c.end(), wanted) != c.end() ? wanted : (c.empty() ? 0 : c.back());
  };
  for (const std::string& s : kSystems) {
    const auto counts = t.counts(s);
    if (counts.empty()) continue;
    if (std::find(counts.begin(), counts.end(), 4) != counts.end()) {
      const double vs_fd = t.ms(s, "adjoint_total", 4) / t.ms(s, "fd_central_total", 4);
      const double vs_chain = t.ms(s, "adjoint_total", 4) / t.ms(s, "chain_rule_total", 4);
      targets.push_back({s, "P=4: adjoint / central FD ≤ 15% (paper 40%)", percent(vs_fd), vs_fd <= 0.15});
      targets.push_back({s, "P=4: adjoint / chain rule ≤ 30% (paper 55%)", percent(vs_chain), vs_chain <= 0.30});
    }
    const double per = perParameter(t, s, "adjoint_derivative");
    targets.push_back({s, "each extra parameter ≤ 5% of one Floquet analysis", percent(per), per <= 0.05});
    const int Pmax = counts.back();
    if (Pmax >= 25) {
      const double speedup = t.ms(s, "fd_central_total", Pmax) / t.ms(s, "adjoint_total", Pmax);
      targets.push_back({s, "P=" + std::to_string(Pmax) + ": adjoint ≥ 20× faster than central FD",
                         fixed(speedup, 1) + "×", speedup >= 20});
    }
  }

  // ---- accuracy
  std::vector<Accuracy> accuracies;
  std::vector<ToleranceRow> tolerance;
  if (accuracy) {
    try {
      std::cerr << "accuracy: hover\n";
      AutoDiffSystem<models::RotorBodyHover> hover;
      accuracies.push_back(accuracyFor("hover_lib", hover, hover, rb::firstNames(rb::hoverParameterOrder(), 4)));
      AutoDiffSystem<rb::HoverRotorBody32> hover32;
      accuracies.push_back(accuracyFor("hover", hover32, hover32, rb::firstNames(rb::hoverParameterOrder(), 32)));
      std::cerr << "accuracy: blade\n";
      AutoDiffSystem<models::FlappingBlade> blade;
      accuracies.push_back(accuracyFor("blade_lib", blade, blade, rb::firstNames(rb::bladeParameterOrder(), 3)));
      AutoDiffSystem<rb::FlappingBlade32> blade32;
      accuracies.push_back(accuracyFor("blade", blade32, blade32, rb::firstNames(rb::bladeParameterOrder(), 32)));
      std::cerr << "accuracy: forward flight (trims)\n";
      trim::TrimmedBladeSystem forward(rb::forwardFlightParameters(), trim::TrimOptions{});
      trim::TrimOptions tight;
      tight.tolerance = 1e-12;
      tight.integrator.relative_tolerance = 1e-13;
      tight.integrator.absolute_tolerance = 1e-15;
      // The response x₀(ψ) and dx₀/dp enter D(ψ) and ∂D/∂p by trigonometric interpolation of the
      // trim's samples: the reference takes four times the default's, so the errors below include
      // the interpolation's (docs/forward_flight_model.md, "What is neglected").
      tight.samples = 4 * trim::TrimOptions{}.samples;
      trim::TrimmedBladeSystem forward_ref(rb::forwardFlightParameters(), tight);
      accuracies.push_back(
          accuracyFor("forward", forward, forward_ref, rb::firstNames(rb::forwardFlightParameterOrder(), 4)));
      std::cerr << "tolerance sweeps\n";
      for (const auto& row : toleranceSweep("hover_lib", hover)) tolerance.push_back(row);
      for (const auto& row : toleranceSweep("forward", forward)) tolerance.push_back(row);
    } catch (const std::exception& error) {
      std::cerr << "rotorsens_bench_summary: accuracy run failed: " << error.what() << "\n";
      return 1;
    }
    std::ofstream csv(outdir + "/bench_accuracy.csv");
    csv << "system,P,exponent_error,max_exponent,rhs_default,rhs_reference,reference_adjoint_vs_chain_rule";
    const std::vector<std::string> methods{"adjoint", "chain_rule", "fd_central", "fd_forward",
                                           "adjoint_N16", "adjoint_N32", "adjoint_N64"};
    for (const auto& m : methods) csv << "," << m << "_rel," << m << "_abs";
    csv << "\n";
    for (const auto& a : accuracies) {
      csv << a.system << "," << a.P << "," << a.exponent_error << "," << a.exponent_magnitude << "," << a.rhs_default
          << "," << a.rhs_reference << "," << a.reference_crosscheck;
      for (const auto& m : methods) csv << "," << a.relative.at(m) << "," << a.absolute.at(m);
      csv << "\n";
    }
    std::ofstream tol(outdir + "/bench_tolerance.csv");
    tol << "system,integrator,rtol,rhs_evaluations,median_ms,max_exponent_error\n";
    for (const auto& r : tolerance)
      tol << r.system << "," << r.method << "," << r.rtol << "," << r.rhs << "," << r.ms << "," << r.error << "\n";
  }

  // ---- report
  std::ofstream md(outdir + "/benchmarks.md");
  md << "# Benchmarks: cost of the Floquet-exponent derivatives (paper Figs. 5 and 6)\n\n";
  md << "Generated by `bash scripts/run_benchmarks.sh` (builds `rotorsens_bench` and `rotorsens_bench_summary`, "
        "runs the Google Benchmark suite once into `results/bench_raw.json`, then "
        "`rotorsens_bench_summary results results/bench_raw.json` and `gnuplot scripts/plot_benchmarks.gp`). "
        "Do not edit by hand.\n\n";
  md << "**Machine.** " << cpuModel() << ", nproc = " << std::thread::hardware_concurrency();
  if (t.context.contains("mhz_per_cpu")) md << ", " << t.context["mhz_per_cpu"] << " MHz";
  if (t.context.contains("date")) md << "; run " << t.context["date"].get<std::string>();
  if (t.context.contains("load_avg") && t.context["load_avg"].is_array() && !t.context["load_avg"].empty())
    md << "; load average at start " << t.context["load_avg"][0];
  md << ". All times are wall clock, single thread, from the same run; Release build (-O3 per CMake "
        "Release). Google Benchmark with `MinTime(0.2)`; the Floquet analyses that are the unit of every ratio "
        "run three repetitions of `MinTime(0.5)` and count by their median, so that a burst of load during "
        "one does not scale a whole table: cheap cases are averaged over many iterations, the expensive forward-flight cases run once. "
        "The machine is shared (other sessions may run): the load average is the one at the start. "
        "The benchmark, like the `rotorsens` program, calls `rotorsens::retainFreedMemory()` at start-up "
        "(glibc keeps freed memory instead of returning it to the kernel: on this virtual machine a page "
        "fault costs microseconds, and every analysis frees and re-allocates about 0.5 MB); the setting is "
        "the same for every method timed. CVODES integrates with the library's own serial-vector kernels "
        "(docs/models.md N-10: Debian 12's SUNDIALS is built without optimization, and its vector loops were "
        "nearly half of a hover analysis), which halved the hover analysis that is the unit of these ratios "
        "(4.99 ms in the run of 2026-12-13 16:20 before it); everything that is not integration weighs "
        "correspondingly more in the ratios.\n\n";
  md << "**Method.** Each time is divided by one plain Floquet analysis of the same system "
        "(`analyzeFloquet`, `modal_matrices = false`, default options: CVODES Adams, rtol 1e-12, atol 1e-14, "
        "N = 128 azimuth nodes; it forms U(ψ_j), V(ψ_j) at the samples for the periodic condition numbers, "
        "docs/models.md N-8, without keeping them, so `with modal matrices` differs from it only by the kept "
        "matrices and, for the forward-flight blade, the kept step polynomials; finite differences' perturbed "
        "analyses skip that). Columns:\n\n"
        "- `adjoint`: `analyzeFloquet` with modal matrices + `adjointExponentSensitivity` (everything needed from "
        "scratch); `adjoint ∂ only`: the derivative call alone, given the analysis;\n"
        "- `adjoint+dU`: the analysis + eigenvalue and eigenvector derivatives (`adjointEigenvectorSensitivity`), on "
        "one `MemoizedSystem` as `rotorsens analyze` runs them (the eigenvector derivatives recall ∂A/∂p at the nodes "
        "Eq. 24 evaluated);\n"
        "- `chain rule`: a plain analysis + `chainRuleExponentSensitivity` (CVODES forward sensitivities of Φ);\n"
        "- `central FD`, `forward FD`: a plain analysis + `finiteDifferenceExponentSensitivity`.\n\n"
        "For the forward-flight blade every method is total through the trim: the adjoint and the chain rule "
        "compute the trim sensitivity (`trimSensitivity`: one CVODES shooting with P parameter sensitivities; "
        "the trim's Newton iteration supplied ∂R/∂z and S_z(ψ)) inside "
        "their first `systemMatrixDerivatives` call, the finite differences re-trim (warm-started Newton) for "
        "every perturbed analysis. `forward_frozen` is the same blade with the trim frozen (partial derivatives, "
        "finite differences rebuild the linearization about the same trim), i.e. without the trim's share.\n\n"
        "To reach P = 32 the small models get bench-local extra parameters that really enter A(ψ) "
        "(bench/bench_common.hpp): `hover` = the library's hover rotor-body plus 25 perturbations δ added to "
        "the entries of K and 3 added to the blade flap damping; `blade` = the flapping blade plus 29 harmonic "
        "stiffness terms δ cos mψ, δ sin mψ; all δ = 0, so A(ψ) is the library model's. They make A(ψ) and "
        "its AD a little more expensive than the library models (`hover_lib`, `blade_lib`, same rows for P ≤ 4). "
        "The forward-flight rotor has 25 parameters, so its last point is P = 25, not 32.\n\n";

  md << "## Ratios to one Floquet analysis\n\n";
  for (const std::string& s : kSystems) {
    if (!std::isfinite(t.unit(s))) continue;
    md << "### " << s << ": " << kSystemTitles.at(s) << "\n\n";
    md << "One plain Floquet analysis: **" << fixed(t.unit(s), 3) << " ms** ("
       << fmt(t.counter(s, "floquet_plain", 0, "rhs"), 5) << " RHS evaluations); with modal matrices: "
       << fixed(t.ratio(s, "floquet_modal", 0), 2) << "×.";
    if (s == "forward")
      md << " Trim from the blade-element guess: " << fixed(t.ms(s, "trim", 0), 0)
         << " ms; warm-started re-trim (one per FD analysis): " << fixed(t.ms(s, "retrim", 0), 0)
         << " ms = " << fixed(t.ratio(s, "retrim", 0), 1) << " Floquet analyses.";
    md << "\n\n| P | adjoint | adjoint ∂ only | adjoint+dU | chain rule | central FD | forward FD | adjoint / chain rule | "
          "adjoint / central FD |";
    if (s == "forward") md << " trim sensitivity |";
    md << "\n|---|---|---|---|---|---|---|---|---|" << (s == "forward" ? "---|" : "") << "\n";
    for (int P : t.counts(s)) {
      md << "| " << P;
      for (const auto& m : kMethods) md << " | " << fixed(t.ratio(s, m, P), 2);
      md << " | " << percent(t.ms(s, "adjoint_total", P) / t.ms(s, "chain_rule_total", P)) << " | "
         << percent(t.ms(s, "adjoint_total", P) / t.ms(s, "fd_central_total", P)) << " |";
      if (s == "forward") md << " " << fixed(t.ratio(s, "trim_sensitivity", P), 2) << " |";
      md << "\n";
    }
    md << "\n";
  }
  md << "Paper (Figs. 5, 6; P = 4): its formulation took **55%** of Lim & Chopra's (chain rule) time and **40%** "
        "of finite differences'. Ours at P = 4 are the `adjoint / chain rule` and `adjoint / central FD` "
        "columns above.\n\n";
  md << "Figures: `bench_fig5_hover.png` (hover rotor-body, as the paper's Fig. 5), `bench_fig6_forward.png` "
        "(forward flight, as Fig. 6; dashed: frozen trim), `bench_blade.png` (flapping blade).\n\n";

  md << "## Targets (issue 6)\n\n| system | target | measured | |\n|---|---|---|---|\n";
  for (const auto& r : targets)
    md << "| " << r.system << " | " << r.target << " | " << r.measured << " | " << (r.met ? "met" : "**missed**") << " |\n";
  md << "\n\"Each extra parameter\" is the least-squares slope of the `adjoint ∂ only` time over P, divided by "
        "one Floquet analysis.\n\n";

  // What forward-mode AD can reach at all on the trimmed blade: its ∂A/∂p is forward over forward
  // (state directions inside, parameter directions outside), so P parameters cost at least (1 + P)
  // evaluations of A(ψ) per node, and each extra parameter at least one.
  if (std::isfinite(t.ms("forward_frozen", "system_matrix", 0))) {
    md << "### The forward-mode floor of the trimmed blade's targets\n\n"
          "∂A/∂p of the trimmed blade is nested forward-mode AD (the state directions of A = ∂f/∂x inside, the "
          "parameter directions outside; Eigen offers no reverse mode): every operation carries 1 + P copies "
          "of the 7-entry state-level scalar, so P parameters cost at least (1 + P) evaluations of A(ψ) per "
          "quadrature node, and each extra parameter at least one. With the nodes Eq. 24 needs (N-5) this "
          "bounds what any forward-mode implementation can measure here:\n\n"
          "| system | one A(ψ), µs | nodes | each extra parameter: measured | floor | P=4 adjoint / central FD: "
          "measured | floor | P max: adjoint speed-up over central FD | ceiling |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& s : {std::string("forward_frozen"), std::string("forward")}) {
      const auto counts = t.counts(s);
      if (counts.empty() || !std::isfinite(t.ms(s, "system_matrix", 0))) continue;
      const double a_ms = t.ms(s, "system_matrix", 0) / t.counter(s, "system_matrix", 0, "nodes");
      const int Pmax = counts.back();
      const double nodes = t.counter(s, "adjoint_derivative", Pmax, "quadrature_nodes");
      const double per = perParameter(t, s, "adjoint_derivative");
      const double per_floor = nodes * a_ms / t.unit(s);
      auto adjointFloor = [&](int P) { return t.ms(s, "floquet_modal", 0) + nodes * a_ms * (1 + P); };
      md << "| " << s << " | " << fixed(1e3 * a_ms, 2) << " | " << fmt(nodes, 3) << " | " << percent(per) << " | "
         << percent(per_floor) << " | " << percent(t.ms(s, "adjoint_total", 4) / t.ms(s, "fd_central_total", 4))
         << " | " << percent(adjointFloor(4) / t.ms(s, "fd_central_total", 4)) << " | "
         << fixed(t.ms(s, "fd_central_total", Pmax) / t.ms(s, "adjoint_total", Pmax), 1) << "× (P = " << Pmax
         << ") | " << fixed(t.ms(s, "fd_central_total", Pmax) / adjointFloor(Pmax), 1) << "× |\n";
    }
    md << "\nThe floors leave out everything but the nested AD's arithmetic (the eigenvector products, the "
          "trim sensitivity of `forward`: a CVODES shooting with P parameter columns, "
          << fixed(100 * perParameter(t, "forward", "trim_sensitivity"), 1)
       << "% of an analysis per parameter in this run). Where a floor is above its target, the target cannot "
          "be met by forward-mode AD at this node count: it needs a reverse (adjoint) pass through the blade "
          "equations, or fewer quadrature nodes for the same accuracy (the nodes are those the adaptive panels "
          "of Eq. 24 need to resolve reverse flow, docs/models.md N-5); for `forward` also a trim "
          "derivative whose cost does not grow with P (an adjoint of the periodic shooting).\n\n";
  }

  // The small models' adjoint / central FD ratio is bounded by what the adjoint's own analysis does
  // beyond integrating Φ: finite differences' perturbed analyses need only Φ(T) and its eigenvalues.
  md << "### What bounds the small models' ratio to central differences\n\n"
        "A perturbed analysis of the finite differences needs Φ(T) and its eigenvalues only (one sample, the "
        "principal branch, no modal matrices); the adjoint needs the full analysis: the eigenvectors at the N "
        "samples (labels, dominant branch, normalization, periodic conditioning, U and V). So even with ∂A/∂p "
        "free, adjoint / central FD at P = 4 is at least (analysis with modal matrices) / (plain analysis + 8 "
        "perturbed analyses). Since the integration got cheaper (docs/models.md N-10: CVODES's vector "
        "arithmetic), the full analysis's other part weighs more in it:\n\n"
        "| system | perturbed analysis / plain analysis | P=4 adjoint / central FD: measured | with ∂A/∂p free |\n"
        "|---|---|---|---|\n";
  for (const std::string& s : kSystems) {
    if (s.rfind("forward", 0) == 0 || !std::isfinite(t.ms(s, "fd_central_total", 4))) continue;
    const double perturbed = (t.ms(s, "fd_central_total", 1) - t.unit(s)) / 2.0;
    md << "| " << s << " | " << fixed(perturbed / t.unit(s), 2) << " | "
       << percent(t.ms(s, "adjoint_total", 4) / t.ms(s, "fd_central_total", 4)) << " | "
       << percent(t.ms(s, "floquet_modal", 0) / t.ms(s, "fd_central_total", 4)) << " |\n";
  }
  md << "\n";

  md << "### Where the time goes (this run)\n\n";
  md << "| system | µs per RHS in one Floquet analysis | Eq. 24 nodes used (N = 128 samples; panels add nodes) | µs per AD node, P = 1 | "
        "µs per AD node, P max | modal matrices (extra, ms) |\n|---|---|---|---|---|---|\n";
  for (const std::string& s : kSystems) {
    const auto counts = t.counts(s);
    if (counts.empty()) continue;
    const double rhs = t.counter(s, "floquet_plain", 0, "rhs");
    const double nodes_first = t.counter(s, "adjoint_derivative", counts.front(), "quadrature_nodes");
    const double nodes_last = t.counter(s, "adjoint_derivative", counts.back(), "quadrature_nodes");
    md << "| " << s << " | " << fixed(1e3 * t.unit(s) / rhs, 1) << " | " << fmt(nodes_first, 3)
       << (nodes_last != nodes_first ? "–" + fmt(nodes_last, 3) : std::string()) << " | "
       << fixed(1e3 * t.ms(s, "adjoint_derivative", counts.front()) / nodes_first, 1) << " | "
       << fixed(1e3 * t.ms(s, "adjoint_derivative", counts.back()) / nodes_last, 1) << " (P = " << counts.back() << ") | "
       << fixed(t.ms(s, "floquet_modal", 0) - t.unit(s), 2) << " |\n";
  }
  md << "\nThe adjoint derivative evaluates A(ψ_j) and ∂A/∂p by automatic differentiation "
        "(`systemMatrixDerivatives`) at the quadrature nodes of Eq. 24 and forms v_kᵀ(∂A/∂p)u_k with real "
        "products. The nodes are nested trapezoid levels (16, 32, …, 128) that stop when two agree to 1e-13: "
        "the smooth hover and blade integrands stop early. The forward-flight one (features about 0.004 rad "
        "wide where the relative wind vanishes in reverse flow, docs/models.md N-5; the blade reports itself not "
        "azimuthally smooth when μ exceeds the root cutout) skips them and goes to adaptive panels directly (7-point "
        "Gauss and 15-point Kronrod rules, bisected until the Gauss rule's error sums to 1e-8, Φ at their nodes from "
        "the polynomials of the analysis's CVODES steps, which its modal analysis keeps: the `modal matrices` extra "
        "above) and uses only their nodes. The AD scalar's gradient has a "
        "fixed size, the smallest of 2, 4, 8, 16, 32 directions that holds P (N-4), and "
        "M⁻¹K, M⁻¹C in the first-order form are differentiated by the solve rule d(M⁻¹K) = M⁻¹(dK − dM·M⁻¹K) "
        "on one real LU instead of taping an AD LU. The modal matrices are Φ(ψ_j)S (two real products per "
        "node) and V(ψ_j) = Φ(ψ_j)⁻ᵀS⁻ᵀD_j⁻¹ (a real LU per node). The trimmed blade nests the AD (∂D/∂p "
        "needs second derivatives of the blade equations), which dominates both its adjoint and its "
        "chain rule; its finite differences are dominated by the re-trims.\n\n";

  if (accuracy) {
    md << "## Accuracy\n\nReference: the same system with CVODES rtol 1e-13, atol 1e-15 and N = 256 nodes "
          "(forward flight: also re-trimmed to 1e-12 with rtol 1e-13 and " << 4 * trim::TrimOptions{}.samples
       << " response samples instead of " << trim::TrimOptions{}.samples << "), chain-rule derivatives (error-controlled "
          "CVODES sensitivities); `ref check` is the adjoint at the reference settings against that reference "
          "(two independent methods). Errors of "
          "the default runs (rtol 1e-12, N = 128, default FD steps): exponent error max_k |Δλ_k|; derivative "
          "errors max over parameters of max_k |Δ(dλ_k/dp)| / max_k |dλ_k/dp| (denominator at least 1e-3 of the "
          "largest derivative of any parameter, for parameters whose derivatives vanish by symmetry). `worst "
          "single`: each derivative relative to itself (those above 1e-3 of their parameter's largest), which "
          "shows where a small derivative is much less accurate than its parameter's largest (the forward-flight "
          "adjoint's trapezoid rule was 20% off on a small derivative at N = 128; Eq. 24 now goes to "
          "adaptive panels there, docs/models.md N-5). "
          "The last three columns: the adjoint with N = 16, 32, 64 azimuth samples instead of 128 (fewer "
          "trapezoid nodes; where the panels take over they decide the accuracy).\n\n";
    md << "| system | P | max abs exponent error | max abs exponent | ref check | adjoint | adjoint, worst single | "
          "chain rule | chain rule, worst single | central FD | forward FD | adjoint N = 16 | N = 32 | N = 64 |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& a : accuracies)
      md << "| " << a.system << " | " << a.P << " | " << sci(a.exponent_error) << " | " << fmt(a.exponent_magnitude)
         << " | " << sci(a.reference_crosscheck) << " | " << sci(a.relative.at("adjoint")) << " | "
         << sci(a.elementwise.at("adjoint")) << " | " << sci(a.relative.at("chain_rule")) << " | "
         << sci(a.elementwise.at("chain_rule")) << " | " << sci(a.relative.at("fd_central")) << " | "
         << sci(a.relative.at("fd_forward")) << " | " << sci(a.relative.at("adjoint_N16")) << " | "
         << sci(a.relative.at("adjoint_N32")) << " | " << sci(a.relative.at("adjoint_N64")) << " |\n";
    md << "\n### One Floquet analysis: right-hand-side evaluations against accuracy\n\n"
          "Exponent error against the rtol 1e-13 reference (atol = rtol/100), median of 3 runs.\n\n"
          "| system | integrator | rtol | RHS evaluations | ms | max exponent error |\n|---|---|---|---|---|---|\n";
    for (const auto& r : tolerance)
      md << "| " << r.system << " | " << r.method << " | " << sci(r.rtol) << " | " << r.rhs << " | " << fixed(r.ms, 2)
         << " | " << sci(r.error) << " |\n";
    md << "\n";
  }
  md << "## Regenerate\n\n```sh\nbash scripts/run_benchmarks.sh            # ~10 min on 2 cores\n```\n";
  std::cerr << "wrote " << outdir << "/benchmarks.md\n";
  return 0;
}
