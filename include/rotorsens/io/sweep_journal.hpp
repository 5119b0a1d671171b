#pragma once
/// \file sweep_journal.hpp
/// The files of a study in its directory, and what makes it interrupt-safe:
///   spec.json      the spec the study was started with (a resume must give the same one)
///   points.jsonl   one JSON line per finished point, appended (one write) as it finishes
///   points.csv     the same points as CSV rows, appended likewise
/// A kill leaves at worst a torn last line, which a resume drops (and recomputes that point).
/// When the study ends (or is interrupted) both are rewritten in point order, atomically.

#include <string>
#include <vector>

#include "rotorsens/io/json_reader.hpp"
#include "rotorsens/study/sweep.hpp"

namespace rotorsens::io {

class SweepJournal {
 public:
  /// A new study (`resume` false): the directory must not already hold one (SpecError: use
  /// --resume or another directory). A resumed one: the directory's spec.json must equal `spec`
  /// (SpecError naming the difference otherwise); its finished points are read back.
  SweepJournal(std::string directory, const Json& spec, const study::SweepRequest& request, bool resume);
  ~SweepJournal();
  SweepJournal(const SweepJournal&) = delete;
  SweepJournal& operator=(const SweepJournal&) = delete;

  /// By point number; an unfinished point has index −1.
  const std::vector<study::SweepPointResult>& points() const { return points_; }
  std::vector<bool> finished() const;
  int finishedCount() const;
  /// Journal lines that could not be read back (a torn last line after a kill).
  int droppedLines() const { return dropped_; }

  /// Records a finished point in both files (and in points()).
  void append(const study::SweepPointResult& point);
  /// Rewrites both files with the finished points in point order.
  void rewriteSorted();

  std::string path(const std::string& file) const;

 private:
  void openForAppend();

  std::string directory_;
  const study::SweepRequest& request_;
  std::vector<study::SweepPointResult> points_;
  int dropped_ = 0;
  int json_fd_ = -1, csv_fd_ = -1;
};

}  // namespace rotorsens::io
