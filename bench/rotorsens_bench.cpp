/// \file rotorsens_bench.cpp
/// Google Benchmark timings of one Floquet analysis and the three sensitivity methods, in one run,
/// for P = 1, 2, 4, 8, 16, 32 parameters on
///   hover        bench::HoverRotorBody32 (the 10-state hover rotor-body + 28 stiffness/damping
///                perturbations, so P reaches 32; A(ψ) identical to models::RotorBodyHover)
///   hover_lib    AutoDiffSystem<models::RotorBodyHover> (the library model, P = 1, 2, 4)
///   blade        bench::FlappingBlade32 (2 states, 3 real + 29 harmonic stiffness parameters)
///   blade_lib    AutoDiffSystem<models::FlappingBlade> (P = 1, 2, 3)
///   forward      trim::TrimmedBladeSystem at μ = 0.3 (6 states; P up to its 25 parameters),
///                total derivatives through the trim: trim sensitivity inside adjoint / chain rule,
///                a re-trim per perturbed analysis in finite differences
///   forward_frozen  the same blade at a frozen trim (partial derivatives; no trim cost anywhere)
/// Counters: derivative_ms = the sensitivity call(s) alone inside the same iteration (so the
/// chain rule's and FD's own cost, excluding the base analysis), rhs = right-hand-side evaluations.
/// Benchmark names are  system/method/P ; times are wall-clock (manual timing of the measured
/// section only: re-creating a system with an empty trim-sensitivity cache is not timed).
///
/// Methods:
///   floquet_plain        analyzeFloquet, modal_matrices = false   (the unit of every ratio)
///   floquet_modal        analyzeFloquet, modal_matrices = true
///   adjoint_total        analyzeFloquet(modal) + adjointExponentSensitivity
///   adjoint_derivative   adjointExponentSensitivity alone (analysis given)
///   adjoint_eigvec_total analyzeFloquet(modal) + adjointExponentSensitivity + adjointEigenvectorSensitivity
///                        (both on one MemoizedSystem, as `rotorsens analyze` runs them)
///   chain_rule_total     analyzeFloquet(plain) + chainRuleExponentSensitivity
///   fd_central_total     analyzeFloquet(plain) + finiteDifferenceExponentSensitivity (central)
///   fd_forward_total     the same, forward differences
///   system_matrix        A(ψ) alone (systemMatrix) at the N = 128 azimuth nodes: the price of one
///                        more forward-mode AD direction per node, the floor of the per-parameter cost
///   trim, retrim, trim_sensitivity   (forward only) the trim's own costs
///
/// Run:  rotorsens_bench --benchmark_out=results/bench_raw.json --benchmark_out_format=json
/// then  rotorsens_bench_summary results results/bench_raw.json

#include <benchmark/benchmark.h>

#include <functional>
#include <iostream>
#include <map>
#include <thread>

#include "bench_common.hpp"
#include "rotorsens/allocator_tuning.hpp"
#include "rotorsens/memoized_system.hpp"

namespace rb = rotorsens::bench;
using namespace rotorsens;

