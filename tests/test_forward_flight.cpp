// The trimmed forward-flight rotor (issue: flap-lag-torsion rotor): trim checked by an independent
// integration, linearization by finite differences, hover limit, total derivatives through the
// trim by three methods.

#include <algorithm>
#include <cmath>
#include <tuple>

#include <gtest/gtest.h>

#include "rotorsens/analysis.hpp"
#include "rotorsens/chain_rule.hpp"
#include "rotorsens/finite_difference.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/io/result_json.hpp"
#include "rotorsens/memoized_system.hpp"
#include "rotorsens/periodic_interpolant.hpp"
#include "rotorsens/transition_matrix.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"
#include "observed_from.hpp"

namespace rotorsens::trim {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

RotorParameters rotorAt(double mu) {
  RotorParameters p;
  p.advance_ratio = mu;
  return p;
}

// Fixed-step RK4 of the nonlinear blade equations and the rotor loads (independent of CVODES).
struct ReferenceRevolution {
  Vector6 x_end;
  Eigen::Vector3d loads;  // (1/2π)∫ N·(thrust, roll, pitch) dψ by the composite trapezoid rule
};

ReferenceRevolution integrateReference(const RotorParameters& p, const TrimResult& trim, int steps) {
  const auto u = trim.controls();
  const double lambda = trim.inflow_ratio;
  auto f = [&](double psi, const Vector6& x) { return models::bladeStateDerivative<double>(psi, x, u, lambda, p); };
  auto loads = [&](double psi, const Vector6& x) {
    const auto l = models::bladeHubLoads<double>(psi, x, u, lambda, p);
    return Eigen::Vector3d(l.thrust, l.roll_moment, l.pitch_moment);
  };
  const double h = kTwoPi / steps;
  Vector6 x = trim.unknowns.tail<6>();
  ReferenceRevolution out{x, Eigen::Vector3d::Zero()};
  for (int s = 0; s < steps; ++s) {
    const double t = s * h;
    out.loads += loads(t, x) * (p.number_of_blades / steps);  // periodic trapezoid: the end point repeats
    const Vector6 k1 = f(t, x), k2 = f(t + h / 2, x + h / 2 * k1), k3 = f(t + h / 2, x + h / 2 * k2),
                  k4 = f(t + h, x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  out.x_end = x;
  return out;
}

TEST(Trim, ConvergesQuadraticallyAndIsConfirmedByAnIndependentIntegration) {
  for (double mu : {0.0, 0.3}) {
    const RotorParameters p = rotorAt(mu);
    const TrimOptions options;
    const TrimResult trim = trimRotor(p, options);
    ASSERT_TRUE(trim.converged) << trim.reason;
    EXPECT_LE(trim.residual.lpNorm<Eigen::Infinity>(), options.tolerance);
    // Quadratic convergence: the last two residuals r_k+1 ≲ C r_k².
    const auto& h = trim.history;
    ASSERT_GE(h.size(), 3u);
    EXPECT_LE(h[h.size() - 2].residual_norm, 10 * h[h.size() - 3].residual_norm * h[h.size() - 3].residual_norm + 1e-12);
    const ReferenceRevolution check = integrateReference(p, trim, 20000);
    EXPECT_LE((check.x_end - trim.unknowns.tail<6>()).lpNorm<Eigen::Infinity>(), 1e-8) << "mu " << mu;
    EXPECT_NEAR(check.loads(0), p.thrust_coefficient, 1e-8) << "mu " << mu;
    EXPECT_NEAR(check.loads(1), 0.0, 1e-8) << "mu " << mu;
    EXPECT_NEAR(check.loads(2), 0.0, 1e-8) << "mu " << mu;
  }
}

TEST(Trim, NonConvergenceIsReportedNotPassedOn) {
  RotorParameters p = rotorAt(0.3);
  TrimOptions options;
  options.max_iterations = 1;
  const TrimResult trim = trimRotor(p, options);
  EXPECT_FALSE(trim.converged);
  EXPECT_NE(trim.reason.find("no convergence"), std::string::npos);
  EXPECT_FALSE(trim.history.empty());
  EXPECT_THROW(TrimmedBladeSystem(p, options), TrimFailure);
}

// The first blade integration fails (10 CVODES steps per output interval): nothing was computed,
// and the result says so with NaN (null in the JSON), never with uninitialised memory.
TEST(Trim, AnIntegratorFailureBeforeAnyIterationLeavesNothingButTheReason) {
  const RotorParameters p = rotorAt(0.3);
  TrimOptions options;
  options.integrator.max_steps = 10;
  const TrimResult trim = trimRotor(p, options);
  EXPECT_FALSE(trim.converged);
  EXPECT_EQ(trim.reason.rfind("integrator failure", 0), 0u) << trim.reason;
  EXPECT_TRUE(trim.history.empty());
  // The failed integration's work is counted: at least one evaluation per step it took (10).
  EXPECT_GE(trim.rhs_evaluations, 10);
  for (int i = 0; i < kUnknowns; ++i) {
    EXPECT_TRUE(std::isnan(trim.unknowns(i))) << i << ": " << trim.unknowns(i);
    EXPECT_TRUE(std::isnan(trim.residual(i))) << i << ": " << trim.residual(i);
  }
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(std::isnan(trim.rotor_loads(i))) << i << ": " << trim.rotor_loads(i);
  const io::Json json = io::trimResultJson(trim, options);
  EXPECT_TRUE(json["controls"]["collective"].is_null());
  EXPECT_TRUE(json["rotor_loads"]["thrust_coefficient"].is_null());
  EXPECT_TRUE(json["residual_norm"].is_null());
  EXPECT_EQ(json["iterations"], 0);
  EXPECT_EQ(json["reason"], trim.reason);
}

// Beyond the largest thrust this rotor can be trimmed to (c_l = a sin α cos α saturates; about
// C_T = 0.0168 at μ = 0.3) the line search fails. The last iteration took no step, and its record
// said "step fraction 1" with the norm of the smallest step tried; what is returned is the last
// accepted iterate, whose residual an independent integration confirms.
TEST(Trim, AFailedLineSearchRecordsNoStepAndReturnsTheLastAcceptedIterate) {
  RotorParameters p = rotorAt(0.3);
  p.hinge_sequence = models::HingeSequence::kFlapLagPitch;
  p.thrust_coefficient = 0.0175;
  const TrimOptions options;
  const TrimResult trim = trimRotor(p, options);
  ASSERT_FALSE(trim.converged);
  ASSERT_EQ(trim.reason.rfind("line search failed", 0), 0u) << trim.reason;
  // The continuation from the default rotor (C_T = 0.005) fails on the way, and says how far it got.
  EXPECT_NE(trim.reason.find("continuation from the default rotor also failed"), std::string::npos) << trim.reason;
  EXPECT_GT(trim.continuation_trims, 1);
  ASSERT_GE(trim.history.size(), 2u);
  EXPECT_EQ(trim.history.back().step_fraction, 0.0);
  EXPECT_EQ(trim.history.back().step_norm, 0.0);
  for (size_t k = 0; k + 1 < trim.history.size(); ++k) EXPECT_GT(trim.history[k].step_fraction, 0.0) << k;
  // The returned z, its residual and loads belong together (RK4, independent of CVODES).
  // At this collective and cyclic the loads have kinks (reverse flow, U = 0), so their trapezoid
  // sums converge as O(h): extrapolated from 20000 and 80000 steps.
  const ReferenceRevolution coarse = integrateReference(p, trim, 20000);
  ReferenceRevolution check = integrateReference(p, trim, 80000);
  check.loads = (4.0 * check.loads - coarse.loads) / 3.0;
  Eigen::Matrix<double, kUnknowns, 1> residual;
  residual << check.x_end - trim.unknowns.tail<6>(), check.loads(0) - p.thrust_coefficient, check.loads(1),
      check.loads(2);
  EXPECT_LE((residual - trim.residual).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_NEAR(trim.history.back().residual_norm, residual.lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_NEAR(trim.rotor_loads(0), check.loads(0), 1e-8);
}

// Near the pitch-flutter boundary (precone and shaft angle 0.08, torque offset 0.004, cg offset
// −0.004: a pitch root −0.003 ± 2.36i) Newton from the blade-element guess (x₀ = 0) fails, its
// first step taking the collective to −30°, though the rotor trims: from the trim at cg −0.0038
// (which the blade-element start reaches) a warm start converges. The cold start now continues
// from the default rotor and must reach that same trim, by another path.
TEST(Trim, ABladeElementStartThatFailsIsTrimmedByContinuation) {
  auto nearFlutter = [](double cg_offset) {
    RotorParameters p = rotorAt(0.3);
    p.precone = 0.08;
    p.shaft_angle = 0.08;
    p.torque_offset = 0.004;
    p.cg_offset = cg_offset;
    return p;
  };
  TrimOptions direct;
  direct.continuation = false;
  const TrimResult failed = trimRotor(nearFlutter(-0.004), direct);
  ASSERT_FALSE(failed.converged) << "the case no longer needs the continuation";
  EXPECT_EQ(failed.continuation_trims, 0);

  const TrimOptions options;
  const TrimResult continued = trimRotor(nearFlutter(-0.004), options);
  ASSERT_TRUE(continued.converged) << continued.reason;
  EXPECT_EQ(continued.reason, "converged");
  EXPECT_GE(continued.continuation_trims, 2);
  EXPECT_NE(continued.start.find("reached by continuation from the default rotor"), std::string::npos) << continued.start;
  EXPECT_NE(continued.start.find(failed.reason), std::string::npos) << continued.start;
  EXPECT_LE(continued.residual.lpNorm<Eigen::Infinity>(), options.tolerance);

  const TrimResult neighbour = trimRotor(nearFlutter(-0.0038), direct);
  ASSERT_TRUE(neighbour.converged) << neighbour.reason;
  const TrimResult warm = trimRotor(nearFlutter(-0.004), direct, &neighbour.unknowns);
  ASSERT_TRUE(warm.converged) << warm.reason;
  EXPECT_LE((continued.unknowns - warm.unknowns).lpNorm<Eigen::Infinity>(), 1e-9);
  // The loads it reports are an independent integration's (RK4).
  const ReferenceRevolution check = integrateReference(nearFlutter(-0.004), continued, 20000);
  EXPECT_NEAR(check.loads(0), 0.005, 1e-8);
  EXPECT_NEAR(check.loads(1), 0.0, 1e-8);
  EXPECT_NEAR(check.loads(2), 0.0, 1e-8);
}

TEST(Trim, WarmStartConvergesInFewerIterations) {
  const TrimOptions options;
  const TrimResult base = trimRotor(rotorAt(0.3), options);
  const TrimResult warm = trimRotor(rotorAt(0.31), options, &base.unknowns);
  const TrimResult cold = trimRotor(rotorAt(0.31), options);
  ASSERT_TRUE(warm.converged && cold.converged);
  EXPECT_LT(warm.history.size(), cold.history.size());
  EXPECT_LE((warm.unknowns - cold.unknowns).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(Trim, SensitivitiesEqualFiniteDifferencesOfTheTrimForEveryScalarSize) {
  // The trim sensitivity integrates the P parameter columns (the Newton iteration supplied ∂R/∂z
  // and S_z) in groups of at most 8, in AD scalars of 2, 4 or 8 directions; a trim without S_z integrates all
  // 9 + P (sizes 10, 12, 16, 24, 32, then dynamic). Selections of 1, 3, 8, 16 and 25 parameters,
  // both ways, use every size; the trim unknowns' derivatives for precone and torque offset (in
  // every selection) are compared with re-trimmed central differences, and the response
  // derivatives of the two ways with each other.
  const RotorParameters p = rotorAt(0.3);
  const TrimOptions options;
  const TrimResult trim = trimRotor(p, options);
  ASSERT_TRUE(trim.converged);
  const std::vector<std::string> all = rotorParameterNames();
  const int precone = indexOf(all, "precone"), torque_offset = indexOf(all, "torque_offset");
  std::vector<Eigen::Matrix<double, kUnknowns, 1>> fd;
  for (int index : {precone, torque_offset}) {
    const double h = 1e-6;
    RotorParameters plus = p, minus = p;
    setRotorParameter(plus, all[index], rotorParameter(p, all[index]) + h);
    setRotorParameter(minus, all[index], rotorParameter(p, all[index]) - h);
    const TrimResult up = trimRotor(plus, options, &trim.unknowns), down = trimRotor(minus, options, &trim.unknowns);
    ASSERT_TRUE(up.converged && down.converged);
    fd.push_back((up.unknowns - down.unknowns) / (2 * h));
  }
  for (int size : {1, 3, 8, 16, 25}) {
    std::vector<int> selected = {precone};
    if (size > 1) selected.push_back(torque_offset);
    for (int k = 0; static_cast<int>(selected.size()) < size; ++k)
      if (k != precone && k != torque_offset) selected.push_back(k);
    TrimResult without_s_z = trim;
    without_s_z.response_sensitivities.clear();
    const TrimSensitivity reused = trimSensitivity(p, trim, selected, options);
    const TrimSensitivity full = trimSensitivity(p, without_s_z, selected, options);
    for (const TrimSensitivity* s : {&reused, &full})
      for (int column = 0; column < std::min(size, 2); ++column)
        EXPECT_LE((s->dunknowns_dp.col(column) - fd[column]).lpNorm<Eigen::Infinity>(),
                  1e-6 * std::max(1.0, fd[column].lpNorm<Eigen::Infinity>()))
            << all[selected[column]] << " in a selection of " << size << (s == &full ? " (9 + P)" : "");
    ASSERT_EQ(reused.dresponse_dp.size(), full.dresponse_dp.size());
    double largest = 0, difference = 0;
    for (size_t j = 0; j < full.dresponse_dp.size(); ++j) {
      largest = std::max(largest, full.dresponse_dp[j].lpNorm<Eigen::Infinity>());
      difference = std::max(difference, (reused.dresponse_dp[j] - full.dresponse_dp[j]).lpNorm<Eigen::Infinity>());
    }
    EXPECT_LE(difference, 1e-7 * largest) << "selection of " << size;
  }
}

TEST(Linearization, AutomaticDifferentiationEqualsFiniteDifferencesOfTheNonlinearEquations) {
  const RotorParameters p = rotorAt(0.3);
  const TrimmedBladeSystem system(p, TrimOptions{});
  const PeriodicInterpolant response(system.trim().response, kTwoPi);
  for (double psi : {0.3, 2.0, 4.5}) {
    Matrix D(6, 6);
    system.systemMatrix(psi, D);
    const Vector6 x0 = response(psi);
    for (int c = 0; c < 6; ++c) {
      const double h = 1e-6;
      Vector6 plus = x0, minus = x0;
      plus(c) += h;
      minus(c) -= h;
      const Vector6 column = (models::bladeStateDerivative<double>(psi, plus, system.trim().controls(), system.trim().inflow_ratio, p) -
                              models::bladeStateDerivative<double>(psi, minus, system.trim().controls(), system.trim().inflow_ratio, p)) /
                             (2 * h);
      EXPECT_LE((D.col(c) - column).lpNorm<Eigen::Infinity>(), 1e-6 * std::max(1.0, column.lpNorm<Eigen::Infinity>()));
    }
  }
}

TEST(Linearization, TotalDerivativeOfDEqualsFiniteDifferencesWithRetrim) {
  // Nested AD (∂D/∂x·dx₀/dp + ∂D/∂u·du/dp + ∂D/∂p) against D re-trimmed at p ± h.
  TrimmedBladeSystem system(rotorAt(0.3), TrimOptions{});
  const std::vector<std::string> names = {"precone", "lock_number", "thrust_coefficient", "shaft_angle"};
  const auto selection = selectParameters(system, names);
  for (double psi : {0.7, 3.9}) {
    Matrix A;
    std::vector<Matrix> dA;
    system.systemMatrixDerivatives(psi, selection.indices, A, dA);
    for (size_t i = 0; i < names.size(); ++i) {
      const double value = system.parameter(names[i]);
      const double h = 1e-5 * std::max(std::abs(value), system.parameterScale(names[i]));
      auto plus = system.clone(), minus = system.clone();
      plus->setParameter(names[i], value + h);
      minus->setParameter(names[i], value - h);
      Matrix Dp(6, 6), Dm(6, 6);
      plus->systemMatrix(psi, Dp);
      minus->systemMatrix(psi, Dm);
      const Matrix fd = (Dp - Dm) / (2 * h);
      EXPECT_LE((dA[i] - fd).lpNorm<Eigen::Infinity>(), 1e-5 * std::max(1.0, fd.lpNorm<Eigen::Infinity>()))
          << names[i] << " psi " << psi;
    }
  }
}

TEST(Linearization, PartialDerivativeOfDAtAFrozenTrimEqualsFiniteDifferencesForEveryParameter) {
  // Nested AD at a frozen trim (controls, response and inflow held) against D rebuilt about the
  // same trim at p ± h; every parameter alone and all 25 at once, so that each seeding pattern of
  // the nested scalars (one direction among constants, all directions) is exercised.
  TrimmedBladeSystem system(rotorAt(0.3), TrimOptions{});
  system.setTotalDerivatives(false);
  const std::vector<std::string> names = system.parameterNames();
  std::vector<std::vector<std::string>> selections;
  for (const std::string& name : names) selections.push_back({name});
  selections.push_back(std::vector<std::string>(names.begin(), names.begin() + 12));  // a 16-direction scalar
  selections.push_back(names);
  for (const auto& selected : selections) {
    const auto selection = selectParameters(system, selected);
    const double psi = 2.3;
    Matrix A;
    std::vector<Matrix> dA;
    system.systemMatrixDerivatives(psi, selection.indices, A, dA);
    Matrix D(6, 6);
    system.systemMatrix(psi, D);
    EXPECT_LE((A - D).lpNorm<Eigen::Infinity>(), 1e-12 * D.lpNorm<Eigen::Infinity>());
    for (size_t i = 0; i < selected.size(); ++i) {
      const double value = system.parameter(selected[i]);
      const double h = 1e-5 * std::max(std::abs(value), system.parameterScale(selected[i]));
      RotorParameters plus = system.rotorParameters(), minus = system.rotorParameters();
      setRotorParameter(plus, selected[i], value + h);
      setRotorParameter(minus, selected[i], value - h);
      Matrix Dp(6, 6), Dm(6, 6);
      TrimmedBladeSystem(plus, TrimOptions{}, system.trim()).systemMatrix(psi, Dp);
      TrimmedBladeSystem(minus, TrimOptions{}, system.trim()).systemMatrix(psi, Dm);
      const Matrix fd = (Dp - Dm) / (2 * h);
      EXPECT_LE((dA[i] - fd).lpNorm<Eigen::Infinity>(), 1e-5 * std::max(1.0, fd.lpNorm<Eigen::Infinity>()))
          << selected[i] << " of " << selected.size();
    }
  }
}

TEST(Stability, HoverExponentsAreTheEigenvaluesOfTheTimeInvariantLinearization) {
  const TrimmedBladeSystem hover(rotorAt(0.0), TrimOptions{});
  Matrix D0(6, 6), D1(6, 6);
  hover.systemMatrix(0.0, D0);
  hover.systemMatrix(2.1, D1);
  EXPECT_LE((D0 - D1).lpNorm<Eigen::Infinity>(), 1e-9);  // no ψ dependence at μ = 0
  const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(D0).eigenvalues();
  const FloquetAnalysis floquet = analyzeFloquet(hover);
  for (const auto& mode : floquet.modes) {
    double best = INFINITY;
    for (Eigen::Index k = 0; k < eigenvalues.size(); ++k) best = std::min(best, std::abs(mode.exponent - eigenvalues(k)));
    EXPECT_LE(best, 1e-9);  // the dominant branch recovers the rotating-frame frequencies exactly
  }
  // One flap, one lag and one pitch pair, the labels the blade declares before any analysis.
  const std::vector<std::string> declared = hover.possibleModeLabels();
  int flap = 0, lag = 0, pitch = 0;
  for (const auto& mode : floquet.modes) {
    EXPECT_NE(std::find(declared.begin(), declared.end(), mode.label), declared.end()) << mode.label;
    flap += mode.label == "flap";
    lag += mode.label == "lag";
    pitch += mode.label == "pitch";
  }
  EXPECT_EQ(flap, 2);
  EXPECT_EQ(lag, 2);
  EXPECT_EQ(pitch, 2);
}

// The exponents continued from hover, where they are the eigenvalues of the time-invariant
// linearization D(0), to advance ratio `target` in `steps` equal steps of μ: each root is followed
// to the nearest unused root of the next analysis, keeping the integer shift of Im λ that moves it
// least. `mode[r]`: the final analysis's mode root r reached; `failure`: a root that moved more
// than 0.2 in a step (the steps too coarse to follow it).
struct ContinuedFromHover {
  FloquetAnalysis analysis;
  std::vector<Complex> followed;
  std::vector<int> mode;
  std::string failure;
};

ContinuedFromHover continueFromHover(TrimmedBladeSystem& system, double target, int steps) {
  ContinuedFromHover out;
  system.setParameter("advance_ratio", 0.0);
  Matrix D(6, 6);
  system.systemMatrix(0.0, D);
  const ComplexVector hover = Eigen::EigenSolver<Matrix>(D).eigenvalues();
  out.followed.assign(hover.data(), hover.data() + hover.size());
  out.mode.assign(out.followed.size(), -1);
  for (int step = 1; step <= steps; ++step) {
    system.setParameter("advance_ratio", target * step / steps);
    out.analysis = analyzeFloquet(system);
    std::vector<bool> used(out.analysis.modes.size(), false);
    for (size_t r = 0; r < out.followed.size(); ++r) {
      Complex& root = out.followed[r];
      double best = INFINITY;
      Complex best_value;
      for (size_t k = 0; k < out.analysis.modes.size(); ++k) {
        if (used[k]) continue;
        const Complex lambda = out.analysis.modes[k].exponent;
        const Complex shifted = lambda + Complex(0.0, std::round(root.imag() - lambda.imag()));
        if (std::abs(shifted - root) < best) best = std::abs(shifted - root), out.mode[r] = int(k), best_value = shifted;
      }
      if (!(best < 0.2)) {
        out.failure = "step " + std::to_string(step) + ": a root moved too far to be followed";
        return out;
      }
      used[out.mode[r]] = true;
      root = best_value;
    }
  }
  return out;
}

// The dominant branch measures a periodic system's harmonics in its displacements (docs/models.md,
// Floquet). The frequencies it reports must be those continued from hover, where the exponents are
// the eigenvalues of the time-invariant linearization: each root is followed in small steps of μ,
// keeping the integer shift that moves it least. A random two-bladed rotor at μ = 0.46 (an audit's
// set): counting the rates too put its lag pair at ±2.80/rev instead of ±0.80.
TEST(Stability, DominantBranchFrequenciesAreThoseContinuedFromHover) {
  RotorParameters p;
  p.advance_ratio = 0.0;
  p.thrust_coefficient = 0.011407;
  p.shaft_angle = 0.046322;
  p.number_of_blades = 2;
  p.lock_number = 3.346332;
  p.solidity = 0.086618;
  p.lift_curve_slope = 5.860688;
  p.chord = 0.070107;
  p.drag_coefficient = 0.010867;
  p.drag_alpha_coefficient = 0.057242;
  p.tip_loss = 0.942449;
  p.hinge_offset = 0.063090;
  p.root_cutout = 0.155767;
  p.torque_offset = -0.005074;
  p.cg_offset = 0.002251;
  p.ac_offset = -0.001112;
  p.precone = 0.023279;
  p.presweep = -0.018538;
  p.pretwist = -0.143757;
  p.structural_damping = 0.025775;
  p.radius_of_gyration = 0.010841;
  p.flap_frequency = 0.413160;
  p.lag_frequency = 0.666298;
  p.pitch_frequency = 4.717880;
  p.noncirculatory_pitch_damping = 0.497076;
  TrimmedBladeSystem system(p, TrimOptions{});
  const ContinuedFromHover continued = continueFromHover(system, 0.456712, 12);
  ASSERT_TRUE(continued.failure.empty()) << continued.failure;
  const FloquetAnalysis& analysis = continued.analysis;
  for (const Complex& root : continued.followed) {
    double nearest = INFINITY;
    for (const auto& mode : analysis.modes) nearest = std::min(nearest, std::abs(mode.exponent - root));
    EXPECT_LE(nearest, 1e-9) << "the root continued from hover to " << root << " is reported on another branch";
  }
  int lag = 0;
  for (const auto& mode : analysis.modes)
    if (mode.label == "lag") {
      ++lag;
      EXPECT_NEAR(std::abs(mode.exponent.imag()), 0.803, 0.01);
    }
  EXPECT_EQ(lag, 2);
}

// The dominant branch of a labelled mode is measured in the coordinate its label names
// (PeriodicSystem::labelStates; docs/models.md, Floquet). A random two-bladed rotor with a soft
// torsion (ω_θ = 2.36, e_cg = 0.0138) at μ = 0.445: its lag-labelled pair moves the pitch more than
// the lag, and measured over every displacement it was reported at the pitch motion's harmonic,
// ±3.95/rev, where the continuation from hover (the exponents are the eigenvalues of the
// time-invariant linearization there, followed in small steps of μ keeping the integer shift that
// moves each root least) and its lag motion give ±0.95. The flap and lag pairs must be reported on
// the continued branch (the heavily damped pitch pair, whose harmonics are spread with none above
// ~0.2 of the sum, has no branch to check).
TEST(Stability, ALagModeWhosePitchMovesMostIsAtItsLagFrequency) {
  RotorParameters p;
  p.advance_ratio = 0.0;
  p.number_of_blades = 2;
  p.lock_number = 5.600053;
  p.thrust_coefficient = 0.007350058;
  p.shaft_angle = 0.078209;
  p.cg_offset = 0.0138071;
  p.ac_offset = -0.0031339;
  p.torque_offset = -0.0039932;
  p.pitch_frequency = 2.359097;
  p.lag_frequency = 0.860930;
  p.flap_frequency = 0.725578;
  p.precone = 0.0129568;
  p.presweep = -0.0056881;
  p.pretwist = -0.0665478;
  p.radius_of_gyration = 0.0176690;
  TrimmedBladeSystem system(p, TrimOptions{});
  const ContinuedFromHover continued = continueFromHover(system, 0.445434, 16);
  ASSERT_TRUE(continued.failure.empty()) << continued.failure;
  const FloquetAnalysis& analysis = continued.analysis;
  const std::vector<Complex>& followed = continued.followed;
  const std::vector<int>& at = continued.mode;
  int lag = 0, flap = 0;
  for (size_t r = 0; r < followed.size(); ++r) {
    const FloquetMode& mode = analysis.modes[at[r]];
    if (mode.label == "pitch") continue;
    EXPECT_LE(std::abs(mode.exponent - followed[r]), 1e-9)
        << mode.label << ": the root continued from hover to " << followed[r] << " is reported at " << mode.exponent;
    if (mode.label == "lag") {
      ++lag;
      EXPECT_GT(mode.participation(5), 2 * mode.participation(3));  // the pitch moves most
      EXPECT_NEAR(std::abs(mode.exponent.imag()), 0.953, 0.01);
    }
    flap += mode.label == "flap";
  }
  EXPECT_EQ(lag, 2);
  EXPECT_EQ(flap, 2);
}

TEST(Stability, TotalDerivativesThroughTheTrimAgreeByThreeMethods) {
  TrimmedBladeSystem system(rotorAt(0.3), TrimOptions{});
  AnalysisRequest request;
  request.parameters = {"precone", "shaft_angle", "torque_offset", "lock_number", "thrust_coefficient", "cg_offset"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule, SensitivityMethod::FiniteDifference};
  request.floquet.azimuth_steps = 1024;
  const AnalysisReport report = runAnalysis(system, request);
  ASSERT_EQ(report.methods.size(), 3u);
  for (const auto& outcome : report.methods) ASSERT_TRUE(outcome.ok) << outcome.error;
  const ComplexMatrix& adjoint = report.methods[0].exponents.d_exponent;
  const ComplexMatrix& chain = report.methods[1].exponents.d_exponent;
  const ComplexMatrix& fd = report.methods[2].exponents.d_exponent;
  for (Eigen::Index k = 0; k < adjoint.rows(); ++k)
    for (Eigen::Index i = 0; i < adjoint.cols(); ++i) {
      const double scale = std::abs(fd(k, i));
      EXPECT_LE(std::abs(adjoint(k, i) - fd(k, i)), 1e-5 * scale + 1e-9) << request.parameters[i] << " mode " << k;
      EXPECT_LE(std::abs(chain(k, i) - fd(k, i)), 1e-5 * scale + 1e-9) << request.parameters[i] << " mode " << k;
    }
}

TEST(Stability, FiniteDifferencesThroughALooseTrimAreThoseOfTheTrimmedRotor) {
  // trim.tolerance 1e-3 (the spec allows it): a perturbed trim warm-started from the base met that
  // tolerance at once, without a Newton step, and the differences were those of an untrimmed
  // rotor. Perturbed trims are polished to what the trim's integration resolves (two Newton
  // steps, quadratic convergence): against the adjoint of the rotor trimmed to 1e-10.
  TrimOptions loose;
  loose.tolerance = 1e-3;
  TrimmedBladeSystem rough(rotorAt(0.3), loose);
  TrimmedBladeSystem tight(rotorAt(0.3), TrimOptions{});
  FloquetOptions options;
  options.azimuth_steps = 128;
  options.modal_matrices = true;
  const auto all = selectParameters(tight, {"precone", "lock_number", "thrust_coefficient"});
  const FloquetAnalysis exact_analysis = analyzeFloquet(tight, options);
  const auto adjoint = adjointExponentSensitivity(tight, exact_analysis, all);
  options.modal_matrices = false;
  const FloquetAnalysis analysis = analyzeFloquet(rough, options);
  const auto fd = finiteDifferenceExponentSensitivity(rough, analysis, all, options);
  const auto match = matchModes(exact_analysis, analysis);
  const double size = adjoint.d_exponent.cwiseAbs().maxCoeff();
  for (Eigen::Index k = 0; k < adjoint.d_exponent.rows(); ++k)
    for (int i = 0; i < all.size(); ++i)
      EXPECT_LE(std::abs(fd.d_exponent(match[k], i) - adjoint.d_exponent(k, i)), 1e-5 * size)
          << all.names[i] << " mode " << k << ": adjoint " << adjoint.d_exponent(k, i) << ", differences "
          << fd.d_exponent(match[k], i);
}

TEST(Stability, SmallAndZeroParametersAreDifferencedOnTheirScale) {
  // Offsets of 0.002R or 0, precone and presweep 0: h = ∛ε·max(|p|, s) with s = 0.01 (offsets)
  // or 0.1 (angles), never relative to a value of zero. Against the adjoint, every mode.
  RotorParameters p = rotorAt(0.3);
  p.cg_offset = 0.002;
  p.torque_offset = 0.0;
  p.ac_offset = 0.0;
  p.precone = 0.0;
  p.presweep = 0.0;
  p.drag_alpha_coefficient = 0.0;
  TrimmedBladeSystem system(p, TrimOptions{});
  FloquetOptions options;
  options.azimuth_steps = 128;
  options.modal_matrices = true;
  const auto all = selectParameters(system, {"cg_offset", "torque_offset", "ac_offset", "precone", "presweep",
                                              "drag_alpha_coefficient", "radius_of_gyration"});
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  const auto adjoint = adjointExponentSensitivity(system, analysis, all);
  const auto fd = finiteDifferenceExponentSensitivity(system, analysis, all, options);
  EXPECT_TRUE(fd.notes.empty()) << fd.notes.front();
  for (int i = 0; i < all.size(); ++i) {
    const double size = adjoint.d_exponent.col(i).cwiseAbs().maxCoeff();
    for (Eigen::Index k = 0; k < adjoint.d_exponent.rows(); ++k)
      EXPECT_LE(std::abs(fd.d_exponent(k, i) - adjoint.d_exponent(k, i)), 1e-6 * size + 1e-9)
          << all.names[i] << " mode " << k << ": adjoint " << adjoint.d_exponent(k, i);
  }
}

// docs/models.md N-8: with a chord of 0.3R at μ = 0.3 the pitch root near −25.7/rev comes from an
// instantaneous damping between −41 and −10/rev, and its eigenvectors span 13 decades over the
// period. The analytic methods gave noise for every mode (the lag dλ/dprecone 0.54 + 0.46i at
// N = 128 against the finite differences' 0.1404 + 0.3612i): they are refused with the mode named,
// finite differences keep the other modes, and the refused exponent itself moves with N far more
// than the integration tolerance, as its condition number says it must.
TEST(PeriodicCondition, AModeSpanningThirteenDecadesRefusesTheAnalyticMethods) {
  RotorParameters p = rotorAt(0.3);
  p.chord = 0.3;
  TrimmedBladeSystem system(p, TrimOptions{});
  AnalysisRequest request;
  request.parameters = {"precone"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule, SensitivityMethod::FiniteDifference};
  request.floquet.azimuth_steps = 128;
  request.eigenvector_derivatives = true;
  const AnalysisReport report = runAnalysis(system, request);
  const auto& modes = report.floquet.modes;
  int ill = -1;
  for (size_t k = 0; k < modes.size(); ++k) {
    if (modes[k].eigenvector_range > kPeriodicConditionLimit) {
      EXPECT_EQ(ill, -1) << "a second ill-conditioned mode " << k;
      ill = static_cast<int>(k);
    } else {
      EXPECT_LT(modes[k].periodic_condition_number, 100.0) << "mode " << k;
    }
  }
  ASSERT_GE(ill, 0);
  EXPECT_GT(modes[ill].eigenvector_range, 1e10);
  EXPECT_GE(modes[ill].periodic_condition_number, modes[ill].eigenvector_range);
  EXPECT_LT(modes[ill].exponent.real(), -20.0);
  EXPECT_EQ(report.floquet.diagnostics.max_eigenvector_range, modes[ill].eigenvector_range);
  ASSERT_EQ(report.methods.size(), 3u);
  for (int m = 0; m < 2; ++m) {
    EXPECT_FALSE(report.methods[m].ok) << methodName(report.methods[m].method);
    EXPECT_NE(report.methods[m].error.find("eigenvector range of mode " + std::to_string(ill)), std::string::npos)
        << report.methods[m].error;
  }
  const MethodOutcome& fd = report.methods[2];
  ASSERT_TRUE(fd.ok) << fd.error;
  for (size_t k = 0; k < modes.size(); ++k)
    EXPECT_EQ(std::isfinite(std::abs(fd.exponents.d_exponent(k, 0))), static_cast<int>(k) != ill) << "mode " << k;
  EXPECT_NE(std::find(fd.exponents.undefined_modes.begin(), fd.exponents.undefined_modes.end(), ill),
            fd.exponents.undefined_modes.end());
  // Its eigenvectors are no more accurate than its exponent: no derivative of them either.
  ASSERT_TRUE(fd.has_eigenvectors);
  EXPECT_FALSE(fd.eigenvectors.available[ill]);
  EXPECT_NE(fd.eigenvectors.unavailable_reason[ill].find("N-8"), std::string::npos) << fd.eigenvectors.unavailable_reason[ill];
  EXPECT_FALSE(fd.eigenvectors.dU[0][0].col(ill).allFinite());
  // The exponent the limit refuses to differentiate is that inaccurate; the others are not.
  FloquetOptions fine;
  fine.azimuth_steps = 1024;
  const FloquetAnalysis refined = analyzeFloquet(system, fine);
  double moved_ill = INFINITY, moved_other = 0;
  for (size_t k = 0; k < modes.size(); ++k) {
    double nearest = INFINITY;
    for (const auto& mode : refined.modes) nearest = std::min(nearest, std::abs(mode.exponent - modes[k].exponent));
    if (static_cast<int>(k) == ill) moved_ill = nearest;
    else moved_other = std::max(moved_other, nearest);
  }
  EXPECT_GT(moved_ill, 1e-6);
  EXPECT_LT(moved_other, 1e-9);
  // The default rotor's modes are all well conditioned: nothing is refused there.
  const FloquetAnalysis nominal = analyzeFloquet(TrimmedBladeSystem(rotorAt(0.3), TrimOptions{}));
  EXPECT_LT(nominal.diagnostics.max_periodic_condition_number, 10.0);
  EXPECT_LT(nominal.diagnostics.max_eigenvector_range, 10.0);
}

TEST(PeriodicCondition, ARangeBelowTheLimitKeepsTheAdjointAndStatesTheAccuracyItCosts) {
  // docs/models.md N-8: at chord 0.2 the pitch mode's eigenvector range is about 1e6, just below
  // the limit. Its round-off in U reaches every mode's V = U⁻ᵀ: the adjoint is given, with a note
  // whose stated accuracy must hold against the chain rule (Φ(T)'s eigenvectors, which do not
  // lose it). At the nominal chord there is nothing to note.
  auto run = [](double chord) {
    RotorParameters p = rotorAt(0.3);
    p.chord = chord;
    TrimmedBladeSystem system(p, TrimOptions{});
    FloquetOptions options;
    options.azimuth_steps = 128;
    const FloquetAnalysis analysis = analyzeFloquet(system, options);
    const auto selection = selectParameters(system, {"precone", "torque_offset", "thrust_coefficient"});
    return std::make_tuple(analysis, adjointExponentSensitivity(system, analysis, selection),
                           chainRuleExponentSensitivity(system, analysis, selection, options.integrator));
  };
  auto rangeNote = [](const ExponentSensitivity& s) {
    for (const auto& note : s.notes)
      if (note.find("has eigenvector range") != std::string::npos) return note;
    return std::string();
  };
  const auto [analysis, adjoint, chain] = run(0.2);
  const double range = analysis.diagnostics.max_eigenvector_range;
  ASSERT_GT(range, kEigenvectorRangeNote);
  ASSERT_LE(range, kPeriodicConditionLimit);
  const std::string note = rangeNote(adjoint);
  ASSERT_FALSE(note.empty());
  const size_t at = note.find("accurate only to about ");
  ASSERT_NE(at, std::string::npos) << note;
  const double stated = std::stod(note.substr(at + 23));
  EXPECT_GT(stated, 1e-8) << note;
  double worst = 0;
  for (int i = 0; i < chain.d_exponent.cols(); ++i) {
    const double size = chain.d_exponent.col(i).cwiseAbs().maxCoeff();
    for (Eigen::Index k = 0; k < chain.d_exponent.rows(); ++k)
      worst = std::max(worst, std::abs(adjoint.d_exponent(k, i) - chain.d_exponent(k, i)) / size);
  }
  EXPECT_LE(worst, stated) << note;
  EXPECT_GT(worst, 1e-3 * stated) << "the note overstates the loss a thousandfold: " << note;
  const auto [nominal, nominal_adjoint, nominal_chain] = run(rotorAt(0.3).chord);
  EXPECT_LT(nominal.diagnostics.max_eigenvector_range, kEigenvectorRangeNote);
  EXPECT_EQ(rangeNote(nominal_adjoint), "");
}

TEST(Stability, AdjointResolvesTheReverseFlowFeaturesFromFewAzimuthNodes) {
  // docs/models.md N-5: reverse flow gives Eq. 24's integrand features about 0.004 rad wide; the
  // trapezoid rule on N = 128 nodes put the lag decay's derivative by the torque offset 20% off.
  // The adaptive panels must give every derivative, each relative to itself, as the chain rule
  // (CVODES forward sensitivities, error-controlled) does.
  RotorParameters p = rotorAt(0.3);
  p.hinge_sequence = models::HingeSequence::kFlapLagPitch;
  TrimmedBladeSystem system(p, TrimOptions{});
  FloquetOptions options;
  options.azimuth_steps = 128;
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  const auto selection = selectParameters(system, {"torque_offset", "precone", "cg_offset"});
  const auto adjoint = adjointExponentSensitivity(system, analysis, selection);
  const auto chain = chainRuleExponentSensitivity(system, analysis, selection, options.integrator);
  EXPECT_GT(adjoint.quadrature_panels, 0);
  EXPECT_LE(adjoint.quadrature_error, kAdjointAdaptiveTolerance);
  for (Eigen::Index k = 0; k < adjoint.d_exponent.rows(); ++k)
    for (int i = 0; i < selection.size(); ++i)
      EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - chain.d_exponent(k, i)), 1e-8 * std::abs(chain.d_exponent(k, i)))
          << selection.names[i] << " mode " << k << " (" << analysis.modes[k].label << ")";
  // The analysis kept Φ between its samples for the panels; without it the panels repeat the
  // integration (more right-hand sides) and must get the same derivatives: the same steps.
  ASSERT_TRUE(analysis.transition);
  EXPECT_EQ(adjoint.rhs_evaluations, adjoint.quadrature_nodes);
  FloquetAnalysis without = analysis;
  without.transition.reset();
  const auto repeated = adjointExponentSensitivity(system, without, selection);
  EXPECT_GT(repeated.rhs_evaluations, repeated.quadrature_nodes);
  EXPECT_LE((repeated.d_exponent - adjoint.d_exponent).cwiseAbs().maxCoeff(),
            1e-14 * adjoint.d_exponent.cwiseAbs().maxCoeff());
}

TEST(Stability, BelowTheRootCutoutsAdvanceRatioTheTrapezoidLevelsSuffice) {
  // No lifting section meets reverse flow when μ < e_rc: the system says it is azimuthally smooth,
  // its analysis keeps no polynomials, and Eq. 24 converges on the trapezoid levels (no panels).
  // Above it, the trapezoid is not tried: every node is a panel node.
  RotorParameters slow = rotorAt(0.04);
  slow.root_cutout = 0.05;
  TrimmedBladeSystem smooth(slow, TrimOptions{});
  EXPECT_TRUE(smooth.azimuthallySmooth());
  const FloquetAnalysis analysis = analyzeFloquet(smooth);
  EXPECT_FALSE(analysis.transition);
  const auto selection = selectParameters(smooth, {"torque_offset", "lock_number"});
  const auto adjoint = adjointExponentSensitivity(smooth, analysis, selection);
  EXPECT_EQ(adjoint.quadrature_panels, 0);
  EXPECT_LE(adjoint.quadrature_error, kAdjointQuadratureTolerance);
  const auto chain = chainRuleExponentSensitivity(smooth, analysis, selection, FloquetOptions{}.integrator);
  for (Eigen::Index k = 0; k < adjoint.d_exponent.rows(); ++k)
    for (int i = 0; i < selection.size(); ++i)
      EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - chain.d_exponent(k, i)), 1e-8 * std::abs(chain.d_exponent(k, i)))
          << selection.names[i] << " mode " << k;
  TrimmedBladeSystem reverse(rotorAt(0.3), TrimOptions{});
  EXPECT_FALSE(reverse.azimuthallySmooth());
  const auto fast = adjointExponentSensitivity(reverse, analyzeFloquet(reverse), selection);
  EXPECT_GT(fast.quadrature_panels, 0);
  // Each bisection evaluates two panels and keeps them instead of one: no node left for a trapezoid level.
  const int starting = static_cast<int>(adjointStartingPanels(reverse).size());
  EXPECT_EQ(fast.quadrature_nodes, (2 * fast.quadrature_panels - starting) * (2 * kAdjointPanelGaussNodes + 1));
}

// The blade count cancels from the isolated blade at a given solidity: its loads carry
// κ_c = aσ/(Nγ) (FF-19) and the rotor's coefficients N/(2π) of them. Independently of that
// argument: a two- and a seven-bladed rotor trim to the same controls and have the same exponents,
// and the derivative by N is zero by the adjoint and by finite differences, with the note that says
// why (analyze and sweep results carry it: a blade-count study is otherwise silently flat).
TEST(Stability, TheBladeCountHasNoEffectAtAGivenSolidityAndANoteSaysSo) {
  RotorParameters two = rotorAt(0.04), seven = rotorAt(0.04);
  two.number_of_blades = 2;
  seven.number_of_blades = 7;
  TrimmedBladeSystem a(two, TrimOptions{}), b(seven, TrimOptions{});
  EXPECT_LE((a.trim().unknowns - b.trim().unknowns).lpNorm<Eigen::Infinity>(), 1e-12);
  const FloquetAnalysis fa = analyzeFloquet(a), fb = analyzeFloquet(b);
  for (size_t k = 0; k < fa.modes.size(); ++k)
    EXPECT_LE(std::abs(fa.modes[k].exponent - fb.modes[k].exponent), 1e-10) << k;

  AnalysisRequest request;
  request.parameters = {"number_of_blades", "lock_number"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::FiniteDifference};
  const AnalysisReport report = runAnalysis(a, request);
  for (const auto& outcome : report.methods) {
    ASSERT_TRUE(outcome.ok) << outcome.error;
    for (Eigen::Index k = 0; k < outcome.exponents.d_exponent.rows(); ++k) {
      EXPECT_LE(std::abs(outcome.exponents.d_exponent(k, 0)), 1e-8) << methodName(outcome.method) << " mode " << k;
      EXPECT_GT(std::abs(outcome.exponents.d_exponent(k, 1)), 1e-4) << "the Lock number does move mode " << k;
    }
    EXPECT_EQ(std::count(outcome.exponents.notes.begin(), outcome.exponents.notes.end(), bladeCountNote()), 1)
        << methodName(outcome.method);
  }
  // No note where the blade count is not differentiated.
  request.parameters = {"lock_number"};
  for (const auto& outcome : runAnalysis(a, request).methods)
    EXPECT_EQ(std::count(outcome.exponents.notes.begin(), outcome.exponents.notes.end(), bladeCountNote()), 0);
}

// Φ(T) is real, so its multipliers are closed under conjugation: one whose conjugate lies nearer
// to itself than to any other multiplier has no partner and is real (a negative one locks the
// exponent at +1/2 per rev exactly). With c/R = 0.2 at μ = 0.3 (and κ = 8 at μ = 0.5) the two pitch
// roots are real and negative, one at −10.4 (|Λ| = 4e-29), resolved in 17 segments; its multiplier
// came out of the segments' cyclic eigenproblem as −4.06e-29 + 6.5e-36i (arg off the axis by
// 1.6e-7, its segment root being ill-conditioned), kept complex, at frequency 0.49999997 and
// not flagged real, and finite differences of that round-off gave d Im λ/dp = 1.2e-3 where a
// locked frequency does not move.
TEST(Stability, AnUnpairedMultiplierOfManySegmentsIsRealAndLockedAtHalfARev) {
  for (const auto& [mu, chord, kappa] : {std::tuple{0.3, 0.2, 1.0}, std::tuple{0.5, 0.055, 8.0}}) {
    RotorParameters p = rotorAt(mu);
    p.chord = chord;
    p.noncirculatory_pitch_damping = kappa;
    TrimmedBladeSystem system(p, TrimOptions{});
    AnalysisRequest request;
    request.parameters = {"precone"};
    request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::FiniteDifference};
    const AnalysisReport report = runAnalysis(system, request);
    const auto& modes = report.floquet.modes;
    ASSERT_GT(report.floquet.diagnostics.segments, 1) << "mu " << mu;
    int locked_pitch = 0;
    for (size_t k = 0; k < modes.size(); ++k) {
      const Complex z = modes[k].multiplier;
      double nearest_other = INFINITY;
      for (size_t j = 0; j < modes.size(); ++j)
        if (j != k) nearest_other = std::min(nearest_other, std::abs(std::conj(z) - modes[j].multiplier));
      if (2 * std::abs(z.imag()) >= nearest_other) continue;  // conjugate partner present
      EXPECT_TRUE(modes[k].real_multiplier) << "mu " << mu << " mode " << k << " " << z;
      EXPECT_EQ(z.imag(), 0.0) << "mu " << mu << " mode " << k;
      if (modes[k].label == "pitch" && z.real() < 0) {
        ++locked_pitch;
        EXPECT_EQ(modes[k].exponent.imag(), 0.5 + modes[k].branch_shift) << "mu " << mu << " mode " << k;
        for (const auto& outcome : report.methods) {
          ASSERT_TRUE(outcome.ok) << outcome.error;
          const Complex d = outcome.exponents.d_exponent(k, 0);
          if (outcome.method == SensitivityMethod::FiniteDifference)  // differences of exact 1/2s
            EXPECT_EQ(d.imag(), 0.0) << "mu " << mu << " mode " << k;
          else  // the quadrature's round-off
            EXPECT_LE(std::abs(d.imag()), 1e-5 * std::abs(d)) << "mu " << mu << " mode " << k;
        }
      }
    }
    EXPECT_EQ(locked_pitch, 2) << "mu " << mu << ": both pitch roots are negative real multipliers";
  }
}

TEST(Stability, EigenvectorDerivativesResolveTheReverseFlowFeaturesAtEverySample) {
  // docs/models.md N-6: the eigenvector derivatives of the rotor in reverse flow, against the
  // shifted monodromy perturbation at azimuths before, inside (at the features, ψ ≈ 3.4 and 4.1
  // rad) and after the reverse-flow region: both hinge sequences, even and odd N.
  struct Case {
    models::HingeSequence sequence;
    double advance_ratio;
    int samples;
    double bound;  // measured 1.1e-10, 3.6e-9 and 4.4e-9 (docs/models.md N-6)
  };
  for (const Case& c : {Case{models::HingeSequence::kFlapLagPitch, 0.3, 128, 1e-9},
                        Case{models::HingeSequence::kFlapPitchLag, 0.2, 31, 1e-8},
                        Case{models::HingeSequence::kFlapPitchLag, 0.3, 128, 1e-8}}) {
    RotorParameters p = rotorAt(c.advance_ratio);
    p.hinge_sequence = c.sequence;
    TrimmedBladeSystem system(p, TrimOptions{});
    FloquetOptions options;
    options.azimuth_steps = c.samples;
    const FloquetAnalysis analysis = analyzeFloquet(system, options);
    const auto selection = selectParameters(system, {"torque_offset", "precone", "lock_number"});
    const auto derivatives = adjointEigenvectorSensitivity(system, analysis, selection);
    EXPECT_GT(derivatives.quadrature_panels, kAdjointInitialPanels);
    EXPECT_LE(derivatives.quadrature_error, kAdjointEigenvectorTolerance);
    EXPECT_EQ(derivatives.rhs_evaluations, derivatives.quadrature_nodes);  // the analysis kept Φ
    const int N = c.samples;
    for (int j : {0, N / 7, N / 2, (2 * N) / 3, N - 1})
      EXPECT_LE(testing::largestShiftedMonodromyError(system, analysis, derivatives, selection, j), c.bound)
          << "N " << N << " sample " << j << " (psi " << analysis.azimuths[j] << ")";

    // As `rotorsens analyze` runs them, after Eq. 24 on one MemoizedSystem: the eigenvector
    // panels refine where Eq. 24's did, so most of their nodes are recalled; same numbers.
    const MemoizedSystem memoized(system);
    const auto eq24 = adjointExponentSensitivity(memoized, analysis, selection);
    EXPECT_EQ(memoized.evaluations(), eq24.quadrature_nodes);
    const auto recalled = adjointEigenvectorSensitivity(memoized, analysis, selection);
    EXPECT_EQ(memoized.evaluations() + memoized.recalled(), eq24.quadrature_nodes + recalled.quadrature_nodes);
    EXPECT_GT(memoized.recalled(), eq24.quadrature_nodes / 2);
    for (int i = 0; i < selection.size(); ++i)
      for (size_t j = 0; j < analysis.azimuths.size(); ++j) ASSERT_EQ(recalled.dU[i][j], derivatives.dU[i][j]);

    // A system that claims to be smooth gets the DFT tried first: its harmonics show that the
    // samples do not resolve the forcing (the DFT was 1e-4 to 5e-4 off here), and the panels take over.
    const testing::ObservedFrom claimed_smooth(system, 0.0, true);
    const auto tried = adjointEigenvectorSensitivity(claimed_smooth, analysis, selection);
    EXPECT_GT(tried.quadrature_panels, kAdjointInitialPanels);
    EXPECT_GT(tried.rhs_evaluations, tried.quadrature_nodes);  // the N samples first
    EXPECT_LE(testing::largestShiftedMonodromyError(system, analysis, tried, selection, N / 2), c.bound);
  }
}

// U_T and U_P of strip-theory station `station` (lifting span, then tip: models::spanRelativeWind's
// order) of the trimmed flap-pitch-lag blade, computed without the model's velocity kinematics: the
// 3/4-chord point's position in the nonrotating frame, P(ψ) = R_z(ψ)(hinge + H(ψ)ρ), differentiated
// in ψ by a fourth-order central difference, with H(ψ) the hub-from-blade rotation composed from
// the hinge angles of the trimmed response (flap about −y, pitch about the flapped x, lag about
// the pitched −z, FF-2) and the air (μ, 0, −λ) in the nonrotating frame (FF-10).
struct IndependentWind {
  double tangential, perpendicular;
};

IndependentWind independentWind(const TrimmedBladeSystem& system, const PeriodicInterpolant& response, int station,
                                double psi) {
  const RotorParameters& p = system.rotorParameters();
  const models::BladeProperties<double> properties = models::bladeProperties(p);
  const auto& section = station < models::detail::kSpanPoints
                            ? properties.lifting_span[station]
                            : properties.tip_span[station - models::detail::kSpanPoints];
  const auto u = system.trim().controls();
  const double offset = p.ac_offset - 0.5 * p.chord;
  const Eigen::Vector3d rho(section.xi, offset * section.cos_twist, offset * section.sin_twist);
  auto frame = [&](double at) {  // nonrotating-from-blade rotation R_z(ψ) H(ψ)
    const Vector x = response(at);
    const double pitch = u.collective + u.cosine_cyclic * std::cos(at) + u.sine_cyclic * std::sin(at) + x(5);
    const Eigen::Matrix3d H = (Eigen::AngleAxisd(p.precone + x(1), -Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(p.presweep + x(3), -Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
    return Eigen::Matrix3d(Eigen::AngleAxisd(at, Eigen::Vector3d::UnitZ()).toRotationMatrix() * H);
  };
  auto position = [&](double at) {
    const Eigen::Vector3d hinge(p.hinge_offset, p.torque_offset, 0.0);
    return Eigen::Vector3d(Eigen::AngleAxisd(at, Eigen::Vector3d::UnitZ()).toRotationMatrix() * hinge + frame(at) * rho);
  };
  const double h = 1e-4;
  const Eigen::Vector3d velocity =
      (-position(psi + 2 * h) + 8 * position(psi + h) - 8 * position(psi - h) + position(psi - 2 * h)) / (12 * h);
  const Eigen::Vector3d relative = Eigen::Vector3d(p.advance_ratio, 0.0, -system.trim().inflow_ratio) - velocity;
  const Eigen::Matrix3d R = frame(psi);
  return {-relative.dot(R * Eigen::Vector3d(0.0, section.cos_twist, section.sin_twist)),
          relative.dot(R * Eigen::Vector3d(0.0, -section.sin_twist, section.cos_twist))};
}

TEST(ReverseFlow, TheFeaturesAreWhereAStationsTangentialVelocityChangesSign) {
  // docs/models.md N-5: the system reports every azimuth where a station's U_T vanishes, with the
  // width |U_P|/|dU_T/dψ| there; checked against the independent relative wind above.
  for (double mu : {0.3, 0.6}) {
    TrimmedBladeSystem system(rotorAt(mu), TrimOptions{});
    const PeriodicInterpolant response(system.trim().response, kTwoPi);
    const std::vector<IntegrandFeature> features = system.integrandFeatures();
    constexpr int kStations = models::SpanRelativeWind<double>::kStations;
    // Every sign change of the independent U_T on a grid has a feature within the grid's step.
    const int M = 1000;
    int crossings = 0;
    for (int station = 0; station < kStations; ++station) {
      double previous = independentWind(system, response, station, 0.0).tangential;
      for (int j = 1; j <= M; ++j) {
        const double psi = kTwoPi * j / M, here = independentWind(system, response, station, psi).tangential;
        if ((here < 0) != (previous < 0)) {
          ++crossings;
          EXPECT_TRUE(std::any_of(features.begin(), features.end(), [&](const IntegrandFeature& f) {
            return f.centre > psi - kTwoPi / M && f.centre < psi;
          })) << "mu " << mu << " station " << station << " psi " << psi;
        }
        previous = here;
      }
    }
    EXPECT_GE(crossings, mu == 0.3 ? 6 : 10) << "the stations inboard of mu enter and leave reverse flow";
    EXPECT_EQ(static_cast<int>(features.size()), crossings) << "mu " << mu;
    for (const IntegrandFeature& f : features) {
      // On the retreating side, at a station whose U_T vanishes there and changes sign across it.
      EXPECT_GT(f.centre, kPi);
      int station = 0;
      for (int s = 1; s < kStations; ++s)
        if (std::abs(independentWind(system, response, s, f.centre).tangential) <
            std::abs(independentWind(system, response, station, f.centre).tangential))
          station = s;
      const IndependentWind at = independentWind(system, response, station, f.centre);
      // The two computations agree to about 5e-8 (the trimmed rates against the derivative of the
      // interpolated displacements): U_T(c) is zero to that, and U_T(c ± 1e-5) differ by ~5e-6.
      EXPECT_LT(std::abs(at.tangential), 1e-6) << "mu " << mu << " psi " << f.centre;
      const double before = independentWind(system, response, station, f.centre - 1e-5).tangential;
      const double after = independentWind(system, response, station, f.centre + 1e-5).tangential;
      EXPECT_LT(before * after, 0.0) << "mu " << mu << " psi " << f.centre;
      const double slope = (independentWind(system, response, station, f.centre + 1e-3).tangential -
                            independentWind(system, response, station, f.centre - 1e-3).tangential) / 2e-3;
      EXPECT_NEAR(f.width, std::abs(at.perpendicular / slope), 1e-4 * f.width) << "mu " << mu << " psi " << f.centre;
    }
  }
}

TEST(ReverseFlow, PanelsStartedAtTheFeaturesGiveTheEqualStartsResultWithFewerNodes) {
  // The same error control from a start broken at the features, sinh-mapped beside them
  // (panel_map.hpp), against the equal start (the system with its features hidden): the same
  // derivatives, Eq. 24 and the eigenvector derivatives, with fewer nodes. Each Eq. 24 result is
  // within about 1.5e-10 of the chain rule relative to itself (the equal start's torque-offset
  // derivative of the lag decay at μ = 0.3 is 1.4e-10 off it), so they agree to 5e-10.
  struct Case {
    models::HingeSequence sequence;
    double advance_ratio;
  };
  for (const Case& c : {Case{models::HingeSequence::kFlapPitchLag, 0.3}, Case{models::HingeSequence::kFlapLagPitch, 0.3},
                        Case{models::HingeSequence::kFlapPitchLag, 0.6}}) {
    RotorParameters p = rotorAt(c.advance_ratio);
    p.hinge_sequence = c.sequence;
    TrimmedBladeSystem system(p, TrimOptions{});
    FloquetOptions options;
    options.azimuth_steps = 128;
    const FloquetAnalysis analysis = analyzeFloquet(system, options);
    // Above μ = 0.55 the reverse-flow aerodynamics are not adequate, and the analysis says so.
    const bool noted = std::any_of(analysis.notes.begin(), analysis.notes.end(), [](const std::string& note) {
      return note.find("advance_ratio 0.6 is above 0.55") != std::string::npos;
    });
    EXPECT_EQ(noted, c.advance_ratio > kAdequateAdvanceRatio) << "mu " << c.advance_ratio;
    const auto selection = selectParameters(system, {"precone", "torque_offset", "lock_number", "cg_offset"});
    const testing::ObservedFrom equal_start(system, 0.0, false, false);
    ASSERT_FALSE(system.integrandFeatures().empty());
    ASSERT_TRUE(equal_start.integrandFeatures().empty());
    const auto with = adjointExponentSensitivity(system, analysis, selection);
    const auto without = adjointExponentSensitivity(equal_start, analysis, selection);
    EXPECT_LE(with.quadrature_error, kAdjointAdaptiveTolerance);
    EXPECT_LT(with.quadrature_nodes, without.quadrature_nodes) << "mu " << c.advance_ratio;
    for (Eigen::Index k = 0; k < with.d_exponent.rows(); ++k)
      for (int i = 0; i < selection.size(); ++i)
        EXPECT_LE(std::abs(with.d_exponent(k, i) - without.d_exponent(k, i)), 5e-10 * std::abs(without.d_exponent(k, i)))
            << "mu " << c.advance_ratio << " " << selection.names[i] << " mode " << k;
    const auto chain = chainRuleExponentSensitivity(system, analysis, selection, options.integrator);
    for (Eigen::Index k = 0; k < with.d_exponent.rows(); ++k)
      for (int i = 0; i < selection.size(); ++i)
        EXPECT_LE(std::abs(with.d_exponent(k, i) - chain.d_exponent(k, i)), 1e-8 * std::abs(chain.d_exponent(k, i)))
            << "mu " << c.advance_ratio << " " << selection.names[i] << " mode " << k;
    const auto vectors_with = adjointEigenvectorSensitivity(system, analysis, selection);
    const auto vectors_without = adjointEigenvectorSensitivity(equal_start, analysis, selection);
    EXPECT_LE(vectors_with.quadrature_error, kAdjointEigenvectorTolerance);
    EXPECT_LT(vectors_with.quadrature_nodes, vectors_without.quadrature_nodes) << "mu " << c.advance_ratio;
    for (int i = 0; i < selection.size(); ++i) {
      double size = 0, difference = 0;
      for (size_t j = 0; j < analysis.azimuths.size(); ++j) {
        size = std::max(size, vectors_without.dU[i][j].cwiseAbs().maxCoeff());
        difference = std::max(difference, (vectors_with.dU[i][j] - vectors_without.dU[i][j]).cwiseAbs().maxCoeff());
      }
      EXPECT_LE(difference, 1e-8 * size) << "mu " << c.advance_ratio << " " << selection.names[i];
    }
  }
}

TEST(Stability, PartialDerivativesAtFrozenTrimDifferFromTotalOnes) {
  // The trim's share is not negligible: the total derivative is what an optimizer needs.
  TrimmedBladeSystem system(rotorAt(0.3), TrimOptions{});
  const FloquetAnalysis floquet = analyzeFloquet(system);
  const auto precone = selectParameters(system, {"precone"});
  const auto total = adjointExponentSensitivity(system, floquet, precone);
  system.setTotalDerivatives(false);
  const auto partial = adjointExponentSensitivity(system, floquet, precone);
  EXPECT_GT((total.d_exponent - partial.d_exponent).cwiseAbs().maxCoeff(), 1e-3);
}

}  // namespace
}  // namespace rotorsens::trim
