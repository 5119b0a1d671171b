#include "rotorsens/study/mode_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "rotorsens/floquet.hpp"

namespace rotorsens::study {
namespace {

// The first method with derivatives at the point, or null.
const SweepMethodResult* predictor(const SweepPointResult& point) {
  for (const auto& method : point.methods)
    if (method.ok && method.d_exponent.rows() == static_cast<Eigen::Index>(point.modes.size())) return &method;
  return nullptr;
}

// Moves the tracks from point `from` to its neighbour `to`.
std::vector<TrackedMode> followTracks(const std::vector<TrackedMode>& tracked, const SweepPointResult& from,
                                      const SweepPointResult& to, const std::vector<int>& axis_columns, double period) {
  const int tracks = static_cast<int>(tracked.size());
  const int candidates = static_cast<int>(to.modes.size());
  const double harmonic = kTwoPi / period;
  const SweepMethodResult* derivatives = predictor(from);
  const Vector step = to.values - from.values;
  std::vector<Complex> prediction(tracks);
  std::vector<double> scale(tracks);
  for (int t = 0; t < tracks; ++t) {
    const TrackedMode& m = tracked[t];
    Complex change = 0;
    if (derivatives)
      for (Eigen::Index a = 0; a < step.size(); ++a) {
        const Complex d = derivatives->d_exponent(m.mode, axis_columns[a]);
        if (std::isfinite(d.real()) && std::isfinite(d.imag())) change += d * step(a);
      }
    if (!std::isfinite(change.real()) || !std::isfinite(change.imag())) change = 0;  // no usable prediction
    prediction[t] = m.exponent + change;
    // Distances are measured in units of the predicted move: a first-order prediction misses by
    // O(Δp²), a wrong mode by the gap between roots.
    scale[t] = std::abs(change) + 1e-9 * (1 + std::abs(m.exponent));
  }
  std::vector<std::tuple<double, int, int>> pairs;
  for (int t = 0; t < tracks; ++t) {
    const ComplexVector& shape = from.modes[tracked[t].mode].shape;
    for (int j = 0; j < candidates; ++j) {
      const double distance = distanceModuloHarmonics(prediction[t], to.modes[j].exponent, period);
      const double overlap = shape.size() == to.modes[j].shape.size() ? std::abs(shape.dot(to.modes[j].shape)) : 0.0;
      const double cost = distance / scale[t] + (1 - std::min(overlap, 1.0));
      pairs.emplace_back(std::isfinite(cost) ? cost : INFINITY, t, j);  // a NaN would break the sort
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<TrackedMode> out(tracks);
  std::vector<bool> track_done(tracks, false), mode_taken(candidates, false);
  for (const auto& [cost, t, j] : pairs) {
    if (track_done[t] || mode_taken[j]) continue;
    track_done[t] = mode_taken[j] = true;
    const Complex lambda = to.modes[j].exponent;
    const int m = static_cast<int>(std::lround((prediction[t].imag() - lambda.imag()) / harmonic));
    out[t] = {j, lambda + Complex(0, m * harmonic), m, to.modes[j].locked};
  }
  return out;
}

}  // namespace

ModeTracks trackModes(const SweepPlan& plan, const std::vector<SweepPointResult>& points,
                      const std::vector<int>& axis_columns, double period) {
  const int n = static_cast<int>(plan.points.size());
  ModeTracks out;
  out.at.resize(n);
  std::vector<bool> usable(n, false);
  for (int i = 0; i < n && i < static_cast<int>(points.size()); ++i)
    usable[i] = points[i].ok && points[i].index == i && !points[i].modes.empty();
  std::vector<int> order;
  out.parent = trackingTree(plan, usable, &order);
  if (order.empty()) return out;

  const SweepPointResult& root = points[order.front()];
  for (size_t k = 0; k < root.modes.size(); ++k) {
    out.labels.push_back(root.modes[k].label);
    out.at[order.front()].push_back({static_cast<int>(k), root.modes[k].exponent, 0, root.modes[k].locked});
  }
  for (size_t o = 1; o < order.size(); ++o) {
    const int i = order[o], p = out.parent[i];
    out.at[i] = followTracks(out.at[p], points[p], points[i], axis_columns, period);
  }

  // Locked regions: connected components of locked points in the tracking tree, per track.
  for (size_t t = 0; t < out.labels.size(); ++t) {
    std::vector<int> region_of(n, -1);
    const size_t first = out.locked_regions.size();
    for (int i : order) {
      if (!out.at[i][t].locked) continue;
      const int p = out.parent[i];
      if (p >= 0 && region_of[p] >= 0) {
        region_of[i] = region_of[p];
      } else {
        region_of[i] = static_cast<int>(out.locked_regions.size());
        out.locked_regions.push_back({static_cast<int>(t), {}, plan.points[i], plan.points[i]});
      }
      LockedRegion& region = out.locked_regions[region_of[i]];
      region.points.push_back(i);
      region.lower = region.lower.cwiseMin(plan.points[i]);
      region.upper = region.upper.cwiseMax(plan.points[i]);
    }
    for (size_t r = first; r < out.locked_regions.size(); ++r)
      std::sort(out.locked_regions[r].points.begin(), out.locked_regions[r].points.end());
  }
  return out;
}

}  // namespace rotorsens::study
