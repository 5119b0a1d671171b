#pragma once
/// \file integrand_feature.hpp
/// Where a periodic system's A(ψ) has a sharp but analytic feature: a pair of complex
/// singularities at ψ ≈ centre ± i·width close to the real axis (a blade section crossing into
/// or out of reverse flow with small U_P, docs/models.md N-5). The adaptive panels of Eq. 24 and
/// of the eigenvector derivatives start with a break at each centre and integrate the panels
/// beside it in the variable s of ψ = centre + width·sinh(s), in which the singularities sit at
/// s = ±iπ/2 whatever the width (panel_map.hpp). A hint for cost only: the panels' error
/// control is the same with or without it.

namespace rotorsens {

struct IntegrandFeature {
  double centre;  ///< azimuth of the feature, in [0, T)
  double width;   ///< > 0: the singularities' distance from the real axis, in ψ
};

}  // namespace rotorsens
