#pragma once
/// \file sweep_json.hpp
/// A study's files (docs/result_format.md): one JSON line and CSV rows per finished point (the
/// journal, appended as points finish and read back by --resume), the tracked modes as a CSV
/// table, and the summary sweep.json that `rotorsens plot` reads. Nothing here carries a wall
/// time, so the files of a resumed study equal those of an uninterrupted one.

#include <string>
#include <vector>

#include "rotorsens/io/json_reader.hpp"
#include "rotorsens/study/mode_tracking.hpp"

namespace rotorsens::io {

/// A point as one JSON object: values, status/failure, trim, and per mode the analyze result's
/// fields (exponent, multiplier, label, d_exponent {method: {parameter: [re, im]}}) plus the
/// unit eigenvector of Φ(T) that tracking needs.
Json sweepPointJson(const study::SweepPointResult& point, const study::SweepRequest& request);

/// Reads a journal line back, exactly (numbers round-trip). Throws std::runtime_error when the
/// line does not belong to this study (point out of range, values not the plan's).
study::SweepPointResult sweepPointFromJson(const Json& line, const study::SweepRequest& request);

/// The per-point CSV: header, and one row per mode (or one row with the failure).
std::string sweepCsvHeader(const study::SweepRequest& request);
std::string sweepPointCsv(const study::SweepPointResult& point, const study::SweepRequest& request);

/// The tracked modes: one row per point and track, exponent on the continuous branch.
std::string tracksCsv(const study::SweepRequest& request, const std::vector<study::SweepPointResult>& points,
                      const study::ModeTracks& tracks);

/// The summary: axes, counts, failed points, tracks (series over the points) and locked regions.
Json sweepSummaryJson(const Json& spec, const study::SweepRequest& request,
                      const std::vector<study::SweepPointResult>& points, const study::ModeTracks& tracks,
                      bool complete);

}  // namespace rotorsens::io
