#include "rotorsens/study/mode_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>

#include "rotorsens/floquet.hpp"
#include "rotorsens/nearest_matching.hpp"

namespace rotorsens::study {
namespace {

// Added to the cost (in units of the predicted step) of a candidate that a tie-break rule does not
// prefer. Far below the distance between different roots, far above round-off: it decides only
// between candidates that are otherwise equally near, as the two members of a pair leaving a lock.
constexpr double kTieBreak = 0.25;

// The first method with derivatives at the point, or null.
const SweepMethodResult* predictor(const SweepPointResult& point) {
  for (const auto& method : point.methods)
    if (method.ok && method.d_exponent.rows() == static_cast<Eigen::Index>(point.modes.size())) return &method;
  return nullptr;
}

// ∂λ/∂p_a of mode k along the axes (NaN where the point has none).
ComplexVector axisDerivatives(const SweepPointResult& point, int k, const std::vector<int>& axis_columns) {
  ComplexVector d = ComplexVector::Constant(axis_columns.size(), Complex(NAN, NAN));
  // A defective root's derivatives (docs/models.md D-7) are the cluster's set in an arbitrary
  // mode order: no mode's own (the hover rotor at ν_β = 1: a zero root given the leaving rate
  // took the leaving pair's track), so the track carries its slope through, as for a lock.
  if (k < static_cast<int>(point.modes.size()) && point.modes[k].defective) return d;
  if (const SweepMethodResult* method = predictor(point))
    for (size_t a = 0; a < axis_columns.size(); ++a) d(a) = method->d_exponent(k, axis_columns[a]);
  return d;
}

bool finite(Complex z) { return std::isfinite(z.real()) && std::isfinite(z.imag()); }

// Σ_a d_a Δp_a over the axes the step moves along; false when one of those derivatives is missing.
bool predictedChange(const ComplexVector& d, const Vector& step, Complex* change) {
  *change = 0;
  if (d.size() != step.size()) return false;
  for (Eigen::Index a = 0; a < step.size(); ++a) {
    if (step(a) == 0) continue;
    if (!finite(d(a))) return false;
    *change += d(a) * step(a);
  }
  return finite(*change);
}

bool allFinite(const ComplexVector& d) {
  for (Eigen::Index a = 0; a < d.size(); ++a)
    if (!finite(d(a))) return false;
  return true;
}

// What a track carries beyond the point it is at: its derivative at the last point where it was
// unlocked and had one. The derivative of a locked root is real (its frequency is pinned) and a
// defective root has none: neither says where the frequency goes when the track leaves.
struct TrackState {
  ComplexVector slope;
  bool has_slope = false;
};

// Moves the tracks from point `from` to its neighbour `to`.
std::vector<TrackedMode> followTracks(const std::vector<TrackedMode>& tracked, const std::vector<TrackState>& states,
                                      const SweepPointResult& from, const SweepPointResult& to,
                                      const std::vector<int>& axis_columns, double period,
                                      std::vector<TrackState>* next_states) {
  const int tracks = static_cast<int>(tracked.size());
  const int candidates = static_cast<int>(to.modes.size());
  const double harmonic = kTwoPi / period;
  const Vector step = to.values - from.values;
  std::vector<ComplexVector> candidate_slope(candidates);
  std::vector<bool> candidate_has(candidates);
  std::vector<Complex> candidate_change(candidates);
  for (int j = 0; j < candidates; ++j) {
    candidate_slope[j] = axisDerivatives(to, j, axis_columns);
    candidate_has[j] = predictedChange(candidate_slope[j], step, &candidate_change[j]);
  }
  std::vector<std::vector<double>> costs(tracks, std::vector<double>(candidates, INFINITY));
  std::vector<std::vector<int>> shift(tracks, std::vector<int>(candidates, 0));
  for (int t = 0; t < tracks; ++t) {
    const TrackedMode& m = tracked[t];
    const bool locked = from.modes[m.mode].locked;
    Complex own = 0, carried = 0;
    const bool has_own = predictedChange(axisDerivatives(from, m.mode, axis_columns), step, &own);
    const bool has_carried = states[t].has_slope && predictedChange(states[t].slope, step, &carried);
    const ComplexVector& shape = from.modes[m.mode].shape;
    for (int j = 0; j < candidates; ++j) {
      const bool stays_locked = locked && to.modes[j].locked;
      // The first-order step: the parent's own derivative if the track is unlocked there or stays
      // in the lock (a locked root's real derivative moves it along the lock), else the slope it
      // had before the lock (or the defective root).
      Complex first = 0;
      if (has_own && (!locked || stays_locked)) first = own;
      else if (has_carried) first = carried;
      else if (has_own) first = own;
      // Both ends unlocked with derivatives: the trapezoidal rule, O(Δp³). It measures the
      // candidate's own derivative too, which rejects the mirror root conj λ + i m 2π/T (its
      // derivative is the conjugate) that a first-order prediction can put nearer (D1b).
      Complex change = first;
      if (!locked && has_own && !to.modes[j].locked && candidate_has[j]) change = 0.5 * (own + candidate_change[j]);
      const Complex prediction = m.exponent + change;
      // Distances are measured in units of the track's own predicted move: the prediction misses by
      // a higher power of Δp, a wrong mode by the gap between roots. Not in units of the trapezoid
      // move, which holds the candidate's derivative: a root with a large one (the pitch root at the
      // flutter boundary, |dλ/d cg_offset| = 150) then looked near to every track, and the lag
      // track, whose own move was 0.003, took it at a cost of 1.9 against 3.3 for its own root.
      const double scale = std::abs(first) + 1e-9 * (1 + std::abs(m.exponent));
      int branch = 0;
      const double distance = distanceModuloHarmonics(prediction, to.modes[j].exponent, period, &branch);
      shift[t][j] = branch;
      const double overlap = shape.size() == to.modes[j].shape.size() ? std::abs(shape.dot(to.modes[j].shape)) : 0.0;
      double cost = distance / scale + (1 - std::min(overlap, 1.0));
      // Leaving a lock (or a defective root), the two members of the emerging pair, λ and the mirror
      // conj λ + i m 2π/T, are equally near the prediction and their shapes overlap the parent's
      // real one equally: first the point's own dominant branch decides where one harmonic
      // outweighs the others, then the frequency goes on the way it went before the lock.
      if ((locked || !has_own) && !to.modes[j].locked) {
        const double fraction = to.modes[j].dominant_harmonic_fraction;
        if (std::isfinite(fraction) && fraction > 0.5 && branch != 0) cost += kTieBreak;
        const double moved = to.modes[j].exponent.imag() + branch * harmonic - m.exponent.imag();
        if (has_carried && carried.imag() * moved < 0) cost += kTieBreak;
      }
      costs[t][j] = std::isfinite(cost) ? cost : INFINITY;  // a NaN compares with nothing
    }
  }
  // The assignment of least total cost. Each track's costs are in units of its own predicted move,
  // so they do not compare pair by pair: taking the cheapest pair first let a track entering a
  // lock, whose predicted move is large, take another mode's root at a cost below 1 and left that
  // mode's track the lock's far root at hundreds (a precone × cg_offset map at μ = 0.3 put the flap
  // root −1.65 + 0.5i on the lag track and the lag root on a flap track, four harmonics off).
  const std::vector<int> assigned = matchLeastTotal(costs);
  std::vector<TrackedMode> out(tracks);
  next_states->assign(states.begin(), states.end());
  for (int t = 0; t < tracks; ++t) {
    const int j = assigned[t];
    if (j < 0) continue;
    const int m = shift[t][j];
    const Complex lambda = to.modes[j].exponent + Complex(0, m * harmonic);
    out[t] = {j, lambda, m, to.modes[j].locked, lambda};
    if (!to.modes[j].locked && allFinite(candidate_slope[j])) (*next_states)[t] = {candidate_slope[j], true};
  }
  return out;
}

// The root of the tracking: a point where no root is locked if there is one (then fewest locked
// roots), whose unlocked roots are farthest apart modulo i·2π/T (away from crossings and locks);
// ties go to the smallest parameter values, so the root does not depend on how the points are
// numbered.
int trackingRoot(const std::vector<SweepPointResult>& points, const std::vector<bool>& usable, double period) {
  int best = -1, best_locked = 0;
  double best_separation = 0;
  for (size_t i = 0; i < usable.size(); ++i) {
    if (!usable[i]) continue;
    const auto& modes = points[i].modes;
    int locked = 0;
    double separation = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < modes.size(); ++j) {
      if (modes[j].locked) {
        ++locked;
        continue;
      }
      for (size_t k = j + 1; k < modes.size(); ++k)
        if (!modes[k].locked) separation = std::min(separation, distanceModuloHarmonics(modes[j].exponent, modes[k].exponent, period));
    }
    bool better = best < 0 || locked < best_locked || (locked == best_locked && separation > best_separation);
    if (!better && best >= 0 && locked == best_locked && separation == best_separation) {
      const Vector& a = points[i].values;
      const Vector& b = points[best].values;
      better = std::lexicographical_compare(a.data(), a.data() + a.size(), b.data(), b.data() + b.size());
    }
    if (better) best = static_cast<int>(i), best_locked = locked, best_separation = separation;
  }
  return best;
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
  out.root = trackingRoot(points, usable, period);
  out.parent = trackingTree(plan, usable, &order, out.root);
  if (order.empty()) return out;

