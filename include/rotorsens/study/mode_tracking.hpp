#pragma once
/// \file mode_tracking.hpp
/// Connecting the modes of neighbouring sweep points into tracks (docs/result_format.md, "Mode
/// tracking"). The tracking tree (sweep_plan.hpp) is rooted at the point whose roots are best
/// separated: no frequency lock if possible, then the largest least distance between two roots
/// modulo i·2π/T, so that neither the order of the points nor a lock or crossing at the first
/// point decides the tracks. Along the tree each track is predicted at the child from the
/// derivatives, with the trapezoidal rule λ + Σ_a (∂λ/∂p_a|parent + ∂λ/∂p_a|candidate) Δp_a / 2
/// where both ends are unlocked (it misses the right root by O(Δp³) and rejects the mirror root
/// conj λ + i m 2π/T, whose derivative is the conjugate), to first order otherwise, and matched
/// to the child's modes by the assignment of least total cost (matchLeastTotal), a cost being the
/// distance of a mode from that prediction modulo i·2π/T in units of the track's own predicted
/// step, plus 1 − |s_parentᴴ s_child| (the eigenvector overlap) to break near-ties. The derivative of
/// a locked or defective root (real, or null) says nothing about where the frequency goes: out of
/// such a point the track is predicted with the derivative it had at its last unlocked point.
/// Where the two members of a pair leaving a lock are otherwise equally near (their distance and
/// overlap are equal by symmetry), the one on the point's own dominant branch (when one harmonic
/// outweighs the others) is preferred, then the one whose frequency moves on the way it moved
/// before the lock. The matched exponent is moved to the integer branch nearest the prediction, so
/// Im λ is continuous along a track. A track is labelled by the label most of its unlocked points
/// give it; changes of the point's label along it (veering, shapes exchanging) are listed.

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
  /// The stability margin of the track's label here: where the track's multiplier is real (a pair
  /// split into two real roots: overdamped, or locked at 0 or 1/2 per rev) the least damped real
  /// root of the point with the same label and the same sign of multiplier (as the optimizer's
  /// objective, design_evaluator.cpp), at the track's Im; elsewhere `exponent`.
  Complex least_damped;
};

/// A connected set of points where a track is frequency-locked.
struct LockedRegion {
  int track = 0;
  std::vector<int> points;
  Vector lower, upper;   ///< bounding box of the region on the axes
};

/// The point's own label of a track changes between `from_point` (the nearest unlocked point
/// towards the root) and `point` (unlocked): a veering, or the label passing between coupled roots.
struct LabelChange {
  int track = 0;
  int point = 0, from_point = 0;
  std::string from, to;
};

struct ModeTracks {
  std::vector<std::string> labels;         ///< per track: the label of most of its unlocked points, the tracks together taking the root point's labels (trackModes)
  int root = -1;                           ///< the point the tracking starts from
  std::vector<int> parent;                 ///< tracking tree (−1: root or failed point)
  std::vector<std::vector<TrackedMode>> at;  ///< at[point][track]; empty for a failed point
  std::vector<LockedRegion> locked_regions;
  std::vector<LabelChange> label_changes;  ///< in tracking order
};

/// Tracks over `points` (indexed by point number; failed or missing points are skipped and the
/// tree connects around them). `axis_columns[a]` is the column of axis a in the points'
/// d_exponent; the first method that succeeded at a point supplies the derivatives.
ModeTracks trackModes(const SweepPlan& plan, const std::vector<SweepPointResult>& points,
                      const std::vector<int>& axis_columns, double period);

}  // namespace rotorsens::study
