// Design-space studies: plans, a sweep equals single analyses, mode tracking through a branch
// wrap, a crossing and a veering (closed form / direct eigenvalues), the paper's μ sweep keeps
// its labels, interrupted + resumed = uninterrupted (byte for byte), failing points recorded,
// bad specs named by path.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "rotorsens/damping_ratio.hpp"
#include "rotorsens/io/sweep_json.hpp"
#include "rotorsens/io/sweep_spec.hpp"
#include "rotorsens/io/sweep_study.hpp"
#include "rotorsens/model_registry.hpp"
#include "rotorsens/nearest_matching.hpp"
#include "rotorsens/study/mode_tracking.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens {
namespace {

namespace fs = std::filesystem;
using io::Json;

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path freshDirectory(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("rotorsens_test_sweep_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

// The points of a study, tracked, straight from the library (no files).
struct TrackedStudy {
  io::SweepSpec spec;
  std::vector<study::SweepPointResult> points;
  study::ModeTracks tracks;
};

TrackedStudy runTracked(const Json& json) {
  TrackedStudy s{io::parseSweepSpec(json), {}, {}};
  s.points = study::runSweep(s.spec.request, {}, {});
  std::vector<int> columns;
  for (const auto& a : s.spec.request.plan.axes) columns.push_back(indexOf(s.spec.request.analysis.parameters, a.name));
  s.tracks = study::trackModes(s.spec.request.plan, s.points, columns, s.spec.request.period);
  return s;
}

// The track with `label` whose exponent at the root has Im > 0.
int upperTrack(const TrackedStudy& s, const std::string& label) {
  const int root = 0;
  for (size_t t = 0; t < s.tracks.labels.size(); ++t)
    if (s.tracks.labels[t] == label && s.tracks.at[root][t].exponent.imag() > 0) return static_cast<int>(t);
  return -1;
}

Complex dampedRoot(double omega, double zeta) { return {-zeta * omega, omega * std::sqrt(1 - zeta * zeta)}; }

TEST(SweepPlan, GridIsTheCartesianProductLastAxisFastest) {
  const auto plan = study::gridPlan({{"a", {1, 2, 3}}, {"b", {10, 20}}});
  ASSERT_EQ(plan.points.size(), 6u);
  EXPECT_EQ(plan.points[1](0), 1);
  EXPECT_EQ(plan.points[1](1), 20);
  EXPECT_EQ(plan.points[5](0), 3);
  EXPECT_DOUBLE_EQ(plan.axes[1].upper, 20);
}

TEST(SweepPlan, LatinHypercubeHasOnePointPerStratumOnEveryAxisAndIsReproducible) {
  const int n = 17;
  const auto plan = study::latinHypercubePlan({{"a", {}, 0, 1}, {"b", {}, -2, 2}}, n, 7);
  const auto again = study::latinHypercubePlan({{"a", {}, 0, 1}, {"b", {}, -2, 2}}, n, 7);
  const auto other = study::latinHypercubePlan({{"a", {}, 0, 1}, {"b", {}, -2, 2}}, n, 8);
  bool differs = false;
  for (int axis = 0; axis < 2; ++axis) {
    std::set<int> strata;
    const double lo = axis ? -2 : 0, width = (axis ? 4.0 : 1.0) / n;
    for (int i = 0; i < n; ++i) {
      strata.insert(static_cast<int>(std::floor((plan.points[i](axis) - lo) / width)));
      EXPECT_EQ(plan.points[i](axis), again.points[i](axis));
      differs = differs || plan.points[i](axis) != other.points[i](axis);
    }
    EXPECT_EQ(strata.size(), static_cast<size_t>(n)) << "axis " << axis;
  }
  EXPECT_TRUE(differs) << "another seed gives another design";
}

TEST(SweepPlan, TrackingTreeLinksNeighboursInValueOrderAndSkipsFailedPoints) {
  const auto plan = study::listPlan({{"a"}}, {Vector::Constant(1, 0.4), Vector::Constant(1, 0.0), Vector::Constant(1, 0.2),
                                              Vector::Constant(1, 0.3), Vector::Constant(1, 0.1)});
  std::vector<int> order;
  const auto parent = study::trackingTree(plan, {true, true, true, false, true}, &order);
  // Rooted at the first usable point (0.4); 0.3 failed, so 0.2 hangs on 0.4.
  EXPECT_EQ(parent[0], -1);
  EXPECT_EQ(parent[2], 0);  // 0.2 on 0.4
  EXPECT_EQ(parent[4], 2);  // 0.1 on 0.2
  EXPECT_EQ(parent[1], 4);  // 0.0 on 0.1
  EXPECT_EQ(parent[3], -1);
  EXPECT_EQ(order.size(), 4u);
}

TEST(SweepPlan, ACompleteGridIsTrackedAlongItsLines) {
  // 3 × 2 grid, last axis fastest: (0,0) (0,1) (1,0) (1,1) (2,0) (2,1).
  const auto plan = study::gridPlan({{"a", {1, 2, 3}}, {"b", {10, 20}}});
  std::vector<int> order;
  const auto parent = study::trackingTree(plan, std::vector<bool>(6, true), &order);
  EXPECT_EQ(parent, (std::vector<int>{-1, 0, 0, 2, 2, 4}));
  for (size_t i = 1; i < order.size(); ++i)
    EXPECT_LT(std::find(order.begin(), order.end(), parent[order[i]]) - order.begin(), static_cast<long>(i));
  // With a failed point the general tree connects around it.
  const auto around = study::trackingTree(plan, {true, true, false, true, true, true}, nullptr);
  EXPECT_EQ(around[2], -1);
  EXPECT_NE(around[4], 2);
}

TEST(Sweep, EqualsSingleAnalysesAtItsPoints) {
  const Json json = {{"model", {{"type", "flapping_blade"}, {"parameters", {{"k_beta", 0.2}}}}},
                     {"floquet", {{"azimuth_steps", 64}}},
                     {"sensitivity", {{"parameters", {"k_beta"}}, {"methods", {"adjoint", "finite_difference"}}}},
                     {"sweep", {{"parameters", {{{"name", "lock_number"}, {"values", {4.0, 6.0, 9.0}}},
                                                {{"name", "advance_ratio"}, {"from", 0.0}, {"to", 0.4}, {"count", 3}}}}}}};
  const io::SweepSpec spec = io::parseSweepSpec(json);
  ASSERT_EQ(spec.request.analysis.parameters, (std::vector<std::string>{"k_beta", "lock_number", "advance_ratio"}));
  const auto points = study::runSweep(spec.request, {}, {});
  ASSERT_EQ(points.size(), 9u);
  for (const auto& point : points) {
    ASSERT_TRUE(point.ok) << point.failure;
    auto blade = makePeriodicModel("flapping_blade");
    blade->setParameter("k_beta", 0.2);
    blade->setParameter("lock_number", point.values(0));
    blade->setParameter("advance_ratio", point.values(1));
    const AnalysisReport single = runAnalysis(*blade, spec.request.analysis);
    ASSERT_EQ(single.floquet.modes.size(), point.modes.size());
    for (size_t k = 0; k < point.modes.size(); ++k) {
      EXPECT_LE(std::abs(point.modes[k].exponent - single.floquet.modes[k].exponent), 1e-13);
      EXPECT_LE(std::abs(point.modes[k].multiplier - single.floquet.modes[k].multiplier), 1e-13);
      EXPECT_EQ(point.modes[k].label, single.floquet.modes[k].label);
      for (size_t m = 0; m < single.methods.size(); ++m)
        for (int i = 0; i < 3; ++i)
          EXPECT_LE(std::abs(point.methods[m].d_exponent(k, i) - single.methods[m].exponents.d_exponent(k, i)), 1e-12);
    }
  }
}

TEST(Sweep, EqualsSingleTrimmedAnalysesOfTheRotor) {
  Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/forward_flight_rotor.json");
  json["floquet"]["azimuth_steps"] = 256;
  json["sensitivity"] = {{"parameters", {"precone"}}, {"methods", {"adjoint"}}};
  json["sweep"] = {{"design", "points"}, {"parameters", {"advance_ratio", "lock_number"}},
                   {"points", {{{"advance_ratio", 0.15}, {"lock_number", 5.0}}, {{"advance_ratio", 0.35}, {"lock_number", 6.5}}}}};
  const io::SweepSpec spec = io::parseSweepSpec(json);
  const auto points = study::runSweep(spec.request, {}, {});
  for (const auto& point : points) {
    ASSERT_TRUE(point.ok) << point.failure;
    trim::RotorParameters p = spec.base.rotor->parameters;
    p.advance_ratio = point.values(0);
    p.lock_number = point.values(1);
    const trim::TrimmedBladeSystem system(p, spec.base.rotor->trim);
    const AnalysisReport single = runAnalysis(system, spec.request.analysis);
    ASSERT_TRUE(point.trim && point.trim->converged);
    EXPECT_DOUBLE_EQ(point.trim->collective, system.trim().unknowns(0));
    for (size_t k = 0; k < point.modes.size(); ++k) {
      EXPECT_LE(std::abs(point.modes[k].exponent - single.floquet.modes[k].exponent), 1e-12);
      for (int i = 0; i < 3; ++i)
        EXPECT_LE(std::abs(point.methods[0].d_exponent(k, i) - single.methods[0].exponents.d_exponent(k, i)), 1e-10);
    }
  }
}

TEST(ModeTracking, KeepsTheImaginaryPartContinuousThroughThePrincipalBranchWrap) {
  // ω_d of oscillator 1 passes 1/2 per rev: the principal exponent jumps from +0.5 to −0.5.
  const Json json = {{"model", {{"type", "constant_oscillators"}}},
                     {"floquet", {{"azimuth_steps", 16}, {"branch", "principal"}}},
                     {"sweep", {{"parameters", {{{"name", "frequency_1"}, {"from", 0.3}, {"to", 0.75}, {"count", 9}}}}}}};
  const TrackedStudy s = runTracked(json);
  const int t = upperTrack(s, "oscillator 1");
  ASSERT_GE(t, 0);
  for (size_t i = 0; i < s.points.size(); ++i) {
    const double omega = s.points[i].values(0);
    const auto& tm = s.tracks.at[i][t];
    EXPECT_LE(std::abs(tm.exponent - dampedRoot(omega, 0.05)), 1e-8) << "omega " << omega;
    EXPECT_EQ(s.points[i].modes[tm.mode].label, "oscillator 1");
    if (omega > 0.51) {
      EXPECT_LT(s.points[i].modes[tm.mode].exponent.imag(), 0) << "the raw principal exponent has wrapped";
      EXPECT_EQ(tm.branch_shift, 1);
    }
  }
}

TEST(ModeTracking, FollowsACrossingOfUncoupledModes) {
  const Json json = {{"model", {{"type", "constant_oscillators"}, {"parameters", {{"frequency_2", 0.6}}}}},
                     {"floquet", {{"azimuth_steps", 16}}},
                     {"sweep", {{"parameters", {{{"name", "frequency_1"}, {"from", 0.3}, {"to", 0.9}, {"count", 13}}}}}}};
  const TrackedStudy s = runTracked(json);
  const int one = upperTrack(s, "oscillator 1"), two = upperTrack(s, "oscillator 2");
  ASSERT_GE(one, 0);
  ASSERT_GE(two, 0);
  for (size_t i = 0; i < s.points.size(); ++i) {
    EXPECT_LE(std::abs(s.tracks.at[i][one].exponent - dampedRoot(s.points[i].values(0), 0.05)), 1e-8);
    EXPECT_LE(std::abs(s.tracks.at[i][two].exponent - dampedRoot(0.6, 0.1)), 1e-8);
  }
}

TEST(ModeTracking, FollowsTheSmoothCurvesThroughAVeering) {
  // Coupled oscillators: the frequencies veer at ω₁ = ω₂ and the mode shapes exchange. The track
  // that starts as oscillator 1 (the lower root) stays on the lower eigenvalue curve.
  const Json json = {{"model", {{"type", "constant_oscillators"},
                                {"parameters", {{"frequency_2", 0.6}, {"damping_1", 0.02}, {"damping_2", 0.02}, {"coupling", 0.08}}}}},
                     {"floquet", {{"azimuth_steps", 16}}},
                     {"sweep", {{"parameters", {{{"name", "frequency_1"}, {"from", 0.3}, {"to", 0.9}, {"count", 25}}}}}}};
  const TrackedStudy s = runTracked(json);
  const int lower = upperTrack(s, "oscillator 1");
  ASSERT_GE(lower, 0);
  for (size_t i = 0; i < s.points.size(); ++i) {
    auto model = makePeriodicModel("constant_oscillators");
    for (auto [name, value] : {std::pair{"frequency_2", 0.6}, {"damping_1", 0.02}, {"damping_2", 0.02}, {"coupling", 0.08}})
      model->setParameter(name, value);
    model->setParameter("frequency_1", s.points[i].values(0));
    Matrix A(4, 4);
    model->systemMatrix(0.0, A);
    Complex lowest(0, INFINITY);
    const Eigen::EigenSolver<Matrix> direct(A);
    for (const Complex& z : direct.eigenvalues())
      if (z.imag() > 0 && z.imag() < lowest.imag()) lowest = z;
    EXPECT_LE(std::abs(s.tracks.at[i][lower].exponent - lowest), 1e-8) << "omega_1 " << s.points[i].values(0);
  }
  const auto& last = s.points.back();
  EXPECT_EQ(last.modes[s.tracks.at.back()[lower].mode].label, "oscillator 2") << "the shapes have exchanged";
  EXPECT_EQ(s.tracks.labels[lower], "oscillator 1");
}

TEST(ModeTracking, ThePapersAdvanceRatioSweepKeepsItsLabelsContinuous) {
  const Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/sweep_advance_ratio.json");
  const TrackedStudy s = runTracked(json);
  ASSERT_EQ(s.points.size(), 12u);
  std::multiset<std::string> labels(s.tracks.labels.begin(), s.tracks.labels.end());
  EXPECT_EQ(labels, (std::multiset<std::string>{"flap", "flap", "lag", "lag", "pitch", "pitch"}));
  for (size_t t = 0; t < s.tracks.labels.size(); ++t)
    for (size_t i = 0; i < s.points.size(); ++i) {
      ASSERT_TRUE(s.points[i].ok) << s.points[i].failure;
      const auto& tm = s.tracks.at[i][t];
      if (!tm.locked) EXPECT_EQ(s.points[i].modes[tm.mode].label, s.tracks.labels[t]) << "track " << t << " point " << i;
      if (i > 0) {
        EXPECT_LT(std::abs(tm.exponent.imag() - s.tracks.at[i - 1][t].exponent.imag()), 0.1) << "track " << t << " point " << i;
        EXPECT_LT(std::abs(tm.exponent.real() - s.tracks.at[i - 1][t].exponent.real()), 0.1) << "track " << t << " point " << i;
      }
    }
}

// The flapping blade of problems/flapping_blade.json (γ = 6, k_β = 0.21, μ = 0.3), adjoint
// derivatives, swept as given.
Json flappingBladeSweep(const Json& sweep, double advance_ratio = 0.3) {
  Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/flapping_blade.json");
  json["model"]["parameters"]["advance_ratio"] = advance_ratio;
  json["sensitivity"] = {{"parameters", {"lock_number", "k_beta", "advance_ratio"}}, {"methods", {"adjoint"}}};
  json["sweep"] = sweep;
  return json;
}

// The mode of a point with Im λ > 0 (the flapping blade's upper root on its dominant branch).
int upperMode(const study::SweepPointResult& point) {
  for (size_t k = 0; k < point.modes.size(); ++k)
    if (point.modes[k].exponent.imag() > 0) return static_cast<int>(k);
  return -1;
}

// The largest mismatch of the trapezoidal rule z_j − z_i = (ż_i + ż_j)(p_j − p_i)/2 along a track
// of a one-parameter study, relative to the step |z_j − z_i|, between neighbouring unlocked points
// with derivatives (across at most one point that has neither, such as a defective root), both
// away from the edge of a lock (next to one Im λ behaves as a square root of the distance, which
// no polynomial rule follows). The tracked exponents must be the integral of the derivatives
// reported with them: a track that jumps to another root, or to the mirror root conj λ + i m
// (whose derivative is the conjugate), misses by the gap between them.
double worstTrapezoidMismatch(const TrackedStudy& s, int track) {
  std::vector<int> order(s.points.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s.points[a].values(0) < s.points[b].values(0); });
  const int column = indexOf(s.spec.request.analysis.parameters, s.spec.request.plan.axes[0].name);
  auto derivative = [&](int i) {
    const auto& tm = s.tracks.at[i][track];
    return tm.locked ? Complex(NAN, NAN) : s.points[i].methods.front().d_exponent(tm.mode, column);
  };
  auto nextToALock = [&](size_t a) {
    return (a > 0 && s.tracks.at[order[a - 1]][track].locked) ||
           (a + 1 < order.size() && s.tracks.at[order[a + 1]][track].locked);
  };
  double worst = 0;
  for (size_t a = 0; a + 1 < order.size(); ++a) {
    const int i = order[a];
    if (!std::isfinite(std::abs(derivative(i)))) continue;
    for (size_t b = a + 1; b < order.size() && b <= a + 2; ++b) {
      const int j = order[b];
      if (!std::isfinite(std::abs(derivative(j)))) continue;
      if ((nextToALock(a) && b == a + 1) || (nextToALock(b) && b == a + 1)) break;
      const Complex dz = s.tracks.at[j][track].exponent - s.tracks.at[i][track].exponent;
      const Complex trapezoid = 0.5 * (derivative(i) + derivative(j)) * (s.points[j].values(0) - s.points[i].values(0));
      worst = std::max(worst, std::abs(dz - trapezoid) / std::max(std::abs(dz), 1e-12));
      break;
    }
  }
  return worst;
}

TEST(ModeTracking, AFlapTrackLeavesAFrequencyLockOnTheRootItsFrequencyGoesOnTo) {
  // γ = 6, μ = 0.3: as k_β rises from −0.8 the flap frequency rises from 0.27/rev, locks at 1/2 per
  // rev (k_β ≈ −0.69 … −0.52), rises on, locks at 1 per rev (≈ 0.10 … 0.19) and rises on to
  // 1.2/rev (analyze at every point; fbref.py's RK4 Floquet of the blade gives 0.079678 at k_β = 0
  // on the principal branch, 0.920322 = 1 − 0.079678 on the dominant one). Leaving a lock the
  // two members of the emerging pair, 1/2 ± δ, were equally near the prediction and the track
  // took the mirror root: its frequency fell again (0.0797 at k_β = 0), a triangle wave.
  const TrackedStudy s = runTracked(flappingBladeSweep(
      {{"design", "grid"}, {"parameters", {{{"name", "k_beta"}, {"from", -0.8}, {"to", 0.6}, {"count", 71}}}}}));
  const int t = upperTrack(s, "flap");
  ASSERT_GE(t, 0);
  int locked_half = 0, locked_one = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    const auto& tm = s.tracks.at[i][t];
    if (tm.locked) {
      locked_half += std::abs(tm.exponent.imag() - 0.5) < 1e-9;
      locked_one += std::abs(tm.exponent.imag() - 1.0) < 1e-9;
      continue;
    }
    const int k = upperMode(s.points[i]);
    ASSERT_GE(k, 0);
    EXPECT_EQ(tm.mode, k) << "k_beta " << s.points[i].values(0);
    EXPECT_LE(std::abs(tm.exponent - s.points[i].modes[k].exponent), 1e-12) << "k_beta " << s.points[i].values(0);
    if (i > 0) EXPECT_GE(tm.exponent.imag(), s.tracks.at[i - 1][t].exponent.imag() - 1e-12) << "k_beta " << s.points[i].values(0);
  }
  EXPECT_GE(locked_half, 3) << "the study passes through the lock at 1/2 per rev";
  EXPECT_GE(locked_one, 2) << "and through the lock at 1 per rev";
  // analyze at k_β = 0 (grid point 40)
  auto blade = makePeriodicModel("flapping_blade");
  for (auto [name, value] : {std::pair{"lock_number", 6.0}, {"advance_ratio", 0.3}, {"k_beta", s.points[40].values(0)}})
    blade->setParameter(name, value);
  const AnalysisReport single = runAnalysis(*blade, s.spec.request.analysis);
  double analyzed = 0;
  for (const auto& mode : single.floquet.modes) analyzed = std::max(analyzed, mode.exponent.imag());
  EXPECT_NEAR(analyzed, 0.920322, 1e-6);
  EXPECT_NEAR(s.tracks.at[40][t].exponent.imag(), analyzed, 1e-12);
  EXPECT_LT(worstTrapezoidMismatch(s, t), 0.1);
}

TEST(ModeTracking, AStudyStartingInsideALockEndsAtTheHoverFlapRoots) {
  // μ from 0.4 down to hover: at μ = 0.4 the flap pair is locked at 1 per rev (two real
  // multipliers). Tracked from there both flap tracks ended on the upper half plane at hover,
  // 0.9659 and 1.0341 per rev; the blade in hover is time-invariant with the closed-form roots
  // −γ/16 ± i √(1 + k_β − (γ/16)²) = −0.375 ± 1.034106i. The tracking starts at an unlocked point.
  std::vector<double> mu;
  for (int i = 0; i <= 20; ++i) mu.push_back(0.4 - 0.02 * i);
  mu.back() = 0.0;
  const TrackedStudy s = runTracked(flappingBladeSweep({{"design", "grid"}, {"parameters", {{{"name", "advance_ratio"}, {"values", mu}}}}}));
  ASSERT_TRUE(s.points.front().modes.front().locked) << "the first point is inside the lock";
  ASSERT_GE(s.tracks.root, 0);
  for (const auto& mode : s.points[s.tracks.root].modes) EXPECT_FALSE(mode.locked);
  const double gamma = 6, k_beta = 0.21;
  const Complex hover(-gamma / 16, std::sqrt(1 + k_beta - gamma * gamma / 256));
  std::vector<Complex> ends;
  for (size_t t = 0; t < s.tracks.labels.size(); ++t) {
    EXPECT_EQ(s.tracks.labels[t], "flap");
    ends.push_back(s.tracks.at.back()[t].exponent);
  }
  ASSERT_EQ(ends.size(), 2u);
  std::sort(ends.begin(), ends.end(), [](Complex a, Complex b) { return a.imag() < b.imag(); });
  EXPECT_LE(std::abs(ends[0] - std::conj(hover)), 1e-9) << ends[0];
  EXPECT_LE(std::abs(ends[1] - hover), 1e-9) << ends[1];
  for (size_t t = 0; t < 2; ++t) EXPECT_LT(worstTrapezoidMismatch(s, static_cast<int>(t)), 0.1) << "track " << t;
}

// The least-total assignment against every permutation (n ≤ 7), square and with more columns or
// rows, costs spread over decades (as tracks' costs in their own units are) and some infinite.
TEST(LeastTotalMatching, EqualsTheBestOfEveryAssignment) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 6, columns = rows + (trial / 6) % 3 - 1;
    if (columns < 1) continue;
    std::vector<std::vector<double>> cost(rows, std::vector<double>(columns));
    for (auto& row : cost)
      for (double& c : row) c = trial % 5 == 0 && random() % 7 == 0 ? INFINITY : std::pow(10.0, exponent(random));
    // Brute force over the assignments of min(rows, columns) pairs.
    const bool by_rows = rows <= columns;
    const int small = std::min(rows, columns), large = std::max(rows, columns);
    std::vector<int> order(large);
    std::iota(order.begin(), order.end(), 0);
    auto at = [&](int a, int b) { return by_rows ? cost[a][b] : cost[b][a]; };
    double best = INFINITY;
    int best_infinite = small + 1;
    do {
      double total = 0;
      int infinite = 0;
      for (int a = 0; a < small; ++a) std::isfinite(at(a, order[a])) ? void(total += at(a, order[a])) : void(++infinite);
      if (infinite < best_infinite || (infinite == best_infinite && total < best)) best = total, best_infinite = infinite;
    } while (std::next_permutation(order.begin(), order.end()));
    const std::vector<int> match = matchLeastTotal(cost);
    ASSERT_EQ(match.size(), static_cast<size_t>(rows));
    std::vector<bool> used(columns, false);
    double total = 0;
    int infinite = 0, assigned = 0;
    for (int a = 0; a < rows; ++a) {
      if (match[a] < 0) continue;
      ASSERT_LT(match[a], columns);
      ASSERT_FALSE(used[match[a]]) << "column " << match[a] << " twice";
      used[match[a]] = true;
      ++assigned;
      std::isfinite(cost[a][match[a]]) ? void(total += cost[a][match[a]]) : void(++infinite);
    }
    EXPECT_EQ(assigned, small) << "trial " << trial;
    EXPECT_EQ(infinite, best_infinite) << "trial " << trial;
    EXPECT_LE(total, best * (1 + 1e-12)) << "trial " << trial << ": " << rows << " x " << columns;
  }
}

