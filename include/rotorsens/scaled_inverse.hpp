#pragma once

#include "rotorsens/types.hpp"

namespace rotorsens {

/// The inverse of a segment's Floquet form F = Φ(σ_s)S (N-7), whose columns carry the modes'
/// growth e^{λ_kσ_s}: 1e-160 for λ = −59.5 at σ_s = 3.7 beside O(1). Its columns are brought to
/// unit largest entry before the LU and the inverse's rows scaled back, F⁻¹ = D⁻¹(FD⁻¹)⁻¹: inverted as it
/// is, the complex LU divides by |pivot|², which underflows below 1e-154, and V = U^(−T) was NaN
/// from there on (the constant oscillator at ω = 100, ζ ≥ 0.6: the adjoint failed).
ComplexMatrix inverseOfScaledColumns(const ComplexMatrix& F);

}  // namespace rotorsens
