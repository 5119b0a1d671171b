#pragma once
/// \file gauss_legendre.hpp
/// Gauss–Legendre nodes and weights on [−1, 1]: the span integrals of the blade model (FF-13) and
/// the adaptive panels of Eq. 24 (docs/models.md N-5) use them.

#include <cmath>

namespace rotorsens {

/// The N-point rule, computed once in double (Newton's method on the Legendre polynomial P_N).
template <int N>
struct GaussLegendreRule {
  static constexpr int size = N;
  double node[N];
  double weight[N];
  GaussLegendreRule() {
    const double pi = 3.14159265358979323846;
    for (int i = 0; i < N; ++i) {
      double t = std::cos(pi * (i + 0.75) / (N + 0.5));
      double derivative = 1.0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p_previous = 1.0, p_current = t;
        for (int k = 2; k <= N; ++k) {
          const double p_next = ((2.0 * k - 1.0) * t * p_current - (k - 1.0) * p_previous) / k;
          p_previous = p_current;
          p_current = p_next;
        }
        derivative = N * (t * p_current - p_previous) / (t * t - 1.0);
        const double step = p_current / derivative;
        t -= step;
        if (std::abs(step) < 1e-16) break;
      }
      node[i] = t;
      weight[i] = 2.0 / ((1.0 - t * t) * derivative * derivative);
    }
  }
};

template <int N>
const GaussLegendreRule<N>& gaussLegendre() {
  static const GaussLegendreRule<N> rule;
  return rule;
}

}  // namespace rotorsens