// Into the pitch-flutter boundary of the flap-lag-pitch rotor (μ = 0.3): from cg_offset −0.003 to
// −0.005 the pitch root goes unstable (−0.03 + 2.51i → +0.08 + 2.22i, |dλ/d cg_offset| = 150 there)
// and the flap pair locks at 1/2 per rev (−0.03 and −1.65), while the lag root barely moves
// (−0.023 ± 0.758i). Each track's costs are in units of its own predicted move; taking the cheapest
// pair first let a flap track, entering the lock with a large move, take the lag root four
// harmonics off and left the lag track the flap root −1.65 + 0.5i (precone 0.002); costs in units
// of the trapezoid move, which holds the candidate's large derivative, made the unstable pitch
// root the lag track's nearest (precone 0.018). Independent of the tracking: each point's own
// labels (participations) and the lag root's continuity.
TEST(ModeTracking, TracksIntoAPitchFlutterBoundaryKeepTheirOwnRoots) {
  for (double precone : {0.002, 0.018}) {
    Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/forward_flight_rotor.json");
    json["model"]["parameters"]["hinge_sequence"] = "flap_lag_pitch";
    json["model"]["parameters"]["precone"] = precone;
    json["floquet"]["azimuth_steps"] = 256;
    json["sensitivity"] = {{"parameters", {"cg_offset"}}, {"methods", {"adjoint"}}};
    json["sweep"] = {{"parameters", {{{"name", "cg_offset"}, {"values", {-0.003, -0.005}}}}}};
    const TrackedStudy s = runTracked(json);
    ASSERT_EQ(s.points.size(), 2u);
    for (const auto& point : s.points) ASSERT_TRUE(point.ok) << point.failure;
    const auto& unstable = s.points[1].modes;
    ASSERT_TRUE(std::any_of(unstable.begin(), unstable.end(), [](const auto& m) { return m.exponent.real() > 0.05; }))
        << "the pitch root is unstable at cg_offset -0.005";
    for (size_t t = 0; t < s.tracks.labels.size(); ++t)
      for (int i = 0; i < 2; ++i) {
        const auto& tm = s.tracks.at[i][t];
        EXPECT_EQ(s.tracks.labels[t], s.points[i].modes[tm.mode].label)
            << "precone " << precone << ", track " << t << " at cg_offset " << s.points[i].values(0);
        if (s.tracks.labels[t] == "lag")
          EXPECT_LE(std::abs(tm.exponent - s.tracks.at[0][t].exponent), 0.01) << "precone " << precone << ", track " << t;
      }
  }
}