  const SweepPointResult& root = points[order.front()];
  std::vector<std::vector<TrackState>> states(n);
  for (size_t k = 0; k < root.modes.size(); ++k) {
    const Complex z = root.modes[k].exponent;
    out.at[order.front()].push_back({static_cast<int>(k), z, 0, root.modes[k].locked, z});
    TrackState state{axisDerivatives(root, static_cast<int>(k), axis_columns), false};
    state.has_slope = !root.modes[k].locked && allFinite(state.slope);
    states[order.front()].push_back(state);
  }
  for (size_t o = 1; o < order.size(); ++o) {
    const int i = order[o], p = out.parent[i];
    out.at[i] = followTracks(out.at[p], states[p], points[p], points[i], axis_columns, period, &states[i]);
  }

  const size_t tracks = root.modes.size();
  for (int i : order) {  // the stability margin where a pair has split into real roots
    const auto& modes = points[i].modes;
    for (auto& tm : out.at[i]) {
      const SweepMode& own = modes[tm.mode];
      if (!own.real_multiplier) continue;
      double re = tm.exponent.real();
      for (const auto& other : modes)
        if (other.real_multiplier && other.label == own.label &&
            (other.multiplier.real() < 0) == (own.multiplier.real() < 0))
          re = std::max(re, other.exponent.real());
      tm.least_damped = Complex(re, tm.exponent.imag());
    }
  }

