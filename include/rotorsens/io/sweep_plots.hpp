#pragma once
/// \file sweep_plots.hpp
/// PNG figures of a study (gnuplot, Debian's gnuplot-nox): the root locus of the tracked modes;
/// for one swept parameter, decay rate and frequency versus it (Table 3 / Fig. 3 style); for two,
/// a contour map of one mode's decay rate with the optimizer's optimum marked when given.
/// Frequency-locked points are drawn as open symbols (crosses on the map).

#include <string>
#include <vector>

#include "rotorsens/io/json_reader.hpp"

namespace rotorsens::io {

struct PlotOptions {
  std::string directory;      ///< where the PNGs (and their .dat/.gp sources) go
  std::string contour_mode = "lag";  ///< label of the mode mapped on a two-parameter study
  const Json* optimum = nullptr;     ///< an `optimize` result.json: its optimum is marked
};

/// Writes the figures of `summary` (a sweep.json); returns the PNG paths. Throws
/// std::runtime_error when gnuplot is missing or fails, SpecError when the summary is not a
/// study's or the optimum does not have the study's two parameters.
std::vector<std::string> plotSweep(const Json& summary, const PlotOptions& options);

}  // namespace rotorsens::io
