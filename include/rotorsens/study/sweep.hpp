#pragma once
/// \file sweep.hpp
/// Running a design-space study: at every point of a SweepPlan, build the model (re-trimming the
/// forward-flight rotor), run the Floquet analysis and the requested sensitivities. Points run in
/// parallel, each from a fresh copy of the model (a cold trim), so a point's numbers do not depend
/// on which points ran before it: a resumed study equals an uninterrupted one, and a point equals
/// a single `analyze` of it. A point that fails is recorded with its reason; the others go on.

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rotorsens/analysis.hpp"
#include "rotorsens/design/design_problem.hpp"
#include "rotorsens/study/sweep_plan.hpp"

namespace rotorsens::study {

/// One mode at one point, as the analysis there gave it (labels and branch are the point's own;
/// mode_tracking.hpp connects them across points).
struct SweepMode {
  Complex exponent;
  Complex multiplier;
  std::string label;
  bool real_multiplier = false;  ///< Λ real: Im λ locked to a multiple of 1/2 per rev
  bool locked = false;           ///< real multiplier or in a locked pair (Eq. 27a singular)
  ComplexVector shape;           ///< the unit eigenvector s_k of Φ(T) (for eigenvector overlap)
  /// As `analyze` gives them (docs/models.md N-8): above the eigenvector-range limit the analytic
  /// methods are refused and finite differences write this mode's derivatives null.
  double periodic_condition_number = NAN;
  double eigenvector_range = NAN;
  /// |u_m*| / Σ|u_m| of the principal eigenvector (FloquetMode::dominant_harmonic_fraction): above
  /// 1/2 one harmonic outweighs all the others and the dominant branch of the point is unambiguous
  /// (the tracking prefers it between otherwise equal candidates). NaN when not known (a journal
  /// written before it was recorded).
  double dominant_harmonic_fraction = NAN;
  /// A member of a defective repeated root (defectiveClusters): its derivatives, where written
  /// (docs/models.md D-7), are a set shared by the cluster's modes, in an arbitrary order, so the
  /// tracking does not take this mode's own as its slope.
  bool defective = false;
  /// dampingRatio at the point (damping_ratio.hpp): NaN where the root is zero to the
  /// integration's accuracy and the ratio undefined; also NaN when not known (a journal written
  /// before it was recorded: `damping_ratio_known` false).
  double damping_ratio = NAN;
  bool damping_ratio_known = false;
};

/// One method's exponent derivatives at a point: d_exponent(mode, parameter), or why not.
struct SweepMethodResult {
  SensitivityMethod method;
  bool ok = false;
  std::string error;
  ComplexMatrix d_exponent;
  std::vector<std::string> notes;  ///< the method's notes (why a derivative is null), as `analyze`'s
};

/// The trim at a point of the trimmed rotor.
struct SweepTrim {
  bool converged = false;
  std::string reason;
  int iterations = 0;
  double collective = 0, cosine_cyclic = 0, sine_cyclic = 0, inflow_ratio = 0;
};

struct SweepPointResult {
  int index = 0;
  Vector values;                ///< the axes' values at the point
  bool ok = false;
  std::string failure;          ///< why the point has no analysis (trim, integrator), when !ok
  std::vector<SweepMode> modes;
  std::vector<SweepMethodResult> methods;
  std::optional<SweepTrim> trim;
  double max_condition_number = 0;
  long rhs_evaluations = 0;
  /// FloquetAnalysis::notes at the point (analyze's floquet.notes): the model's caveats at its
  /// parameters, e.g. the forward-flight rotor above its adequate advance ratio.
  std::vector<std::string> floquet_notes;
};

struct SweepRequest {
  std::shared_ptr<const design::DesignModel> model;  ///< copied for every point
  SweepPlan plan;
  AnalysisRequest analysis;     ///< its parameters include every axis (the tracking uses them)
  int threads = 0;              ///< 0: all cores
  double period = kTwoPi;       ///< of the model (exponents are defined modulo i·2π/period)
};

/// Analyses one point (never throws: failures are recorded in the result).
SweepPointResult analyzeSweepPoint(const SweepRequest& request, int index);

/// Called once per finished point, one call at a time (from the worker threads).
using PointCallback = std::function<void(const SweepPointResult&)>;

/// Analyses every point with !done[i], in parallel, calling `finished` as each completes. Stops
/// taking new points once `*stop` is true (points already running finish). Returns the results
/// of the points it ran, by point index.
std::vector<SweepPointResult> runSweep(const SweepRequest& request, const std::vector<bool>& done,
                                       const PointCallback& finished, const std::atomic<bool>* stop = nullptr);

}  // namespace rotorsens::study
