#pragma once
/// \file damping_ratio.hpp
/// A mode's damping ratio −Re λ/|λ|, and where it is undefined: a root that is zero to the
/// accuracy of the integration of Φ(T) has no direction in the complex plane, only round-off
/// (the free body's zero roots of rotor_body_hover gave −1, +1 or 0/0 by the sign of 1e-16).

#include "rotorsens/floquet.hpp"

namespace rotorsens {

/// The smallest |λ_k| the analysis resolves for mode k: below it λ_k is zero to the integration's
/// accuracy. CVODES keeps each step's error within the relative tolerance r of the solution, so
/// over the period Φ(T) is off by about r·s·T·‖Φ(T)‖ (Frobenius), with s the exponent scale (the fastest rate
/// the steps follow: max(2π/T, max_j |λ_j|), at least one per rev). The simple multiplier Λ_k
/// moves by κ_k times that (κ_k its condition number) and λ_k = ln Λ_k / T by that over |Λ_k| T:
///   resolution = κ_k · r · s · max(1, ‖Φ(T)‖ / |Λ_k|),
/// r no finer than the double precision ε; for an analysis in m segments (N-7), each integrated
/// from Φ = I, the growth factor is its m-th root (the segments' ratio, which resolves the root).
/// Infinite where κ_k is not finite (a defective root).
double exponentResolution(const FloquetAnalysis& analysis, int k);

/// −Re λ_k / |λ_k| on the analysis's branch, NaN (written null) where |λ_k| ≤ exponentResolution:
/// the ratio of a root that is zero to the integration's accuracy is undefined.
double dampingRatio(const FloquetAnalysis& analysis, int k);

}  // namespace rotorsens
