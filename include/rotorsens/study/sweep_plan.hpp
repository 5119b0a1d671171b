#pragma once
/// \file sweep_plan.hpp
/// The points of a design-space study: a grid (Cartesian product of per-parameter values), an
/// explicit list of points, or a Latin hypercube over parameter ranges. Points are numbered; the
/// number is what a resumed study uses to know which points are done.

#include <cstdint>
#include <string>
#include <vector>

#include "rotorsens/types.hpp"

namespace rotorsens::study {

/// One swept parameter: its values (grid) or its range (Latin hypercube, and the normalization
/// of distances for mode tracking).
struct SweepAxis {
  std::string name;
  std::vector<double> values;  ///< grid values (empty for a Latin hypercube)
  double lower = 0, upper = 0;
};

/// How the points were laid out.
enum class SweepDesign {
  Grid,            ///< the Cartesian product of the axes' values, row-major (last axis fastest)
  Points,          ///< an explicit list
  LatinHypercube,  ///< one point per stratum of every axis range
};

/// "grid", "points", "latin_hypercube" (the spec's names).
const char* sweepDesignName(SweepDesign design);

struct SweepPlan {
  std::vector<SweepAxis> axes;
  std::vector<Vector> points;  ///< points[i](a) = value of axes[a] at point i
  SweepDesign design = SweepDesign::Points;
};

/// The Cartesian product of the axes' values, last axis fastest.
SweepPlan gridPlan(std::vector<SweepAxis> axes);

/// Explicit points (each of dimension axes.size()); the axes' ranges are set from the points.
SweepPlan listPlan(std::vector<SweepAxis> axes, std::vector<Vector> points);

/// `samples` points, one in each of `samples` equal strata of every axis range, strata paired at
/// random (seeded: the same seed gives the same points on every machine), each at its stratum's
/// centre so that the design is reproducible and symmetric.
SweepPlan latinHypercubePlan(std::vector<SweepAxis> axes, int samples, std::uint64_t seed);

/// The tree along which modes are tracked: parent[i] = the nearest earlier-connected point
/// (Prim's minimum spanning tree over `usable` points, distances in axis-range units, rooted at
/// `root`, or at the first usable point when `root` < 0; parent of the root and of unusable points
/// = −1; O(n²)). A complete grid (every point usable) links grid neighbours directly instead, in
/// O(n): each point to its neighbour one step towards the root along the last axis where their
/// grid indices differ (so from a root at the first point: to its predecessor along the last
/// axis, a line's first point to the previous line's). `order` receives the points in the order
/// they join the tree, so a parent always precedes its children.
std::vector<int> trackingTree(const SweepPlan& plan, const std::vector<bool>& usable, std::vector<int>* order,
                              int root = -1);

}  // namespace rotorsens::study
