#pragma once
/// \file optimization_history.hpp
/// The optimization history file (DIR/history.jsonl): one JSON line per evaluation, appended as
/// it happens, with everything the optimizer used (values and gradients, full precision), so that
/// `rotorsens optimize --resume` can replay an interrupted run exactly (DesignEvaluator::replay).

#include <string>
#include <vector>

#include "rotorsens/design/optimizer.hpp"
#include "rotorsens/io/json_reader.hpp"

namespace rotorsens::io {

/// {variable: value}.
Json designJson(const design::DesignProblem& problem, const Vector& x);

/// One history line.
Json historyLineJson(const design::DesignProblem& problem, const design::HistoryEntry& entry);

/// Reads a history line back as the evaluation it records. Throws std::runtime_error when the
/// line does not fit the problem (other design variables, a line without gradients).
design::PointEvaluation historyLineEvaluation(const design::DesignProblem& problem, const Json& line);

/// The lines of a history file that can be read back, in order; `dropped` receives the number of
/// lines that could not (a torn last line after a kill). Stops at the first unreadable line.
std::vector<Json> readHistoryLines(const std::string& path, int* dropped);

}  // namespace rotorsens::io