namespace {

using Clock = std::chrono::steady_clock;

struct SystemCase {
  std::string key;
  std::function<std::unique_ptr<PeriodicSystem>()> make;  ///< a fresh system (empty caches)
  std::vector<std::string> order;                         ///< parameters, first P are used
  std::vector<int> counts;                                ///< P values
};

trim::TrimOptions trimOptions() { return trim::TrimOptions{}; }

const trim::TrimResult& forwardTrim() {
  static const trim::TrimResult result = [] {
    auto r = trim::trimRotor(rb::forwardFlightParameters(), trimOptions());
    if (!r.converged) throw trim::TrimFailure("benchmark trim did not converge: " + r.reason);
    return r;
  }();
  return result;
}

std::vector<SystemCase> systemCases() {
  std::vector<SystemCase> cases;
  cases.push_back({"hover", [] { return std::make_unique<AutoDiffSystem<rb::HoverRotorBody32>>(); },
                   rb::hoverParameterOrder(), rb::parameterCounts()});
  cases.push_back({"hover_lib", [] { return std::make_unique<AutoDiffSystem<models::RotorBodyHover>>(); },
                   rb::hoverParameterOrder(), {1, 2, 4}});
  cases.push_back({"blade", [] { return std::make_unique<AutoDiffSystem<rb::FlappingBlade32>>(); },
                   rb::bladeParameterOrder(), rb::parameterCounts()});
  cases.push_back({"blade_lib", [] { return std::make_unique<AutoDiffSystem<models::FlappingBlade>>(); },
                   rb::bladeParameterOrder(), {1, 2, 3}});
  cases.push_back({"forward",
                   [] {
                     return std::make_unique<trim::TrimmedBladeSystem>(rb::forwardFlightParameters(),
                                                                       trimOptions(), forwardTrim());
                   },
                   rb::forwardFlightParameterOrder(), {1, 2, 4, 8, 16, 25}});
  cases.push_back({"forward_frozen",
                   [] {
                     return std::make_unique<rb::FrozenTrimSystem>(rb::forwardFlightParameters(),
                                                                   trimOptions(), forwardTrim());
                   },
                   rb::forwardFlightParameterOrder(), {1, 2, 4, 8, 16, 25}});
  return cases;
}

/// Accumulates per-iteration parts and reports their means as counters.
struct Parts {
  std::map<std::string, double> sums;
  void add(const std::string& key, double value) { sums[key] += value; }
  void report(benchmark::State& state) const {
    for (const auto& [key, sum] : sums)
      state.counters[key] = benchmark::Counter(sum, benchmark::Counter::kAvgIterations);
  }
};

using Body = std::function<void(benchmark::State&, const SystemCase&, int)>;

// `repetitions` > 1: Google Benchmark runs the case that many times and reports their median
// beside them (the summary reads the median): the Floquet analyses that are every ratio's unit, so
// that a burst of load on the shared machine during one of them does not scale a whole table (a
// unit 30% slow in one run made every forward_frozen ratio 30% low).
void registerCase(const SystemCase& c, const std::string& method, int P, Body body, double min_time = 0.2,
                  int repetitions = 1) {
  const std::string name = c.key + "/" + method + "/" + std::to_string(P);
  auto* benchmark =
      benchmark::RegisterBenchmark(name.c_str(), [c, P, body](benchmark::State& state) { body(state, c, P); })
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->MinTime(min_time);
  if (repetitions > 1) benchmark->Repetitions(repetitions);
}

double seconds(Clock::time_point start) { return rb::secondsSince(start); }

void floquetBody(benchmark::State& state, const SystemCase& c, bool modal) {
  auto system = c.make();
  const FloquetOptions options = modal ? rb::modalOptions() : rb::plainOptions();
  Parts parts;
  for (auto _ : state) {
    const auto start = Clock::now();
    FloquetAnalysis analysis = analyzeFloquet(*system, options);
    state.SetIterationTime(seconds(start));
    parts.add("rhs", double(analysis.diagnostics.rhs_evaluations));
    benchmark::DoNotOptimize(analysis.modes.data());
  }
  parts.report(state);
}

void adjointBody(benchmark::State& state, const SystemCase& c, int P, bool total, bool eigenvectors) {
  auto probe = c.make();
  const ParameterSelection selection = selectParameters(*probe, rb::firstNames(c.order, P));
  const FloquetAnalysis given = analyzeFloquet(*probe, rb::modalOptions());
  Parts parts;
  for (auto _ : state) {
    auto system = c.make();  // fresh: the trimmed blade's trim-sensitivity cache is empty
    const auto start = Clock::now();
    FloquetAnalysis fresh;
    if (total) fresh = analyzeFloquet(*system, rb::modalOptions());
    const FloquetAnalysis& analysis = total ? fresh : given;
    const auto derivative_start = Clock::now();
    // With eigenvectors, both on one MemoizedSystem, as `rotorsens analyze` runs them.
    const MemoizedSystem memoized(*system);
    const PeriodicSystem& evaluated = eigenvectors ? static_cast<const PeriodicSystem&>(memoized) : *system;
    ExponentSensitivity d = adjointExponentSensitivity(evaluated, analysis, selection);
    if (eigenvectors) {
      EigenvectorSensitivity e = adjointEigenvectorSensitivity(evaluated, analysis, selection);
      benchmark::DoNotOptimize(e.dU.data());
    }
    const double elapsed = seconds(start);
    state.SetIterationTime(elapsed);
    parts.add("derivative_ms", 1e3 * seconds(derivative_start));
    parts.add("exponent_derivative_ms", 1e3 * d.wall_seconds);
    parts.add("quadrature_error", d.quadrature_error);
    parts.add("quadrature_nodes", d.quadrature_nodes);
    benchmark::DoNotOptimize(d.d_exponent.data());
  }
  parts.report(state);
}

// A(ψ) at the 128 azimuth nodes of one analysis (counter: µs per evaluation).
void systemMatrixBody(benchmark::State& state, const SystemCase& c) {
  auto system = c.make();
  const int n = system->dimension();
  const int nodes = rb::plainOptions().azimuth_steps;
  Matrix A(n, n);
  for (auto _ : state) {
    const auto start = Clock::now();
    for (int j = 0; j < nodes; ++j) {
      system->systemMatrix(system->period() * j / nodes, A);
      benchmark::DoNotOptimize(A.data());
    }
    state.SetIterationTime(seconds(start));
  }
  state.counters["nodes"] = nodes;
}

void chainRuleBody(benchmark::State& state, const SystemCase& c, int P, bool total) {
  auto probe = c.make();
  const ParameterSelection selection = selectParameters(*probe, rb::firstNames(c.order, P));
  const FloquetAnalysis given = analyzeFloquet(*probe, rb::plainOptions());
  const FloquetOptions options = rb::plainOptions();
  Parts parts;
  for (auto _ : state) {
    auto system = c.make();
    const auto start = Clock::now();
    FloquetAnalysis fresh;
    if (total) fresh = analyzeFloquet(*system, options);
    const FloquetAnalysis& analysis = total ? fresh : given;
    ExponentSensitivity d = chainRuleExponentSensitivity(*system, analysis, selection, options.integrator);
    state.SetIterationTime(seconds(start));
    parts.add("derivative_ms", 1e3 * d.wall_seconds);
    parts.add("rhs", double(d.rhs_evaluations));
    benchmark::DoNotOptimize(d.d_exponent.data());
  }
  parts.report(state);
}

void finiteDifferenceBody(benchmark::State& state, const SystemCase& c, int P,
                          FiniteDifferenceOptions::Scheme scheme) {
  auto probe = c.make();
  const ParameterSelection selection = selectParameters(*probe, rb::firstNames(c.order, P));
  const FloquetOptions options = rb::plainOptions();
  FiniteDifferenceOptions fd;
  fd.scheme = scheme;
  Parts parts;
  for (auto _ : state) {
    auto system = c.make();
    const auto start = Clock::now();
    const FloquetAnalysis base = analyzeFloquet(*system, options);
    ExponentSensitivity d = finiteDifferenceExponentSensitivity(*system, base, selection, options, fd);
    state.SetIterationTime(seconds(start));
    parts.add("derivative_ms", 1e3 * d.wall_seconds);
    parts.add("rhs", double(d.rhs_evaluations));
    benchmark::DoNotOptimize(d.d_exponent.data());
  }
  parts.report(state);
}

void registerAll() {
  for (const SystemCase& c : systemCases()) {
    // The unit of every ratio: a longer minimum time.
    registerCase(c, "floquet_plain", 0, [](auto& s, const auto& c, int) { floquetBody(s, c, false); }, 0.5, 3);
    registerCase(c, "floquet_modal", 0, [](auto& s, const auto& c, int) { floquetBody(s, c, true); }, 0.5, 3);
    registerCase(c, "system_matrix", 0, [](auto& s, const auto& c, int) { systemMatrixBody(s, c); });
    for (int P : c.counts) {
      registerCase(c, "adjoint_total", P, [](auto& s, const auto& c, int P) { adjointBody(s, c, P, true, false); });
      registerCase(c, "adjoint_derivative", P,
                   [](auto& s, const auto& c, int P) { adjointBody(s, c, P, false, false); });
      registerCase(c, "adjoint_eigvec_total", P,
                   [](auto& s, const auto& c, int P) { adjointBody(s, c, P, true, true); });
      registerCase(c, "chain_rule_total", P, [](auto& s, const auto& c, int P) { chainRuleBody(s, c, P, true); });
      registerCase(c, "fd_central_total", P, [](auto& s, const auto& c, int P) {
        finiteDifferenceBody(s, c, P, FiniteDifferenceOptions::Scheme::Central);
      });
      registerCase(c, "fd_forward_total", P, [](auto& s, const auto& c, int P) {
        finiteDifferenceBody(s, c, P, FiniteDifferenceOptions::Scheme::Forward);
      });
    }
    if (c.key == "forward") {
      registerCase(c, "trim", 0, [](benchmark::State& state, const SystemCase&, int) {
        for (auto _ : state) {
          const auto start = Clock::now();
          auto r = trim::trimRotor(rb::forwardFlightParameters(), trimOptions());
          state.SetIterationTime(seconds(start));
          benchmark::DoNotOptimize(r.unknowns.data());
        }
      });
      // One warm-started re-trim, as in every perturbed analysis of the finite differences.
      registerCase(c, "retrim", 0, [](benchmark::State& state, const SystemCase& c, int) {
        auto system = c.make();
        const double value = system->parameter("lock_number");
        for (auto _ : state) {
          auto copy = system->clone();
          const auto start = Clock::now();
          copy->setParameter("lock_number", value * (1 + 1e-4));
          state.SetIterationTime(seconds(start));
        }
      });
      for (int P : c.counts)
        registerCase(c, "trim_sensitivity", P, [](benchmark::State& state, const SystemCase& c, int P) {
          const auto names = trim::rotorParameterNames();
          std::vector<int> indices;
          for (const auto& name : rb::firstNames(c.order, P)) indices.push_back(indexOf(names, name));
          for (auto _ : state) {
            const auto start = Clock::now();
            auto s = trim::trimSensitivity(rb::forwardFlightParameters(), forwardTrim(), indices, trimOptions());
            state.SetIterationTime(seconds(start));
            benchmark::DoNotOptimize(s.dunknowns_dp.data());
          }
        });
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  // As the rotorsens program does: the same allocator setting for every method timed.
  rotorsens::retainFreedMemory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    registerAll();
  } catch (const std::exception& error) {
    std::cerr << "rotorsens_bench: " << error.what() << "\n";
    return 1;
  }
  benchmark::AddCustomContext("nproc", std::to_string(std::thread::hardware_concurrency()));
  benchmark::AddCustomContext("allocator", "rotorsens::retainFreedMemory (glibc trim threshold 256 MB, top pad 64 MB, mmap threshold 32 MB)");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
