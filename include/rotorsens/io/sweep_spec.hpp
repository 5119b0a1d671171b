#pragma once
/// \file sweep_spec.hpp
/// The `sweep` spec (docs/spec_format.md): an analyze spec (model, trim, floquet, sensitivity)
/// plus "sweep": the swept parameters and how their points are laid out (grid, explicit points,
/// Latin hypercube).

#include "rotorsens/io/spec.hpp"
#include "rotorsens/study/sweep.hpp"

namespace rotorsens::io {

struct SweepSpec {
  AnalyzeSpec base;
  study::SweepRequest request;
};

/// Validates and converts; throws SpecError listing every problem.
SweepSpec parseSweepSpec(const Json& spec);

/// Largest number of points a study may have.
constexpr int kMaxSweepPoints = 1000000;

}  // namespace rotorsens::io
