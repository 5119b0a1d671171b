#include "rotorsens/damping_ratio.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotorsens {

double exponentResolution(const FloquetAnalysis& analysis, int k) {
  const FloquetMode& mode = analysis.modes[k];
  if (!std::isfinite(mode.condition_number)) return std::numeric_limits<double>::infinity();
  double scale = kTwoPi / analysis.period;
  for (const FloquetMode& m : analysis.modes)
    if (std::isfinite(std::abs(m.exponent))) scale = std::max(scale, std::abs(m.exponent));
  const double tolerance = std::max(analysis.integrator.relative_tolerance, std::numeric_limits<double>::epsilon());
  double growth = 1.0;  // ‖Φ(T)‖ / |Λ_k|: the error of Φ(T) relative to this multiplier
  if (analysis.monodromy.size() > 0 && std::abs(mode.multiplier) > 0)
    growth = std::max(growth, analysis.monodromy.norm() / std::abs(mode.multiplier));
  // A segmented analysis (docs/models.md N-7) never integrates Φ(T): each segment G_s starts from
  // Φ = I and the cyclic matrix's roots z_k (z_k^m = Λ_k) are resolved relative to the segments'
  // own size, so λ_k = (m/T) ln z_k is off by κ_k·r·s·‖G‖/|z_k|, about the m-th root of the
  // one-pass growth. Without the root a heavily damped root that the segments resolve (the
  // hover blade's −6.05 at γ = 50, exact to 1e-11) read as zero: damping ratio null.
  if (analysis.diagnostics.segments > 1) growth = std::pow(growth, 1.0 / analysis.diagnostics.segments);
  return mode.condition_number * tolerance * scale * growth;
}

double dampingRatio(const FloquetAnalysis& analysis, int k) {
  const Complex lambda = analysis.modes[k].exponent;
  if (!(std::abs(lambda) > exponentResolution(analysis, k))) return std::numeric_limits<double>::quiet_NaN();
  return -lambda.real() / std::abs(lambda);
}

}  // namespace rotorsens
