#include "rotorsens/io/sweep_study.hpp"

#include <algorithm>

#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/io/sweep_journal.hpp"
#include "rotorsens/io/sweep_json.hpp"
#include "rotorsens/io/sweep_spec.hpp"

namespace rotorsens::io {

SweepStudyOutcome runSweepStudy(const Json& spec_json, const SweepStudyOptions& options, const SweepProgress& progress,
                                const std::atomic<bool>* stop) {
  SweepSpec spec = parseSweepSpec(spec_json);
  if (options.threads >= 0) spec.request.threads = options.threads;
  const study::SweepRequest& request = spec.request;
  // A --mode no mode of the model can take (a typo) was found only when the figures were made,
  // after every point had run, and the study then had none (exit 0): it is bad input, found here.
  if (!options.plot_mode.empty()) {
    const std::vector<std::string> labels = request.model->possibleModeLabels();
    if (std::find(labels.begin(), labels.end(), options.plot_mode) == labels.end()) {
      std::string listed;
      for (const auto& label : labels) listed += (listed.empty() ? "'" : ", '") + label + "'";
      throw SpecError({{"--mode " + options.plot_mode, "a label the model " + spec.base.model_type + " does not give",
                        "one of " + listed}});
    }
  }
  SweepJournal journal(options.directory, spec_json, request, options.resume);
  SweepStudyOutcome outcome;
  outcome.points = static_cast<int>(request.plan.points.size());
  outcome.resumed = journal.finishedCount();
  outcome.dropped_journal_lines = journal.droppedLines();
  for (const auto& p : journal.points()) outcome.failed += p.index >= 0 && !p.ok;

  study::runSweep(request, journal.finished(), [&](const study::SweepPointResult& point) {
    journal.append(point);
    ++outcome.finished_now;
    outcome.failed += !point.ok;
    if (progress) progress(outcome.resumed + outcome.finished_now, outcome.points, outcome.failed, point);
  }, stop);

  // Tracking over everything finished (this run's points and the resumed ones alike).
  const std::vector<study::SweepPointResult>& points = journal.points();
  std::vector<int> axis_columns;
  for (const auto& axis : request.plan.axes) axis_columns.push_back(indexOf(request.analysis.parameters, axis.name));
  const study::ModeTracks tracks = study::trackModes(request.plan, points, axis_columns, request.period);
  outcome.finished = journal.finishedCount();
  outcome.complete = outcome.finished == outcome.points;
  outcome.locked_regions = static_cast<int>(tracks.locked_regions.size());
  bool first = true;
  for (const auto& point : points) {
    if (point.index < 0 || !point.ok) continue;
    if (!point.floquet_notes.empty() && outcome.floquet_note_points++ == 0) {
      outcome.first_floquet_note_point = point.index;
      outcome.first_floquet_note = point.floquet_notes.front();
    }
    std::vector<std::string> here;
    for (const auto& method : point.methods)
      for (const auto& note : method.notes)
        if (std::find(here.begin(), here.end(), note) == here.end()) here.push_back(note);
    if (first) outcome.common_notes = here;
    else
      outcome.common_notes.erase(std::remove_if(outcome.common_notes.begin(), outcome.common_notes.end(),
                                                [&](const std::string& n) {
                                                  return std::find(here.begin(), here.end(), n) == here.end();
                                                }),
                                 outcome.common_notes.end());
    first = false;
  }
  journal.rewriteSorted();
  writeFileAtomically(journal.path("tracks.csv"), tracksCsv(request, points, tracks));
  outcome.summary = sweepSummaryJson(spec_json, request, points, tracks, outcome.complete);
  writeFileAtomically(journal.path("sweep.json"), outcome.summary.dump(2) + "\n");
  return outcome;
}

}  // namespace rotorsens::io