  // Labels: the label most of the track's unlocked points give it (all its points if it is locked
  // everywhere), the tracks together taking the labels the root point has (each as many times):
  // greedily, the most votes first. Only points that give the root's labels vote: at a veering's
  // centre two pairs of equal participation get the same label (oscillator 1 twice), and its votes
  // made every track "oscillator 1". A tie goes to the label the track has at the point of the
  // smallest parameter values (independent of the order of the points), then to the root's, then
  // to the first in alphabetical order.
  auto labelsAt = [&](int i) {
    std::multiset<std::string> labels;
    for (const auto& mode : points[i].modes) labels.insert(mode.label);
    return labels;
  };
  const std::multiset<std::string> root_labels = labelsAt(order.front());
  int first = order.front();
  for (int i : order) {
    const Vector& a = points[i].values;
    const Vector& b = points[first].values;
    if (std::lexicographical_compare(a.data(), a.data() + a.size(), b.data(), b.data() + b.size())) first = i;
  }
  std::vector<std::map<std::string, int>> ballots(tracks);
  for (size_t t = 0; t < tracks; ++t) {
    std::map<std::string, int> unlocked_votes, votes, consistent_votes;
    for (int i : order) {
      const std::string& label = points[i].modes[out.at[i][t].mode].label;
      ++votes[label];
      if (out.at[i][t].locked) continue;
      ++unlocked_votes[label];
      if (labelsAt(i) == root_labels) ++consistent_votes[label];
    }
    ballots[t] = !consistent_votes.empty() ? consistent_votes : !unlocked_votes.empty() ? unlocked_votes : votes;
  }
  std::map<std::string, int> capacity;
  for (const auto& label : root_labels) ++capacity[label];
  out.labels.assign(tracks, "");
  std::vector<bool> assigned(tracks, false);
  for (size_t done = 0; done < tracks; ++done) {
    // The (track, label) with the most votes among the labels left, ties as above.
    int best_track = -1, best_votes = -1;
    std::tuple<bool, bool> best_rank{false, false};
    std::string best_label;
    for (size_t t = 0; t < tracks; ++t) {
      if (assigned[t]) continue;
      const std::string& at_first = points[first].modes[out.at[first][t].mode].label;
      const std::string& at_root = root.modes[t].label;
      for (const auto& [label, left] : capacity) {
        if (left == 0) continue;
        const auto found = ballots[t].find(label);
        const int count = found == ballots[t].end() ? 0 : found->second;
        const std::tuple<bool, bool> rank{label == at_first, label == at_root};
        if (count > best_votes || (count == best_votes && rank > best_rank)) {
          best_track = static_cast<int>(t), best_votes = count, best_rank = rank, best_label = label;
        }
      }
    }
    if (best_track < 0) break;  // no label left (a track more than the root's modes: not expected)
    assigned[best_track] = true;
    out.labels[best_track] = best_label;
    --capacity[best_label];
  }
  for (size_t t = 0; t < tracks; ++t) {
    std::vector<int> last_unlocked(n, -1);  // the nearest unlocked point towards the root, itself included
    for (int i : order) {
      const int p = out.parent[i];
      const int before = p >= 0 ? last_unlocked[p] : -1;
      last_unlocked[i] = out.at[i][t].locked ? before : i;
      if (out.at[i][t].locked || before < 0) continue;
      const std::string& from = points[before].modes[out.at[before][t].mode].label;
      const std::string& to = points[i].modes[out.at[i][t].mode].label;
      if (from != to) out.label_changes.push_back({static_cast<int>(t), i, before, from, to});
    }
  }

  // Locked regions: connected components of locked points in the tracking tree, per track.
  for (size_t t = 0; t < tracks; ++t) {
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