TEST(ModeTracking, AnUnlockedIntegerCrossingKeepsTheRootWhoseDerivativeContinuesTheTrack) {
  // The forward-flight rotor's pitch root crosses 5 per rev near cg_offset = 0.009 (5.000087/rev,
  // ∂Im λ/∂cg = +548): from there the first-order prediction at 0.008 is nearer the mirror root
  // conj λ + 10i (0.029) than the root (0.066), and the track took it, its derivative the
  // conjugate: at cg = 0 it was at 6.866/rev where analyze gives 3.1338. The tracked exponents
  // must be the integral of their own derivatives (trapezoidal rule, which also chooses the root).
  Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/forward_flight_rotor.json");
  json["sensitivity"] = {{"parameters", {"cg_offset"}}, {"methods", {"adjoint"}}};
  json["sweep"] = {{"design", "grid"}, {"threads", 2}, {"parameters", {{{"name", "cg_offset"}, {"values", {0.009, 0.008}}}}}};
  const TrackedStudy s = runTracked(json);
  ASSERT_TRUE(s.points[0].ok && s.points[1].ok);
  bool near_five = false;
  for (const auto& mode : s.points[0].modes) near_five = near_five || (mode.label == "pitch" && std::abs(std::abs(mode.exponent.imag()) - 5) < 1e-3);
  ASSERT_TRUE(near_five) << "the pitch root is at 5 per rev at cg = 0.009";
  for (size_t t = 0; t < s.tracks.labels.size(); ++t)
    EXPECT_LT(worstTrapezoidMismatch(s, static_cast<int>(t)), 0.1) << "track " << t << " " << s.tracks.labels[t];
}

