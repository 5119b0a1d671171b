#include "rotorsens/study/sweep.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <thread>

#include "rotorsens/damping_ratio.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::study {

SweepPointResult analyzeSweepPoint(const SweepRequest& request, int index) {
  SweepPointResult out;
  out.index = index;
  out.values = request.plan.points[index];
  std::vector<std::pair<std::string, double>> values;
  for (size_t a = 0; a < request.plan.axes.size(); ++a) values.emplace_back(request.plan.axes[a].name, out.values(a));
  try {
    const auto model = request.model->clone();  // fresh: a cold trim, independent of other points
    std::string failure;
    const auto system = model->build(values, 0, &failure);
    auto record = [](const trim::TrimResult& t) {
      return SweepTrim{t.converged, t.reason, t.history.empty() ? 0 : t.history.back().iteration,
                       t.unknowns(0), t.unknowns(1), t.unknowns(2), t.inflow_ratio};
    };
    if (!system) {
      out.failure = failure;
      if (const trim::TrimResult* failed = model->failedTrim()) out.trim = record(*failed);  // how far it got
      return out;
    }
    if (const auto* trimmed = dynamic_cast<const trim::TrimmedBladeSystem*>(system.get())) out.trim = record(trimmed->trim());
    const AnalysisReport report = runAnalysis(*system, request.analysis);
    const FloquetAnalysis& floquet = report.floquet;
    for (size_t k = 0; k < floquet.modes.size(); ++k) {
      const FloquetMode& m = floquet.modes[k];
      SweepMode mode{m.exponent, m.multiplier, m.label, m.real_multiplier, m.real_multiplier,
                     floquet.eigenvectors.col(k).normalized(), m.periodic_condition_number, m.eigenvector_range,
                     // only the dominant branch rule measures it (the principal one leaves the default)
                     request.analysis.floquet.branch == BranchRule::Dominant ? m.dominant_harmonic_fraction : NAN};
      mode.damping_ratio = dampingRatio(floquet, static_cast<int>(k));
      mode.damping_ratio_known = true;
      for (const auto& pair : floquet.locked_pairs)
        if (pair.first == static_cast<int>(k) || pair.second == static_cast<int>(k)) mode.locked = true;
      for (const auto& cluster : defectiveClusters(floquet))
        mode.defective |= std::find(cluster.begin(), cluster.end(), static_cast<int>(k)) != cluster.end();
      if (!std::isfinite(m.exponent.real()) || !std::isfinite(m.exponent.imag())) {
        out.failure = "the Floquet analysis gave a non-finite exponent";
        return out;
      }
      out.modes.push_back(std::move(mode));
    }
    for (const auto& outcome : report.methods)
      out.methods.push_back({outcome.method, outcome.ok, outcome.error, outcome.exponents.d_exponent,
                             outcome.ok ? outcome.exponents.notes : std::vector<std::string>{}});
    out.max_condition_number = floquet.diagnostics.max_condition_number;
    out.rhs_evaluations = floquet.diagnostics.rhs_evaluations;
    out.floquet_notes = floquet.notes;  // a caveat at μ > 0.55 was lost here: analyze writes it
    out.ok = true;
  } catch (const std::exception& failure) {
    out.modes.clear();
    out.methods.clear();
    out.failure = failure.what();
  }
  return out;
}

std::vector<SweepPointResult> runSweep(const SweepRequest& request, const std::vector<bool>& done,
                                       const PointCallback& finished, const std::atomic<bool>* stop) {
  std::vector<int> todo;
  for (size_t i = 0; i < request.plan.points.size(); ++i)
    if (i >= done.size() || !done[i]) todo.push_back(static_cast<int>(i));
  int threads = request.threads > 0 ? request.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::max(1, std::min<int>(threads, static_cast<int>(todo.size())));

  std::vector<SweepPointResult> results;
  std::atomic<size_t> next{0};
  std::atomic<bool> abort{false};
  std::mutex mutex;
  std::exception_ptr failure;  // the first exception any worker met (a callback's, bad_alloc, …)
  auto worker = [&] {
    try {
      while (!abort && !(stop && *stop)) {
        const size_t slot = next++;
        if (slot >= todo.size()) return;
        SweepPointResult result = analyzeSweepPoint(request, todo[slot]);
        std::lock_guard<std::mutex> lock(mutex);
        if (abort) return;  // after a failed callback nothing more is written
        if (finished) finished(result);  // e.g. appends to the journal: serialized here
        results.push_back(std::move(result));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
      abort = true;
    }
  };
  {
    std::vector<std::thread> pool;
    struct Joiner {  // joins on every exit path, so no thread outlives the shared state
      std::vector<std::thread>& threads;
      ~Joiner() {
        for (auto& t : threads)
          if (t.joinable()) t.join();
      }
    } joiner{pool};
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
  }
  if (failure) std::rethrow_exception(failure);
  std::sort(results.begin(), results.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  return results;
}

}  // namespace rotorsens::study
