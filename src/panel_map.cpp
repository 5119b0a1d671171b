#include "rotorsens/panel_map.hpp"

#include <algorithm>

namespace rotorsens {

std::pair<PanelMap, PanelMap> PanelMap::bisect() const {
  PanelMap left = *this, right = *this;
  // A plain panel's middle as the equal-start quadrature always took it (0.5(a + b)).
  const double s_middle = 0.5 * (s_begin + s_end);
  const double psi_middle = mapped() ? psi(s_middle) : s_middle;
  left.s_end = right.s_begin = s_middle;
  left.end = right.begin = psi_middle;
  return {left, right};
}

PanelMap plainPanel(double begin, double end) { return PanelMap{begin, end, begin, end}; }

PanelMap panelBeside(const IntegrandFeature& feature, double begin, double end) {
  PanelMap panel{begin, end, 0.0, 0.0, feature.centre, feature.width};
  if (begin == feature.centre) panel.s_end = std::asinh((end - feature.centre) / feature.width);
  else panel.s_begin = -std::asinh((feature.centre - begin) / feature.width);
  return panel;
}

std::vector<PanelMap> startingPanels(double T, int equal, int equal_with_features,
                                     std::vector<IntegrandFeature> features) {
  // Centres in [0, T), finite, with a positive width; one feature per azimuth (the narrowest).
  for (auto& f : features) {
    f.centre = std::fmod(f.centre, T);
    if (f.centre < 0) f.centre += T;
  }
  features.erase(std::remove_if(features.begin(), features.end(),
                                [T](const IntegrandFeature& f) {
                                  return !(std::isfinite(f.centre) && f.width > 0 && std::isfinite(f.width)) ||
                                         f.centre <= 0.0 || f.centre >= T;
                                }),
                 features.end());
  std::sort(features.begin(), features.end(), [](const auto& a, const auto& b) {
    return a.centre < b.centre || (a.centre == b.centre && a.width < b.width);
  });
  features.erase(std::unique(features.begin(), features.end(),
                             [](const auto& a, const auto& b) { return a.centre == b.centre; }),
                 features.end());
  std::vector<PanelMap> panels;
  if (features.empty()) {
    for (int p = 0; p < equal; ++p) panels.push_back(plainPanel(T * p / equal, T * (p + 1) / equal));
    return panels;
  }
  // The grid, less its points within a quarter panel of a centre (no sliver beside a centre). Half
  // a panel (each centre taking its nearest grid point's place) started with fewer panels but
  // cost more nodes in all (docs/models.md N-5).
  const double spacing = T / equal_with_features;
  struct Break {
    double psi;
    int feature;  // -1: a grid point
  };
  std::vector<Break> breaks;
  for (int p = 0; p <= equal_with_features; ++p) {
    const double psi = p == equal_with_features ? T : T * p / equal_with_features;
    const bool near = std::any_of(features.begin(), features.end(), [&](const IntegrandFeature& f) {
      return std::abs(f.centre - psi) < 0.25 * spacing;
    });
    if (!near || p == 0 || p == equal_with_features) breaks.push_back({psi, -1});
  }
  for (size_t f = 0; f < features.size(); ++f) breaks.push_back({features[f].centre, static_cast<int>(f)});
  std::sort(breaks.begin(), breaks.end(), [](const Break& a, const Break& b) { return a.psi < b.psi; });
  for (size_t i = 0; i + 1 < breaks.size(); ++i) {
    const Break &a = breaks[i], &b = breaks[i + 1];
    if (!(b.psi > a.psi)) continue;
    if (a.feature >= 0 && b.feature >= 0) {
      const double middle = 0.5 * (a.psi + b.psi);
      panels.push_back(panelBeside(features[a.feature], a.psi, middle));
      panels.push_back(panelBeside(features[b.feature], middle, b.psi));
    } else if (a.feature >= 0) {
      panels.push_back(panelBeside(features[a.feature], a.psi, b.psi));
    } else if (b.feature >= 0) {
      panels.push_back(panelBeside(features[b.feature], a.psi, b.psi));
    } else {
      panels.push_back(plainPanel(a.psi, b.psi));
    }
  }
  return panels;
}

}  // namespace rotorsens