TEST(ModeTracking, TheLabelsDoNotDependOnTheOrderOfThePoints) {
  // The veering of FollowsTheSmoothCurvesThroughAVeering over 0.3 … 0.8: the lower root is
  // oscillator 1 below ω₁ = 0.6 (12 points), oscillator 2 above (8). Labelled from the first
  // point, the same track was "oscillator 1" swept upwards and "oscillator 2" downwards.
  auto study = [](bool descending) {
    std::vector<double> omega;
    for (int i = 0; i <= 20; ++i) omega.push_back(0.3 + 0.025 * (descending ? 20 - i : i));
    return runTracked({{"model", {{"type", "constant_oscillators"},
                                  {"parameters", {{"frequency_2", 0.6}, {"damping_1", 0.02}, {"damping_2", 0.02}, {"coupling", 0.08}}}}},
                       {"floquet", {{"azimuth_steps", 16}}},
                       {"sweep", {{"parameters", {{{"name", "frequency_1"}, {"values", omega}}}}}}});
  };
  const TrackedStudy up = study(false), down = study(true);
  const size_t n = up.points.size();
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(up.points[i].values(0), down.points[n - 1 - i].values(0));
    for (size_t t = 0; t < up.tracks.labels.size(); ++t) {  // the track of `down` on the same root has the same label
      const Complex z = up.tracks.at[i][t].exponent;
      int same = -1;
      for (size_t u = 0; u < down.tracks.labels.size(); ++u)
        if (std::abs(down.tracks.at[n - 1 - i][u].exponent - z) < 1e-12) same = static_cast<int>(u);
      ASSERT_GE(same, 0);
      EXPECT_EQ(up.tracks.labels[t], down.tracks.labels[same]) << "omega_1 " << up.points[i].values(0);
    }
  }
  // The lower root's tracks are oscillator 1 (most of their points) and record the exchange once.
  const int lower = upperTrack(up, "oscillator 1");
  ASSERT_GE(lower, 0);
  EXPECT_LT(up.tracks.at[0][lower].exponent.imag(), 0.45);
  int changes = 0;
  for (const auto& c : up.tracks.label_changes)
    if (c.track == lower) {
      ++changes;  // from the side of the tracking root to the other
      EXPECT_EQ(std::set<std::string>({c.from, c.to}), (std::set<std::string>{"oscillator 1", "oscillator 2"}));
      EXPECT_NEAR(up.points[c.point].values(0), 0.6, 0.03);
    }
  EXPECT_EQ(changes, 1);
}

