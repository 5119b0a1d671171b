#pragma once
/// \file nearest_matching.hpp
/// Greedy one-to-one matching, nearest pair first: how modes of two analyses (or the ±h roots of
/// a repeated cluster in finite differences) are put in correspondence.

#include <algorithm>
#include <tuple>
#include <vector>

namespace rotorsens {

/// match[a] = b for a, b in 0..n−1: the candidate pairs (distance(a, b), a, b) in increasing
/// distance (ties in order of a, then b), each a and each b taken once. `distance` returns any
/// ordered type (a pair gives a tie-breaker).
template <class Distance>
std::vector<int> matchNearest(int n, Distance&& distance) {
  using Cost = decltype(distance(0, 0));
  std::vector<std::tuple<Cost, int, int>> candidates;
  candidates.reserve(static_cast<size_t>(n) * n);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b) candidates.emplace_back(distance(a, b), a, b);
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& x, const auto& y) { return std::get<0>(x) < std::get<0>(y); });
  std::vector<int> match(n, -1);
  std::vector<bool> taken(n, false);
  for (const auto& [d, a, b] : candidates)
    if (match[a] < 0 && !taken[b]) match[a] = b, taken[b] = true;
  return match;
}

}  // namespace rotorsens
