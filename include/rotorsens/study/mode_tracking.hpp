#pragma once
/// \file mode_tracking.hpp
/// Connecting the modes of neighbouring sweep points into tracks. Along the tracking tree
/// (sweep_plan.hpp) each mode of a point is predicted at its child to first order from our own
/// derivatives, λ + Σ (∂λ/∂p_a) Δp_a, and matched to the child's mode that is nearest that
/// prediction modulo i·2π/T (distance in units of the predicted step), with the eigenvector
/// overlap |s_parentᴴ s_child| breaking near-ties. The matched exponent is moved to the integer
/// branch nearest the prediction, so Im λ is continuous along a track, and the track keeps the
/// label it has at the root. Crossings (predictions pass through each other) and veerings (the
/// eigenvalue curves turn away and the mode shapes exchange) are followed along the smooth
/// eigenvalue curves.

#include <string>
#include <vector>

#include "rotorsens/study/sweep.hpp"

namespace rotorsens::study {

/// A track at one point.
struct TrackedMode {
  int mode = -1;         ///< index of the mode in the point's analysis
  Complex exponent;      ///< on the branch continuous along the track
  int branch_shift = 0;  ///< m added to the point's exponent: exponent = λ + i m 2π/T
  bool locked = false;
};

/// A connected set of points where a track is frequency-locked.
struct LockedRegion {
  int track = 0;
  std::vector<int> points;
  Vector lower, upper;   ///< bounding box of the region on the axes
};

struct ModeTracks {
  std::vector<std::string> labels;         ///< per track: the root's label
  std::vector<int> parent;                 ///< tracking tree (−1: root or failed point)
  std::vector<std::vector<TrackedMode>> at;  ///< at[point][track]; empty for a failed point
  std::vector<LockedRegion> locked_regions;
};

/// Tracks over `points` (indexed by point number; failed or missing points are skipped and the
/// tree connects around them). `axis_columns[a]` is the column of axis a in the points'
/// d_exponent; the first method that succeeded at a point supplies the prediction.
ModeTracks trackModes(const SweepPlan& plan, const std::vector<SweepPointResult>& points,
                      const std::vector<int>& axis_columns, double period);

}  // namespace rotorsens::study