TEST(ModeTracking, WhereAPairHasSplitTheMarginIsTheLeastDampedRootOfTheLabel) {
  // Locked at 1/2 per rev the flap pair is two real roots (fbref.py at γ = 6, k_β = −0.6:
  // −0.285281 and −0.464719); whichever a track holds, its stability margin (what the decay-rate
  // plots and maps draw) is the least damped, as the optimizer measures it: analyze's largest
  // Re λ of the locked flap roots. The maps showed the more damped one, hiding an instability.
  const TrackedStudy s = runTracked(flappingBladeSweep({{"design", "grid"}, {"parameters",
      {{{"name", "k_beta"}, {"from", -0.8}, {"to", -0.4}, {"count", 9}}, {{"name", "lock_number"}, {"from", 4}, {"to", 8}, {"count", 5}}}}}));
  int locked = 0, held_the_damped_one = 0;
  for (size_t i = 0; i < s.points.size(); ++i)
    for (size_t t = 0; t < s.tracks.labels.size(); ++t) {
      const auto& tm = s.tracks.at[i][t];
      if (!tm.locked) {
        EXPECT_EQ(tm.least_damped, tm.exponent);
        continue;
      }
      auto blade = makePeriodicModel("flapping_blade");
      for (auto [name, value] : {std::pair{"advance_ratio", 0.3}, {"k_beta", s.points[i].values(0)}, {"lock_number", s.points[i].values(1)}})
        blade->setParameter(name, value);
      const AnalysisReport single = runAnalysis(*blade, s.spec.request.analysis);
      double margin = -INFINITY;
      for (const auto& mode : single.floquet.modes)
        if (mode.real_multiplier) margin = std::max(margin, mode.exponent.real());
      ++locked;
      held_the_damped_one += tm.exponent.real() < margin - 1e-6;
      EXPECT_NEAR(tm.least_damped.real(), margin, 1e-12) << "point " << i;
      EXPECT_EQ(tm.least_damped.imag(), tm.exponent.imag());
    }
  EXPECT_GE(locked, 10);
  EXPECT_GE(held_the_damped_one, 5) << "half the locked track points hold the more damped root";
  // In sweep.json, which the plots read.
  const Json summary = io::sweepSummaryJson(Json::object(), s.spec.request, s.points, s.tracks, true);
  for (size_t t = 0; t < s.tracks.labels.size(); ++t)
    for (size_t i = 0; i < s.points.size(); ++i)
      EXPECT_EQ(summary["tracks"][t]["least_damped_exponent"][i][0].get<double>(), s.tracks.at[i][t].least_damped.real());
}

TEST(ModeTracking, TheBodyRootsPassThroughTheQuadrupleZeroRootOfTheHoverRotorBody) {
  // ν_β = 1: the body roots are all zero (derivatives null there). The unstable body pair
  // 0.0014 ± 0.0004i at ν_β = 0.9995 goes through the origin to −0.0014 ∓ 0.0004i; without a
  // prediction out of ν_β = 1 the tracks took the nearest roots there, the zero ones, and the
  // stable pair passed to the tracks of the zero roots.
  Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/rotor_body_hover.json");
  json["sensitivity"] = {{"parameters", {"lock_number"}}, {"methods", {"adjoint"}}};
  json["sweep"] = {{"design", "grid"}, {"parameters", {{{"name", "nu_beta"}, {"from", 0.995}, {"to", 1.005}, {"count", 21}}}}};
  const TrackedStudy s = runTracked(json);
  ASSERT_LE(std::abs(s.points[10].values(0) - 1.0), 1e-12);
  for (const auto& mode : s.points[10].modes)
    if (mode.label.rfind("body", 0) == 0) EXPECT_LE(std::abs(mode.exponent), 1e-8);
  for (size_t t = 0; t < s.tracks.labels.size(); ++t) {
    EXPECT_LT(worstTrapezoidMismatch(s, static_cast<int>(t)), 0.05) << "track " << t << " " << s.tracks.labels[t];
    // a track on a zero root below ν_β = 1 is on one above, and the unstable pair becomes stable
    const bool zero_before = std::abs(s.tracks.at[0][t].exponent) < 1e-8, zero_after = std::abs(s.tracks.at[20][t].exponent) < 1e-8;
    EXPECT_EQ(zero_before, zero_after) << "track " << t;
    if (s.tracks.at[0][t].exponent.real() > 1e-6) EXPECT_LT(s.tracks.at[20][t].exponent.real(), -1e-6) << "track " << t;
  }
}

