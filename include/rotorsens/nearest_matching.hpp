#pragma once
/// \file nearest_matching.hpp
/// One-to-one matching of modes: greedy, nearest pair first (how modes of two analyses, or the ±h
/// roots of a repeated cluster in finite differences, are put in correspondence), and by least
/// total cost (how a sweep's tracks take the roots of the next point, whose costs are measured in
/// each track's own units and so are not comparable pair by pair).

#include <algorithm>
#include <cmath>
#include <limits>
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

/// match[a] = b for rows a = 0..n−1 of `cost` (n × m): the one-to-one assignment of least total
/// cost, by shortest augmenting paths with row and column potentials (Kuhn–Munkres), in O(n²m);
/// with more rows than columns, n − m rows stay −1. A non-finite cost is taken as larger than n
/// times every finite one (a pair used only where no assignment avoids it).
inline std::vector<int> matchLeastTotal(std::vector<std::vector<double>> cost) {
  const int n = static_cast<int>(cost.size());
  const int m = n > 0 ? static_cast<int>(cost[0].size()) : 0;
  if (n > m) {  // assign the columns to rows instead
    std::vector<std::vector<double>> transposed(m, std::vector<double>(n));
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < m; ++b) transposed[b][a] = cost[a][b];
    const std::vector<int> row_of_column = matchLeastTotal(std::move(transposed));
    std::vector<int> match(n, -1);
    for (int b = 0; b < m; ++b)
      if (row_of_column[b] >= 0) match[row_of_column[b]] = b;
    return match;
  }
  double largest = 0;
  for (const auto& row : cost)
    for (double c : row)
      if (std::isfinite(c)) largest = std::max(largest, std::abs(c));
  const double forbidden = (largest + 1) * (n + 1) * 4;
  for (auto& row : cost)
    for (double& c : row)
      if (!std::isfinite(c)) c = forbidden;
  const double inf = std::numeric_limits<double>::infinity();
  // Column 0 is a virtual start; row_of[j] is the row (1-based, 0: none) assigned to column j.
  std::vector<double> row_potential(n + 1, 0.0), column_potential(m + 1, 0.0);
  std::vector<int> row_of(m + 1, 0), previous(m + 1, 0);
  for (int row = 1; row <= n; ++row) {
    row_of[0] = row;
    int column = 0;
    std::vector<double> reduced(m + 1, inf);
    std::vector<bool> visited(m + 1, false);
    do {  // grow the tree of alternating paths from `row` until it reaches a free column
      visited[column] = true;
      const int from = row_of[column];
      double delta = inf;
      int nearest = 0;
      for (int j = 1; j <= m; ++j) {
        if (visited[j]) continue;
        const double slack = cost[from - 1][j - 1] - row_potential[from] - column_potential[j];
        if (slack < reduced[j]) reduced[j] = slack, previous[j] = column;
        if (reduced[j] < delta) delta = reduced[j], nearest = j;
      }
      for (int j = 0; j <= m; ++j) {
        if (visited[j]) {
          row_potential[row_of[j]] += delta;
          column_potential[j] -= delta;
        } else {
          reduced[j] -= delta;
        }
      }
      column = nearest;
    } while (row_of[column] != 0);
    do {  // flip the path's assignments back to the start
      const int before = previous[column];
      row_of[column] = row_of[before];
      column = before;
    } while (column != 0);
  }
  std::vector<int> match(n, -1);
  for (int j = 1; j <= m; ++j)
    if (row_of[j] > 0) match[row_of[j] - 1] = j - 1;
  return match;
}

}  // namespace rotorsens
