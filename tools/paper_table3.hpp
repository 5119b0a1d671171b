#pragma once
// The paper's Table 3: roots of the forward-flight rotor at seven advance ratios (shared by the
// report tools that set our numbers beside it).

#include <cmath>

namespace rotorsens::paper {

constexpr int kTable3Rows = 7;
constexpr double kTable3AdvanceRatios[kTable3Rows] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55};
/// Per row: (flap re, im), (pitch re, im), (lag re, im), per rev.
constexpr double kTable3[kTable3Rows][6] = {{-0.3705, 1.0770, -0.2284, 3.1680, -0.03005, 0.6798},
                                            {-0.3715, 1.1070, -0.2283, 3.1670, -0.02916, 0.6847},
                                            {-0.3691, 1.1410, -0.2282, 3.1670, -0.03166, 0.6826},
                                            {-0.3642, 1.1750, -0.2282, 3.1680, -0.03659, 0.6772},
                                            {-0.3572, 1.2100, -0.2282, 3.1680, -0.04355, 0.6711},
                                            {-0.3502, 1.2430, -0.2281, 3.1680, -0.05070, 0.6672},
                                            {-0.3482, 1.2570, -0.2280, 3.1680, -0.05271, 0.6672}};
constexpr const char* kTable3Labels[3] = {"flap", "pitch", "lag"};

/// Relative difference |f/f_paper − 1| of our frequency f (per rev) from the paper's, with f taken on
/// the branch nearest the paper's: a Floquet frequency is defined only up to whole harmonics (Eq. 11),
/// and an analysis reports the dominant-harmonic branch (e.g. a flap root locked on 1 per rev reported
/// at 3 per rev), which is no difference of the root.
inline double frequencyDifference(double ours, double paper) {
  const double nearest = ours + std::round(paper - ours);
  return std::abs(nearest / paper - 1);
}

}  // namespace rotorsens::paper
