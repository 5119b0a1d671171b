#pragma once
/// \file optimization_result.hpp
/// What `rotorsens optimize` writes to DIR/result.json (docs/result_format.md, "optimize"): the
/// optimizer's outcome and counters, the initial and final designs, the full stability report of
/// every flight condition at the final design, and the first-order optimality check.

#include <optional>

#include "rotorsens/design/optimality.hpp"
#include "rotorsens/io/design_spec.hpp"

namespace rotorsens::io {

/// How a `--resume` run used the recorded history.
struct ResumedRun {
  int replayed_evaluations = 0;
  bool left_the_record_early = false;
};

/// Every flight condition of the problem analysed at design x with the problem's gradient method
/// (trim record included for the forward-flight rotor); a condition that cannot be built is
/// reported with its `failure`.
Json designConditionsJson(OptimizeSpec& spec, const Vector& x);

/// The whole result document (the final design's conditions by designConditionsJson).
Json optimizationResultJson(OptimizeSpec& spec, const design::OptimizationResult& result,
                            const design::OptimalityCheck& optimality, const std::optional<ResumedRun>& resumed);

}  // namespace rotorsens::io
