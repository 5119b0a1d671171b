#pragma once
/// \file sweep_study.hpp
/// A whole study as `rotorsens sweep` runs it: validate the spec, open (or resume) the study's
/// directory, run the unfinished points in parallel while journalling each, then track the modes
/// over all finished points and write tracks.csv and sweep.json. Interrupted (the stop flag), it
/// still writes everything for the points that finished, marked incomplete.

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "rotorsens/io/json_reader.hpp"
#include "rotorsens/study/mode_tracking.hpp"

namespace rotorsens::io {

struct SweepStudyOptions {
  std::string directory = "rotorsens-sweep";
  bool resume = false;
  int threads = -1;  ///< ≥ 0 overrides the spec's sweep.threads (0: all cores)
  /// The contour map's mode (--mode), if given: it must be one of the model's labels, checked
  /// before any point runs (SpecError naming `--mode LABEL`).
  std::string plot_mode;
};

/// What the study did (the numbers are in the directory's files).
struct SweepStudyOutcome {
  int points = 0;
  int finished = 0;            ///< over all runs
  int finished_now = 0;        ///< in this run
  int resumed = 0;             ///< finished before this run
  int dropped_journal_lines = 0;
  int failed = 0;
  int locked_regions = 0;
  bool complete = false;
  /// The notes every analysed point's methods carry (e.g. a swept parameter the model does not
  /// depend on: number_of_blades of the forward-flight rotor): a property of the whole study, which
  /// the console says once; sweep.json has every point's notes.
  std::vector<std::string> common_notes;
  /// Points whose Floquet analysis made notes (SweepPointResult::floquet_notes), and the first of
  /// them with its first note (-1 and empty when none), which the console says once.
  int floquet_note_points = 0;
  int first_floquet_note_point = -1;
  std::string first_floquet_note;
  Json summary;                ///< sweep.json
};

/// Progress: (finished so far over all runs, total, failed so far, the point just finished).
using SweepProgress = std::function<void(int, int, int, const study::SweepPointResult&)>;

/// Throws SpecError for a bad spec or a directory that does not match (exit code 2).
SweepStudyOutcome runSweepStudy(const Json& spec, const SweepStudyOptions& options,
                                const SweepProgress& progress = {}, const std::atomic<bool>* stop = nullptr);

}  // namespace rotorsens::io