Json bladeStudy() {
  return {{"model", {{"type", "flapping_blade"}, {"parameters", {{"advance_ratio", 0.3}}}}},
          {"floquet", {{"azimuth_steps", 64}}},
          {"sweep", {{"threads", 2}, {"parameters", {{{"name", "lock_number"}, {"from", 2.0}, {"to", 13.0}, {"count", 12}}}}}}};
}

TEST(SweepStudy, InterruptedAndResumedGivesTheSameFilesAsUninterrupted) {
  const fs::path whole = freshDirectory("whole"), pieces = freshDirectory("pieces");
  io::SweepStudyOptions options;
  options.directory = whole.string();
  const auto full = io::runSweepStudy(bladeStudy(), options);
  ASSERT_TRUE(full.complete);

  options.directory = pieces.string();
  std::atomic<bool> stop{false};
  const auto first = io::runSweepStudy(bladeStudy(), options, [&](int done, int, int, const auto&) { stop = done >= 4; }, &stop);
  EXPECT_FALSE(first.complete);
  EXPECT_GE(first.finished, 4);
  EXPECT_LT(first.finished, 12);
  EXPECT_FALSE(io::readJsonFile((pieces / "sweep.json").string())["complete"].get<bool>());
  {  // a kill in the middle of a line
    std::ofstream torn(pieces / "points.jsonl", std::ios::app);
    torn << R"({"point": 11, "values": {"lock_n)";
  }
  options.resume = true;
  const auto second = io::runSweepStudy(bladeStudy(), options);
  EXPECT_TRUE(second.complete);
  EXPECT_EQ(second.resumed, first.finished);
  EXPECT_EQ(second.finished_now, 12 - first.finished);
  EXPECT_EQ(second.dropped_journal_lines, 1);
  for (const char* file : {"points.jsonl", "points.csv", "tracks.csv", "sweep.json"})
    EXPECT_EQ(readText(whole / file), readText(pieces / file)) << file;
  fs::remove_all(whole);
  fs::remove_all(pieces);
}

TEST(SweepStudy, RefusesToOverwriteAStudyOrToResumeWithAnotherSpec) {
  const fs::path dir = freshDirectory("guard");
  io::SweepStudyOptions options;
  options.directory = dir.string();
  Json spec = bladeStudy();
  spec["sweep"]["parameters"][0]["count"] = 3;
  io::runSweepStudy(spec, options);
  EXPECT_THROW(io::runSweepStudy(spec, options), io::SpecError);
  options.resume = true;
  spec["sweep"]["parameters"][0]["count"] = 4;
  try {
    io::runSweepStudy(spec, options);
    ADD_FAILURE() << "a different spec was resumed";
  } catch (const io::SpecError& e) {
    EXPECT_EQ(e.issues().front().path, "/sweep/parameters/0/count");
  }
  fs::remove_all(dir);
}

// A new study into an optimization's directory replaced its spec.json (exit 0): `optimize
// --resume` could no longer continue it. It is refused before anything is written, as a second
// study into a study's directory is.
TEST(SweepStudy, RefusesAnotherRunsDirectory) {
  const fs::path dir = freshDirectory("other_run");
  fs::create_directories(dir);
  const std::string spec_text = "{\"design\": {}}\n", history_text = "{\"evaluation\": 1}\n";
  std::ofstream(dir / "spec.json") << spec_text;
  std::ofstream(dir / "history.jsonl") << history_text;
  io::SweepStudyOptions options;
  options.directory = dir.string();
  Json spec = bladeStudy();
  spec["sweep"]["parameters"][0]["count"] = 3;
  try {
    io::runSweepStudy(spec, options);
    ADD_FAILURE() << "a study was written into an optimization's directory";
  } catch (const io::SpecError& e) {
    EXPECT_EQ(e.issues().front().path, "-o " + dir.string());
    EXPECT_NE(e.issues().front().found.find("holds an optimization"), std::string::npos) << e.what();
  }
  EXPECT_EQ(readText(dir / "spec.json"), spec_text);
  EXPECT_EQ(readText(dir / "history.jsonl"), history_text);
  EXPECT_FALSE(fs::exists(dir / "points.jsonl"));
  fs::remove(dir / "history.jsonl");  // any spec.json it would replace, not only an optimization's
  EXPECT_THROW(io::runSweepStudy(spec, options), io::SpecError);
  EXPECT_EQ(readText(dir / "spec.json"), spec_text);
  fs::remove_all(dir);
}

TEST(SweepStudy, AFailingPointIsRecordedWithItsReasonAndTheStudyGoesOn) {
  const fs::path dir = freshDirectory("failing");
  io::SweepStudyOptions options;
  options.directory = dir.string();
  const Json spec = {{"model", {{"type", "constant_oscillators"}}},
                     {"floquet", {{"azimuth_steps", 8}, {"integrator", {{"max_steps", 150}}}}},
                     {"sweep", {{"parameters", {{{"name", "frequency_1"}, {"values", {0.5, 0.6, 60.0, 0.7}}}}}}}};
  const auto outcome = io::runSweepStudy(spec, options);
  EXPECT_TRUE(outcome.complete);
  EXPECT_EQ(outcome.failed, 1);
  ASSERT_EQ(outcome.summary["failed"].size(), 1u);
  EXPECT_EQ(outcome.summary["failed"][0]["point"], 2);
  EXPECT_NE(outcome.summary["failed"][0]["failure"].get<std::string>().find("CV_TOO_MUCH_WORK"), std::string::npos);
  // The tracks go around the failed point: closed form at the others.
  const Json& track = outcome.summary["tracks"][0];
  EXPECT_TRUE(track["exponent"][2].is_null());
  for (int i : {0, 1, 3}) {
    const double omega = spec["sweep"]["parameters"][0]["values"][i];
    const Complex z(track["exponent"][i][0].get<double>(), track["exponent"][i][1].get<double>());
    const Complex expected = track["label"] == "oscillator 1" ? dampedRoot(omega, 0.05) : dampedRoot(1.9, 0.1);
    EXPECT_LE(std::abs(z - expected), 1e-8);
  }
  fs::remove_all(dir);
}

// The JSON paths of the problems found in a sweep section.
std::vector<std::string> problemPaths(const std::string& sweep, const std::string& model = "flap_lag_torsion_rotor") {
  std::vector<std::string> out;
  try {
    io::parseSweepSpec(Json{{"model", {{"type", model}}}, {"sweep", Json::parse(sweep)}});
  } catch (const io::SpecError& e) {
    for (const auto& issue : e.issues()) out.push_back(issue.path);
  }
  return out;
}

