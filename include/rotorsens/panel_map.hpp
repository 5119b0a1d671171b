#pragma once
/// \file panel_map.hpp
/// The panels of the adaptive Gauss–Kronrod quadratures over one period (Eq. 24 and the
/// eigenvector derivatives, docs/models.md N-5, N-6). A panel is the image of an interval
/// [s_begin, s_end] under ψ(s) = s, or, beside a feature of the integrand (integrand_feature.hpp),
/// under ψ(s) = c + w·sinh(s): a pair of singularities at c ± iw lies at s = ±iπ/2 for every w
/// (sinh(±iπ/2) = ±i), so a Gauss rule in s converges at a rate that does not depend on how
/// narrow the feature is, where in ψ it needs panels of width ~w. A panel is bisected in s, which
/// grades the panels towards the feature's centre.

#include <cmath>
#include <utility>
#include <vector>

#include "rotorsens/integrand_feature.hpp"

namespace rotorsens {

struct PanelMap {
  double begin, end;      ///< ψ at s_begin and s_end (stored, so that neighbours share them exactly)
  double s_begin, s_end;  ///< the panel in the variable its rule is applied in
  double centre = 0.0;    ///< c
  double width = 0.0;     ///< w; 0: the identity ψ = s

  bool mapped() const { return width > 0.0; }
  double psi(double s) const { return mapped() ? centre + width * std::sinh(s) : s; }
  /// dψ/ds.
  double jacobian(double s) const { return mapped() ? width * std::cosh(s) : 1.0; }
  /// s(ψ), the inverse map.
  double toS(double psi) const { return mapped() ? std::asinh((psi - centre) / width) : psi; }
  /// The two halves in s; they share the middle's ψ.
  std::pair<PanelMap, PanelMap> bisect() const;
};

/// [begin, end] with ψ = s.
PanelMap plainPanel(double begin, double end);
/// [begin, end] with ψ = c + w·sinh(s); one of begin, end is the feature's centre c.
PanelMap panelBeside(const IntegrandFeature& feature, double begin, double end);

/// The panels the adaptive quadratures start from over [0, T]: `equal` equal panels, or with
/// features, breaks at every feature's centre (centres taken modulo T, one per azimuth) in a grid of
/// `equal_with_features` equal panels whose points within a quarter panel of a centre are dropped;
/// the panels beside a centre are mapped by its sinh (two centres with no grid point between them
/// split their interval at its middle). Without features, exactly the `equal` equal panels.
std::vector<PanelMap> startingPanels(double T, int equal, int equal_with_features,
                                     std::vector<IntegrandFeature> features);

}  // namespace rotorsens
