#include "rotorsens/study/sweep_plan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace rotorsens::study {

SweepPlan gridPlan(std::vector<SweepAxis> axes) {
  SweepPlan plan;
  plan.design = SweepDesign::Grid;
  size_t count = axes.empty() ? 0 : 1;
  for (auto& axis : axes) {
    count *= axis.values.size();
    if (!axis.values.empty()) {
      axis.lower = *std::min_element(axis.values.begin(), axis.values.end());
      axis.upper = *std::max_element(axis.values.begin(), axis.values.end());
    }
  }
  const int dims = static_cast<int>(axes.size());
  for (size_t i = 0; i < count; ++i) {
    Vector point(dims);
    size_t rest = i;
    for (int a = dims - 1; a >= 0; --a) {
      const size_t n = axes[a].values.size();
      point(a) = axes[a].values[rest % n];
      rest /= n;
    }
    plan.points.push_back(point);
  }
  plan.axes = std::move(axes);
  return plan;
}

SweepPlan listPlan(std::vector<SweepAxis> axes, std::vector<Vector> points) {
  for (size_t a = 0; a < axes.size(); ++a) {
    axes[a].lower = std::numeric_limits<double>::infinity();
    axes[a].upper = -std::numeric_limits<double>::infinity();
    for (const auto& p : points) {
      axes[a].lower = std::min(axes[a].lower, p(a));
      axes[a].upper = std::max(axes[a].upper, p(a));
    }
  }
  SweepPlan plan;
  plan.axes = std::move(axes);
  plan.points = std::move(points);
  return plan;
}

SweepPlan latinHypercubePlan(std::vector<SweepAxis> axes, int samples, std::uint64_t seed) {
  // std::mt19937_64's sequence is fixed by the standard; the distributions of <random> are not,
  // so the shuffle below draws its indices from the raw sequence.
  std::mt19937_64 generator(seed);
  const int dims = static_cast<int>(axes.size());
  std::vector<Vector> points(samples, Vector(dims));
  for (int a = 0; a < dims; ++a) {
    std::vector<int> strata(samples);
    for (int i = 0; i < samples; ++i) strata[i] = i;
    for (int i = samples - 1; i > 0; --i) std::swap(strata[i], strata[generator() % static_cast<std::uint64_t>(i + 1)]);
    for (int i = 0; i < samples; ++i)
      points[i](a) = axes[a].lower + (axes[a].upper - axes[a].lower) * (strata[i] + 0.5) / samples;
  }
  SweepPlan plan;
  plan.axes = std::move(axes);
  plan.points = std::move(points);
  plan.design = SweepDesign::LatinHypercube;
  return plan;
}

const char* sweepDesignName(SweepDesign design) {
  switch (design) {
    case SweepDesign::Grid: return "grid";
    case SweepDesign::Points: return "points";
    case SweepDesign::LatinHypercube: return "latin_hypercube";
  }
  return "?";
}

namespace {

// A complete grid: each point hangs on its neighbour one step towards the root along the last
// axis where their grid indices differ (from the first point: its predecessor along the last
// axis, the first point of a line on the first point of the previous line). Linear in the points.
std::vector<int> gridTree(const SweepPlan& plan, int root, std::vector<int>* order) {
  const int n = static_cast<int>(plan.points.size());
  const int dims = static_cast<int>(plan.axes.size());
  std::vector<int> parent(n, -1);
  std::vector<int> stride(dims, 1);
  for (int a = dims - 2; a >= 0; --a) stride[a] = stride[a + 1] * static_cast<int>(plan.axes[a + 1].values.size());
  auto index = [&](int i, int a) { return (i / stride[a]) % static_cast<int>(plan.axes[a].values.size()); };
  std::vector<std::vector<int>> children(n);
  for (int i = 0; i < n; ++i)
    for (int a = dims - 1; a >= 0; --a) {
      const int here = index(i, a), there = index(root, a);
      if (here != there) {
        parent[i] = i + (here > there ? -stride[a] : stride[a]);
        children[parent[i]].push_back(i);
        break;
      }
    }
  if (order) {  // breadth first from the root: a parent before its children
    order->assign(1, root);
    for (size_t k = 0; k < order->size(); ++k)
      for (int child : children[(*order)[k]]) order->push_back(child);
  }
  return parent;
}

}  // namespace

std::vector<int> trackingTree(const SweepPlan& plan, const std::vector<bool>& usable, std::vector<int>* order,
                              int root) {
  const int n = static_cast<int>(plan.points.size());
  if (root >= n || (root >= 0 && !usable[root])) root = -1;
  if (plan.design == SweepDesign::Grid && std::all_of(usable.begin(), usable.end(), [](bool u) { return u; }) && n > 0)
    return gridTree(plan, root < 0 ? 0 : root, order);
  std::vector<int> parent(n, -1);
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  std::vector<bool> joined(n, false);
  Vector unit(plan.axes.size());
  for (size_t a = 0; a < plan.axes.size(); ++a) {
    const double range = plan.axes[a].upper - plan.axes[a].lower;
    unit(a) = range > 0 ? range : 1.0;
  }
  auto distance = [&](int i, int j) { return ((plan.points[i] - plan.points[j]).array() / unit.array()).matrix().norm(); };
  if (order) order->clear();
  int next = root;
  for (int i = 0; i < n && next < 0; ++i)
    if (usable[i]) next = i;
  while (next >= 0) {
    joined[next] = true;
    if (order) order->push_back(next);
    const int added = next;
    next = -1;
    for (int i = 0; i < n; ++i) {
      if (!usable[i] || joined[i]) continue;
      const double d = distance(added, i);
      if (d < best[i]) best[i] = d, parent[i] = added;
      if (next < 0 || best[i] < best[next]) next = i;  // ties: the lowest index
    }
  }
  return parent;
}

}  // namespace rotorsens::study