TEST(SweepSpec, EveryProblemIsNamedByItsPath) {
  using V = std::vector<std::string>;
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "advance_ration", "values": [0.1]}]})"), V{"/sweep/parameters/0/name"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "tip_loss", "values": [0.9, 1.2]}]})"), V{"/sweep/parameters/0/values/1"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "advance_ratio", "from": -0.1, "to": 0.3, "count": 4}]})"),
            V{"/sweep/parameters/0/from"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "advance_ratio", "from": 0, "to": 0.3}]})"), V{"/sweep/parameters/0/count"});
  EXPECT_EQ(problemPaths(R"({"design": "latin_hypercube", "samples": 10, "parameters": [{"name": "precone", "from": 0.1, "to": 0}]})"),
            V{"/sweep/parameters/0/to"});
  EXPECT_EQ(problemPaths(R"({"design": "points", "parameters": ["precone"], "points": [{"precone": 0}, {"precone": 0, "cg_ofset": 0}]})"),
            V{"/sweep/points/1/cg_ofset"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "precone", "values": [0]}, {"name": "precone", "values": [0.1]}]})"),
            V{"/sweep/parameters/1/name"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "lock_number", "values": [5]}], "desing": "grid"})"), V{"/sweep/desing"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "nu_beta", "values": [0]}]})", "rotor_body_hover"),
            V{"/sweep/parameters/0/values/0"});
}

// The blade count is a whole number (analyze, values and points reject 3.5): a grid whose count
// puts fractions between from and to, or a Latin hypercube, which draws every axis continuously,
// is named before any point runs; a grid of whole counts is accepted.
TEST(SweepSpec, AFractionalBladeCountFromAGridOrAHypercubeIsNamed) {
  using V = std::vector<std::string>;
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "number_of_blades", "from": 2, "to": 5, "count": 3}]})"),
            V{"/sweep/parameters/0/count"});
  EXPECT_EQ(problemPaths(R"({"design": "latin_hypercube", "samples": 4, "parameters": [{"name": "number_of_blades", "from": 2, "to": 5}]})"),
            V{"/sweep/parameters/0/name"});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "number_of_blades", "from": 2, "to": 5, "count": 4}]})"), V{});
  EXPECT_EQ(problemPaths(R"({"parameters": [{"name": "number_of_blades", "values": [3.5]}]})"), V{"/sweep/parameters/0/values/0"});
}

// A grid's values are the decimals a user would type at `analyze`: 0.1 to 0.5 in 5 steps is
// 0.1, 0.2, 0.3, 0.4, 0.5 exactly (0.1 + 0.4·2/4 is 0.30000000000000004 in binary), while a value
// that is no short decimal (1/3) is left as computed.
TEST(SweepSpec, GridValuesAreTheDecimalsBetweenFromAndTo) {
  const auto values = [](const std::string& axis) {
    const auto spec = io::parseSweepSpec(Json{{"model", {{"type", "flapping_blade"}}},
                                              {"sweep", Json::parse(R"({"parameters": [)" + axis + "]}")}});
    std::vector<double> out;
    for (const auto& point : spec.request.plan.points) out.push_back(point(0));
    return out;
  };
  EXPECT_EQ(values(R"({"name": "advance_ratio", "from": 0.1, "to": 0.5, "count": 5})"),
            (std::vector<double>{0.1, 0.2, 0.3, 0.4, 0.5}));
  const auto thirds = values(R"({"name": "advance_ratio", "from": 0, "to": 1, "count": 4})");
  ASSERT_EQ(thirds.size(), 4u);
  EXPECT_EQ(thirds[1], 1.0 / 3.0);
  EXPECT_EQ(thirds[2], 2.0 / 3.0);
  // The round-off of from + (to − from)·v/(count − 1) is that of the axis' ends, not of the value:
  // an axis across zero gave 2.8e-17 for 0 (printed so in points.csv) and 0.0020000000000000018
  // for 0.002 (printed 0.002, where `analyze` then differs from the point).
  EXPECT_EQ(values(R"({"name": "k_beta", "from": -0.2, "to": 0.1, "count": 4})"),
            (std::vector<double>{-0.2, -0.1, 0.0, 0.1}));
  EXPECT_EQ(values(R"({"name": "k_beta", "from": -0.03, "to": 0.05, "count": 6})"),
            (std::vector<double>{-0.03, -0.014, 0.002, 0.018, 0.034, 0.05}));
  // A value that is no short decimal stays as computed, also next to zero.
  const auto small = values(R"({"name": "k_beta", "from": -0.1, "to": 0.2, "count": 4})");
  ASSERT_EQ(small.size(), 4u);
  EXPECT_EQ(small[1], 0.0);
  const auto ninths = values(R"({"name": "k_beta", "from": -0.9, "to": 0.6, "count": 10})");
  ASSERT_EQ(ninths.size(), 10u);
  EXPECT_EQ(ninths[1], -0.9 + (0.6 - -0.9) * 1 / 9);  // -0.7333…: as computed
  EXPECT_EQ(ninths[6], 0.1);                           // -0.9 + 1.5·6/9 = 0.1 within round-off
}

// A sweep always differentiates along its axes: an explicit empty method list is rejected, as
// `analyze` rejects it for listed parameters.
TEST(SweepSpec, AnEmptyMethodListIsNamed) {
  try {
    io::parseSweepSpec(Json::parse(R"({"model": {"type": "flapping_blade"}, "sensitivity": {"methods": []},
      "sweep": {"parameters": [{"name": "advance_ratio", "from": 0, "to": 0.5, "count": 3}]}})"));
    FAIL() << "no error";
  } catch (const io::SpecError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_EQ(e.issues()[0].path, "/sensitivity/methods");
  }
  EXPECT_NO_THROW(io::parseSweepSpec(Json::parse(R"({"model": {"type": "flapping_blade"},
      "sweep": {"parameters": [{"name": "advance_ratio", "from": 0, "to": 0.5, "count": 3}]}})")));
}

// A study writes no eigenvectors: asking for them (computed at every point, then dropped, exit 0)
// is named; false is accepted.
TEST(SweepSpec, EigenvectorOutputOrDerivativesAreNamed) {
  const std::string sweep = R"("sweep": {"parameters": [{"name": "advance_ratio", "values": [0.1, 0.2]}]})";
  const auto paths = [&](const std::string& more) {
    std::vector<std::string> out;
    try {
      io::parseSweepSpec(Json::parse(R"({"model": {"type": "flapping_blade"}, )" + more + sweep + "}"));
    } catch (const io::SpecError& e) {
      for (const auto& issue : e.issues()) out.push_back(issue.path);
    }
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(paths(R"("sensitivity": {"eigenvectors": true}, )"), V{"/sensitivity/eigenvectors"});
  EXPECT_EQ(paths(R"("output": {"eigenvectors": true}, )"), V{"/output/eigenvectors"});
  EXPECT_EQ(paths(R"("sensitivity": {"eigenvectors": true}, "output": {"eigenvectors": true}, )"),
            (V{"/sensitivity/eigenvectors", "/output/eigenvectors"}));
  EXPECT_EQ(paths(R"("sensitivity": {"eigenvectors": false}, "output": {"eigenvectors": false}, )"), V{});
}

// A point whose trim fails keeps the trim's record (reason, iterations) beside its failure.
TEST(SweepStudy, AFailedTrimIsRecordedWithItsReasonAndIterations) {
  const auto spec = io::parseSweepSpec(Json::parse(R"({"model": {"type": "flap_lag_torsion_rotor",
      "parameters": {"advance_ratio": 0.3, "thrust_coefficient": 0.005}},
      "sweep": {"parameters": [{"name": "lag_frequency", "values": [1e6]}]}})"));
  const study::SweepPointResult point = study::analyzeSweepPoint(spec.request, 0);
  EXPECT_FALSE(point.ok);
  ASSERT_TRUE(point.trim.has_value()) << point.failure;
  EXPECT_FALSE(point.trim->converged);
  EXPECT_FALSE(point.trim->reason.empty());
  EXPECT_NE(point.failure.find(point.trim->reason), std::string::npos) << point.failure;
  const Json line = io::sweepPointJson(point, spec.request);
  ASSERT_TRUE(line.contains("trim"));
  EXPECT_EQ(line["trim"]["converged"], false);
  EXPECT_EQ(line["trim"]["reason"], point.trim->reason);
  EXPECT_TRUE(line["trim"]["iterations"].is_number_integer());
}

TEST(SweepStudy, AZeroRootsDampingRatioIsUndefinedInTheSweepsFilesAsInAnalyze) {
  // The free body of the hover rotor-body has zero roots (1e-16 per rev): −Re λ/|λ| is the sign of
  // round-off there, which analyze writes null (damping_ratio.hpp); tracks.csv wrote ±1.
  Json json = io::readJsonFile(std::string(ROTORSENS_PROBLEMS_DIR) + "/rotor_body_hover.json");
  json["sensitivity"] = {{"parameters", {"lock_number"}}, {"methods", {"adjoint"}}};
  json["sweep"] = {{"design", "grid"}, {"parameters", {{{"name", "lock_number"}, {"values", {4.0, 5.0}}}}}};
  const TrackedStudy s = runTracked(json);
  std::istringstream csv(io::tracksCsv(s.spec.request, s.points, s.tracks));
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  for (std::istringstream cells(line); std::getline(cells, line, ',');) header.push_back(line);
  const auto column = [&](const char* name) { return std::find(header.begin(), header.end(), name) - header.begin(); };
  const auto ratio_column = column("damping_ratio"), point_column = column("point"), mode_column = column("mode"),
             shift_column = column("branch_shift");
  int zero_rows = 0, rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    cells.resize(header.size());
    const int i = std::stoi(cells[point_column]), k = std::stoi(cells[mode_column]);
    // analyze at the point's values, independently of the sweep
    auto rotor = makePeriodicModel("rotor_body_hover");
    for (auto [name, value] : json["model"]["parameters"].items()) rotor->setParameter(name, value.get<double>());
    rotor->setParameter("lock_number", s.points[i].values(0));
    const AnalysisReport single = runAnalysis(*rotor, s.spec.request.analysis);
    // on the point's branch analyze's ratio, on a shifted branch (+i·m per rev) that branch's own
    const Complex on_track(std::stod(cells[column("exponent_re")]), std::stod(cells[column("exponent_im")]));
    const double expected = std::stoi(cells[shift_column]) == 0 ? dampingRatio(single.floquet, k)
                                                                 : -on_track.real() / std::abs(on_track);
    ++rows;
    if (std::isnan(expected)) {
      ++zero_rows;
      EXPECT_LE(std::abs(single.floquet.modes[k].exponent), 1e-9);
      EXPECT_EQ(cells[ratio_column], "") << line;
      EXPECT_TRUE(io::sweepPointJson(s.points[i], s.spec.request).at("modes").at(k).at("damping_ratio").is_null());
    } else {
      EXPECT_NEAR(std::stod(cells[ratio_column]), expected, 1e-10) << line;
    }
  }
  EXPECT_EQ(rows, 2 * static_cast<int>(s.points[0].modes.size()));
  EXPECT_EQ(zero_rows, 4) << "two points, two zero roots (body roll and pitch) each";
}

TEST(SweepStudy, APointCarriesTheMethodsNotesAndEachModesConditioningAsAnalyzeDoes) {
  // The hover blade (k_β = 0) at γ = 16 is critically damped: its double root is defective and
  // has no derivative, which every method writes null with a note saying so. A sweep point had the
  // nulls without the notes, and none of the per-mode numbers (docs/models.md N-8) analyze writes.
  const auto spec = io::parseSweepSpec(Json::parse(R"({"model": {"type": "flapping_blade",
      "parameters": {"k_beta": 0.0, "advance_ratio": 0.0}}, "floquet": {"azimuth_steps": 128},
      "sensitivity": {"methods": ["adjoint", "finite_difference"]},
      "sweep": {"parameters": [{"name": "lock_number", "values": [12, 16]}]}})"));
  for (int index : {0, 1}) {
    const study::SweepPointResult point = study::analyzeSweepPoint(spec.request, index);
    ASSERT_TRUE(point.ok) << point.failure;
    auto blade = makePeriodicModel("flapping_blade");
    blade->setParameter("k_beta", 0.0);
    blade->setParameter("advance_ratio", 0.0);
    blade->setParameter("lock_number", point.values(0));
    const AnalysisReport single = runAnalysis(*blade, spec.request.analysis);
    ASSERT_EQ(point.methods.size(), single.methods.size());
    const Json line = io::sweepPointJson(point, spec.request);
    for (size_t m = 0; m < single.methods.size(); ++m) {
      ASSERT_TRUE(single.methods[m].ok);
      const Json& notes = line.at("methods").at(methodName(single.methods[m].method)).at("notes");
      EXPECT_EQ(notes.get<std::vector<std::string>>(), single.methods[m].exponents.notes);
      // the notes explain exactly the null derivatives: at γ = 16 both roots, at γ = 12 none
      EXPECT_EQ(notes.empty(), index == 0) << notes.dump();
      const bool null_derivative = line.at("modes").at(0).at("d_exponent").at(methodName(single.methods[m].method))
                                       .at("lock_number").at(0).is_null();
      EXPECT_EQ(null_derivative, index == 1);
    }
    if (index == 1) EXPECT_NE(line.at("methods").at("adjoint").at("notes").dump().find("defective"), std::string::npos);
    ASSERT_EQ(point.modes.size(), single.floquet.modes.size());
    for (size_t k = 0; k < point.modes.size(); ++k) {
      const Json& mode = line.at("modes").at(k);
      EXPECT_EQ(mode.at("periodic_condition_number").get<double>(), single.floquet.modes[k].periodic_condition_number);
      EXPECT_EQ(mode.at("eigenvector_range").get<double>(), single.floquet.modes[k].eigenvector_range);
      // time-invariant: ‖u(ψ)‖‖v(ψ)‖ is the same at every azimuth, so the range is 1
      if (index == 0) EXPECT_NEAR(mode.at("eigenvector_range").get<double>(), 1.0, 1e-8);
    }
    // A resumed study reads them back (its files equal an uninterrupted study's).
    const study::SweepPointResult back = io::sweepPointFromJson(line, spec.request);
    EXPECT_EQ(io::sweepPointJson(back, spec.request), line);
  }
}

}  // namespace
}  // namespace rotorsens
