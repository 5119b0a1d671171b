// Floquet analysis against independent numbers: the paper's Table 1 (constant-system column, as
// ERRATA 4 says to assert), closed-form constant systems, and an independent RK4 integration.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "congruent_roots.hpp"
#include "reference_integration.hpp"
#include "rotorsens/floquet.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/gauss_kronrod.hpp"
#include "rotorsens/model_registry.hpp"
#include "rotorsens/models/constant_oscillators.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"
#include "rotorsens/panel_map.hpp"
#include "rotorsens/transition_matrix.hpp"

namespace rotorsens {
namespace {

using models::ConstantOscillators;
using models::FlappingBlade;
using models::RotorBodyHover;
using models::RotorBodyHoverMultiblade;

double distanceModuloI(Complex a, Complex b) { return distanceModuloHarmonics(a, b, kTwoPi); }

// The smallest distance (modulo i) from z to any entry of `set`.
double nearest(Complex z, const ComplexVector& set) {
  double best = INFINITY;
  for (Eigen::Index k = 0; k < set.size(); ++k) best = std::min(best, distanceModuloI(z, set(k)));
  return best;
}

double roundTo(double x, int digits) {
  const double scale = std::pow(10.0, digits);
  return std::round(x * scale) / scale;
}

// Table 1, constant-system column (γ = 5, ν_β = 1.1, I_p = 3, I_q = 4): Re ± Im to 4 decimals.
const double kTable1Constant[4][2] = {
    {-0.3125, 1.0547}, {-0.3057, 2.0549}, {-0.1674, 0.2207}, {-0.1519, 0.2942}};

TEST(Table1, ConstantSystemReproducesEveryPrintedDigit) {
  AutoDiffSystem<RotorBodyHoverMultiblade> system;
  Matrix A(10, 10);
  system.systemMatrix(0.0, A);
  Eigen::EigenSolver<Matrix> eigen(A);
  const ComplexVector lambda = eigen.eigenvalues();
  for (const auto& row : kTable1Constant)
    for (double sign : {+1.0, -1.0}) {
      bool found = false;
      for (Eigen::Index k = 0; k < lambda.size(); ++k)
        if (roundTo(lambda(k).real(), 4) == row[0] && roundTo(lambda(k).imag(), 4) == sign * row[1])
          found = true;
      EXPECT_TRUE(found) << "Table 1 root " << row[0] << " ± " << row[1] << "i not reproduced";
    }
  // The double zero (rigid body) that the table omits.
  int zeros = 0;
  for (Eigen::Index k = 0; k < lambda.size(); ++k) zeros += std::abs(lambda(k)) < 1e-10;
  EXPECT_EQ(zeros, 2);
}

TEST(Table1, PeriodicExponentsEqualConstantEigenvaluesModuloI) {
  AutoDiffSystem<RotorBodyHover> periodic;
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  Matrix A(10, 10);
  constant.systemMatrix(0.0, A);
  const ComplexVector reference = Eigen::EigenSolver<Matrix>(A).eigenvalues();
  const FloquetAnalysis analysis = analyzeFloquet(periodic);
  ASSERT_EQ(analysis.modes.size(), 10u);
  for (const auto& mode : analysis.modes) EXPECT_LE(nearest(mode.exponent, reference), 1e-9);
  for (Eigen::Index k = 0; k < reference.size(); ++k)
    EXPECT_LE(nearest(reference(k), analysis.exponents()), 1e-9);
  // The zero pair: multipliers 1 (rigid-body roll and pitch), flagged as a repeated root.
  int unit_multipliers = 0;
  for (const auto& mode : analysis.modes) unit_multipliers += std::abs(mode.multiplier - 1.0) < 1e-9;
  EXPECT_EQ(unit_multipliers, 2);
  bool zero_pair_flagged = false;
  for (const auto& pair : analysis.locked_pairs)
    zero_pair_flagged |= std::abs(analysis.modes[pair.first].multiplier - 1.0) < 1e-9 &&
                         std::abs(analysis.modes[pair.second].multiplier - 1.0) < 1e-9;
  EXPECT_TRUE(zero_pair_flagged);
}

// A mode damped far below the others (docs/models.md N-7): at γ = 50 the rotor-body's collective
// and cyclic flap roots near −6.05 have multipliers 3e-17 beside the body's 1, lost in one
// integration of Φ(T) (γ = 50 gave −5.3 + 0.5i, and the constant multiblade system a 27/rev
// branch). Segmented, both forms give the constant matrix's eigenvalues.
TEST(HeavilyDampedModes, SegmentedPeriodicAndMultibladeFormsGiveTheConstantEigenvalues) {
  for (double lock : {30.0, 50.0}) {
    AutoDiffSystem<RotorBodyHover> periodic;
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    for (PeriodicSystem* system : {static_cast<PeriodicSystem*>(&periodic), static_cast<PeriodicSystem*>(&constant)}) {
      system->setParameter("lock_number", lock);
      system->setParameter("nu_beta", 1.1);
      system->setParameter("roll_inertia", 3.0);
      system->setParameter("pitch_inertia", 4.0);
    }
    Matrix A(10, 10);
    constant.systemMatrix(0.0, A);
    const ComplexVector reference = Eigen::EigenSolver<Matrix>(A).eigenvalues();
    ASSERT_LT(reference.real().minCoeff(), -3.0) << "the case must have a heavily damped root";
    for (const PeriodicSystem* system : {static_cast<const PeriodicSystem*>(&periodic), static_cast<const PeriodicSystem*>(&constant)}) {
      const FloquetAnalysis analysis = analyzeFloquet(*system);
      EXPECT_GT(analysis.diagnostics.segments, 1) << "γ " << lock;
      for (const auto& mode : analysis.modes)
        EXPECT_LE(nearest(mode.exponent, reference), 1e-9 * (1 + std::abs(mode.exponent))) << "γ " << lock;
      for (Eigen::Index k = 0; k < reference.size(); ++k)
        EXPECT_LE(nearest(reference(k), analysis.exponents()), 1e-9 * (1 + std::abs(reference(k)))) << "γ " << lock;
      EXPECT_LE(analysis.diagnostics.periodicity_residual, 1e-9) << "γ " << lock;
    }
  }
}

// Liouville: det Φ(T) = exp ∫ tr A, and the flapping blade's tr A = −(γ/8)(1 + (4/3)μ sin ψ) has
// the mean −γ/8, so Σ Re λ = −γ/8 whatever μ, k_β. At γ = 40, μ = 0.7 one root is near −4.6,
// multiplier 3e-13 of the other's (it came out at −4.5928 for −4.5653 without segments).
// Segments restart Φ = I at σ_s = sT/m: Φ(ψ_j) = Φ(ψ_j, σ_s) G_s−1 ⋯ G_0 must equal the one-segment
// samples, for segment counts whose starts coincide with samples (jm/N integral: T j/N and
// T s/m may differ in the last bit, which CVODES refused as a target, CV_TOO_CLOSE).
TEST(HeavilyDampedModes, SegmentProductsEqualTheOneSegmentTransitionMatrix) {
  AutoDiffSystem<FlappingBlade> blade;  // moderately damped: one integration resolves Φ(ψ)
  for (const auto& [N, m] : {std::pair{128, 22}, std::pair{128, 24}, std::pair{128, 32}, std::pair{360, 15},
                             std::pair{33, 11}, std::pair{8, 14}}) {
    const TransitionMatrixHistory whole = integrateTransitionMatrix(blade, IntegratorOptions{}, N);
    const TransitionMatrixHistory segmented = integrateTransitionMatrix(blade, IntegratorOptions{}, N, nullptr, nullptr, m);
    ASSERT_EQ(segmented.phi.size(), whole.phi.size());
    ASSERT_EQ(segmented.segment_transitions.size(), static_cast<size_t>(m));
    std::vector<Matrix> start(m + 1, Matrix::Identity(2, 2));  // Φ(σ_s)
    for (int s = 0; s < m; ++s) start[s + 1] = segmented.segment_transitions[s] * start[s];
    for (size_t j = 0; j < whole.phi.size(); ++j) {
      const Matrix product = segmented.phi[j] * start[segmented.sample_segment[j]];
      EXPECT_LE((product - whole.phi[j]).norm(), 1e-10 * whole.phi[j].norm()) << "N " << N << ", m " << m << ", j " << j;
    }
    EXPECT_LE((start[m] - whole.phi.back()).norm(), 1e-10 * whole.phi.back().norm()) << "N " << N << ", m " << m;
  }
}

// A negative real multiplier of a segmented analysis is real, as the one-segment eigensolver gives
// it: Im λ exactly +1/2 per rev on the principal branch, not ±1/2 by the cyclic root's round-off,
// so the exponents do not depend on N or the integrator (γ = 40, μ = 0.7: both multipliers real
// and negative; the BDF run gave +1/2 and −1/2).
TEST(HeavilyDampedModes, NegativeRealMultipliersStayRealWhateverTheSettings) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 40.0);
  blade.setParameter("k_beta", 0.5);
  blade.setParameter("advance_ratio", 0.7);
  std::vector<FloquetOptions> settings(4);
  settings[1].azimuth_steps = 8;
  settings[2].integrator.method = IntegratorOptions::Method::Bdf;
  settings[3].branch = BranchRule::Principal;
  for (size_t c = 0; c < settings.size(); ++c) {
    const FloquetAnalysis analysis = analyzeFloquet(blade, settings[c]);
    EXPECT_GT(analysis.diagnostics.segments, 1) << "setting " << c;
    for (const auto& mode : analysis.modes) {
      EXPECT_LT(mode.multiplier.real(), 0) << "setting " << c;
      EXPECT_TRUE(mode.real_multiplier) << "setting " << c;
      EXPECT_EQ(mode.multiplier.imag(), 0.0) << "setting " << c;
      EXPECT_EQ(mode.principal_exponent.imag(), 0.5) << "setting " << c;
    }
  }
}

// A multiplier below round-off over each of the segments first chosen (e^{−36.6} over 1/17 of
// the period) gave no orbit of roots in the cyclic eigenproblem, and the analysis failed ("3
// principal roots for 4 multipliers"); more segments resolve it, to the closed form
// λ = −ζω ± iω√(1 − ζ²) of the constant oscillator.
TEST(HeavilyDampedModes, AMultiplierBelowRoundOffPerSegmentIsResolvedByMoreSegments) {
  AutoDiffSystem<ConstantOscillators> system;
  system.setParameter("frequency_2", 100.0);
  system.setParameter("damping_2", 0.99);
  const FloquetAnalysis analysis = analyzeFloquet(system);
  EXPECT_GT(analysis.diagnostics.segments, 17);
  const std::array<Complex, 2> expected = {Complex(-99.0, 100.0 * std::sqrt(1 - 0.99 * 0.99)),
                                           Complex(-0.05 * 0.7, 0.7 * std::sqrt(1 - 0.05 * 0.05))};
  ASSERT_EQ(analysis.modes.size(), 4u);
  for (const Complex& lambda : expected)
    for (const Complex& root : {lambda, std::conj(lambda)}) {
      double nearest = INFINITY;
      for (const auto& mode : analysis.modes) nearest = std::min(nearest, std::abs(mode.exponent - root));
      EXPECT_LT(nearest, 1e-8 * std::abs(root)) << root;
    }
}

TEST(HeavilyDampedModes, FlappingBladeExponentsSatisfyLiouvilleAtHighLockNumbers) {
  for (double lock : {25.0, 40.0, 50.0})
    for (double mu : {0.3, 0.7}) {
      AutoDiffSystem<FlappingBlade> blade;
      blade.setParameter("lock_number", lock);
      blade.setParameter("k_beta", 0.5);
      blade.setParameter("advance_ratio", mu);
      const FloquetAnalysis analysis = analyzeFloquet(blade);
      double sum = 0;
      for (const auto& mode : analysis.modes) sum += mode.exponent.real();
      EXPECT_NEAR(sum, -lock / 8, 1e-9) << "γ " << lock << ", μ " << mu;
    }
}

// Multipliers small in absolute terms, not only beside each other (docs/models.md N-7): the blade
// damped on both roots (γ = 50, k_β = 100) has |Λ| = e^{−2π·3.125} = 2.9e-9 for both, Φ(T)'s
// entries a few hundred times the default absolute tolerance 1e-14, and a multiplier ratio of 1:
// unsegmented it gave −3.125005 + 10.009483i at μ = 1 and −3.1249998 + 9.5516675i in hover. In
// hover the roots are −γ/16 ± i√(1 + k_β − γ²/256); at μ = 1 Liouville (Σ Re λ = −γ/8, a complex
// pair) fixes Re λ = −γ/16 and the RK4 integration, which has no absolute tolerance, the rest.
// The critically damped hover blade (γ = 16, k_β = 0: multipliers e^{−2π} = 1.9e-3, which the
// tolerance resolves) stays one segment: the Jordan basis of its double root needs Φ(T) (D-9).
TEST(HeavilyDampedModes, MultipliersSmallInAbsoluteTermsAreResolved) {
  const double lock = 50, stiffness = 100;
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", lock);
  blade.setParameter("k_beta", stiffness);
  const Complex hover(-lock / 16, std::sqrt(1 + stiffness - lock * lock / 256));
  for (double mu : {0.0, 1.0}) {
    blade.setParameter("advance_ratio", mu);
    const FloquetAnalysis analysis = analyzeFloquet(blade);
    EXPECT_GT(analysis.diagnostics.segments, 1) << "μ " << mu;
    const ComplexVector reference = testing::referencePrincipalExponents(blade, 20000);
    ASSERT_LE(std::abs(reference(0).real() + lock / 16), 1e-10) << "μ " << mu << ": the reference must be a damped pair";
    for (const auto& mode : analysis.modes) {
      EXPECT_LE(std::abs(mode.exponent.real() + lock / 16), 1e-9) << "μ " << mu << ": " << mode.exponent;
      EXPECT_LE(nearest(mode.exponent, reference), 1e-9) << "μ " << mu << ": " << mode.exponent;
      if (mu == 0)
        EXPECT_LE(std::min(distanceModuloI(mode.exponent, hover), distanceModuloI(mode.exponent, std::conj(hover))), 1e-9)
            << mode.exponent;
    }
  }
  blade.setParameter("lock_number", 16.0);
  blade.setParameter("k_beta", 0.0);
  blade.setParameter("advance_ratio", 0.0);
  EXPECT_EQ(analyzeFloquet(blade).diagnostics.segments, 1);
}

TEST(Table1, ConstantSystemThroughFloquetRecoversTheFixedFrameFrequencies) {
  // For a constant system the dominant harmonic of u = s e^{(λ−λ_p)ψ} is exactly λ − λ_p.
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  const FloquetAnalysis analysis = analyzeFloquet(constant);
  Matrix A(10, 10);
  constant.systemMatrix(0.0, A);
  const ComplexVector reference = Eigen::EigenSolver<Matrix>(A).eigenvalues();
  for (const auto& mode : analysis.modes) {
    double best = INFINITY;
    for (Eigen::Index k = 0; k < reference.size(); ++k) best = std::min(best, std::abs(mode.exponent - reference(k)));
    EXPECT_LE(best, 1e-9);
  }
}

// The hover rotor-body case c = {γ, ν_β, I_p, I_q}, in either form.
void setHoverCase(PeriodicSystem& system, const std::array<double, 4>& c) {
  system.setParameter("lock_number", c[0]);
  system.setParameter("nu_beta", c[1]);
  system.setParameter("roll_inertia", c[2]);
  system.setParameter("pitch_inertia", c[3]);
}

TEST(DominantBranch, AMotionAboveTheSamplesNyquistHarmonicKeepsItsOwnFrequency) {
  // N samples tell a harmonic only modulo N. The multiblade hover rotor at γ = 50, ν_β = 10,
  // I_p = 0.01, I_q = 100 has a cyclic-flap root at −0.0202 ± 122.27i (eigenvalues of its A):
  // on the default 128 samples it was reported at −0.0202 ± 5.73i, its class's member in bin ∓6.
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  setHoverCase(constant, {50.0, 10.0, 0.01, 100.0});
  Matrix A(10, 10);
  constant.systemMatrix(0.0, A);
  const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(A).eigenvalues();
  int fast = 0;
  const FloquetAnalysis analysis = analyzeFloquet(constant);
  for (const auto& mode : analysis.modes) {
    EXPECT_LE((eigenvalues.array() - mode.exponent).abs().minCoeff(), 1e-8) << mode.exponent;
    if (std::abs(mode.exponent.imag()) > 100) ++fast;
  }
  EXPECT_EQ(fast, 2);

  // The closed form of an oscillator at 20/rev on 8 samples (Nyquist 4/rev): −ζω ± iω√(1 − ζ²).
  AutoDiffSystem<ConstantOscillators> oscillators;
  oscillators.setParameter("frequency_1", 20.0);
  FloquetOptions eight;
  eight.azimuth_steps = 8;
  const auto& p = oscillators.parameters();
  const FloquetAnalysis coarse = analyzeFloquet(oscillators, eight);
  for (auto [w, z] : {std::pair{p.frequency_1, p.damping_1}, std::pair{p.frequency_2, p.damping_2}})
    for (const Complex expected : {Complex(-z * w, w * std::sqrt(1 - z * z)), Complex(-z * w, -w * std::sqrt(1 - z * z))}) {
      double best = INFINITY;
      for (const auto& mode : coarse.modes) best = std::min(best, std::abs(mode.exponent - expected));
      EXPECT_LE(best, 1e-9) << expected;
    }

  // A periodic system: the hovering flapping blade at k_β = 100 moves at √(101 − (γ/16)²) =
  // 10.0429/rev (λ = −γ/16 ± i√(ν_β² − (γ/16)²)); on 8 samples it was reported at ±2.04/rev.
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.0);
  blade.setParameter("k_beta", 100.0);
  const double gamma = blade.parameters().lock_number;
  const double frequency = std::sqrt(101.0 - gamma * gamma / 256.0);
  for (int N : {8, 9, 16, 128}) {
    FloquetOptions options;
    options.azimuth_steps = N;
    const FloquetAnalysis hover = analyzeFloquet(blade, options);
    ASSERT_EQ(hover.modes.size(), 2u);
    EXPECT_NEAR(hover.modes[0].exponent.real(), -gamma / 16, 1e-10) << N;
    EXPECT_NEAR(hover.modes[0].exponent.imag(), frequency, 1e-9) << N;
    EXPECT_NEAR(hover.modes[1].exponent.imag(), -frequency, 1e-9) << N;
  }

  // The rotating hover rotor at ν_β = 10: 16 samples give the branches 128 give (the blades at
  // 9.0 to 12.2/rev), the collective root's the multiblade form's −0.3125 ± 9.9951i.
  AutoDiffSystem<RotorBodyHover> rotating;
  rotating.setParameter("nu_beta", 10.0);
  FloquetOptions sixteen;
  sixteen.azimuth_steps = 16;
  const FloquetAnalysis fine = analyzeFloquet(rotating), few = analyzeFloquet(rotating, sixteen);
  ASSERT_EQ(fine.modes.size(), few.modes.size());
  double largest = 0;
  for (size_t k = 0; k < fine.modes.size(); ++k) {
    EXPECT_LE(std::abs(few.modes[k].exponent - fine.modes[k].exponent), 1e-9) << k << " " << few.modes[k].exponent;
    largest = std::max(largest, std::abs(fine.modes[k].exponent.imag()));
  }
  EXPECT_GT(largest, 9.0);
}

TEST(ClosedForm, ConstantSystemMultipliersAreExponentials) {
  AutoDiffSystem<ConstantOscillators> system;
  system.setParameter("coupling", 0.13);
  Matrix A(4, 4);
  system.systemMatrix(0.0, A);
  const Matrix expAT = (A * kTwoPi).exp();  // Eigen's matrix exponential: independent of CVODES
  const FloquetAnalysis analysis = analyzeFloquet(system);
  EXPECT_LE((analysis.monodromy - expAT).norm(), 1e-10);
  const ComplexVector lambda = Eigen::EigenSolver<Matrix>(A).eigenvalues();
  for (const auto& mode : analysis.modes) {
    double best = INFINITY;
    for (Eigen::Index k = 0; k < lambda.size(); ++k)
      best = std::min(best, std::abs(mode.multiplier - std::exp(lambda(k) * kTwoPi)));
    EXPECT_LE(best, 1e-10);
  }
}

TEST(ClosedForm, UncoupledOscillatorExponents) {
  AutoDiffSystem<ConstantOscillators> system;
  const auto& p = system.parameters();
  const FloquetAnalysis analysis = analyzeFloquet(system);
  for (auto [w, z] : {std::pair{p.frequency_1, p.damping_1}, std::pair{p.frequency_2, p.damping_2}}) {
    const Complex expected(-z * w, w * std::sqrt(1 - z * z));
    EXPECT_LE(nearest(expected, analysis.exponents()), 1e-10);
    EXPECT_LE(nearest(std::conj(expected), analysis.exponents()), 1e-10);
  }
}

TEST(FlappingBlade, PaperEigenvaluesAtMu03AndHover) {
  AutoDiffSystem<FlappingBlade> blade;
  FloquetOptions options;
  options.branch = BranchRule::Principal;
  const FloquetAnalysis principal = analyzeFloquet(blade, options);
  // λ₁ = −0.375 ± 0.016222i (principal), λ₂ = λ₁ ± i (dominant) — Table 4 footnotes, ERRATA 6.
  for (const auto& mode : principal.modes) {
    EXPECT_NEAR(mode.exponent.real(), -0.375, 5e-7);
    EXPECT_NEAR(std::abs(mode.exponent.imag()), 0.016222, 5e-7);
  }
  const FloquetAnalysis dominant = analyzeFloquet(blade);
  EXPECT_NEAR(dominant.modes[0].exponent.imag(), 1.016222, 5e-7);
  EXPECT_NEAR(dominant.modes[1].exponent.imag(), -1.016222, 5e-7);

  blade.setParameter("advance_ratio", 0.0);
  const FloquetAnalysis hover = analyzeFloquet(blade);
  EXPECT_NEAR(hover.modes[0].exponent.real(), -0.375, 1e-10);
  EXPECT_NEAR(hover.modes[0].exponent.imag(), 1.034106, 5e-7);
  EXPECT_NEAR(hover.modes[0].exponent.imag(), std::sqrt(1.21 - 0.375 * 0.375), 1e-10);
}

// Any parameter values, not only the paper's: CVODES against an independent RK4 integration.
TEST(IndependentIntegration, RandomParametersAgreeTo1e8) {
  std::mt19937 random(20261212);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 4; ++trial) {
    AutoDiffSystem<FlappingBlade> blade;
    blade.setParameter("lock_number", 2.0 + 8.0 * unit(random));
    blade.setParameter("k_beta", 0.5 * unit(random));
    blade.setParameter("advance_ratio", 0.5 * unit(random));
    AutoDiffSystem<RotorBodyHover> hover;
    hover.setParameter("lock_number", 2.0 + 8.0 * unit(random));
    hover.setParameter("nu_beta", 1.02 + 0.2 * unit(random));
    hover.setParameter("roll_inertia", 1.0 + 5.0 * unit(random));
    hover.setParameter("pitch_inertia", 1.0 + 5.0 * unit(random));
    for (const PeriodicSystem* system : {static_cast<const PeriodicSystem*>(&blade),
                                         static_cast<const PeriodicSystem*>(&hover)}) {
      const ComplexVector reference = testing::referencePrincipalExponents(*system, 6000);
      const FloquetAnalysis analysis = analyzeFloquet(*system);
      for (const auto& mode : analysis.modes)
        EXPECT_LE(nearest(mode.exponent, reference), 1e-8) << "trial " << trial;
    }
  }
}

// Derivatives at any parameter values: Eq. 24 against Richardson differences of the RK4 exponents.
TEST(IndependentIntegration, AdjointDerivativesMatchDifferencesOfReferenceExponents) {
  std::mt19937 random(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 3.0 + 6.0 * unit(random));
  blade.setParameter("k_beta", 0.4 * unit(random));
  blade.setParameter("advance_ratio", 0.1 + 0.3 * unit(random));
  FloquetOptions options;
  options.integrator.relative_tolerance = 1e-13;
  options.integrator.absolute_tolerance = 1e-15;
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  const auto all = selectParameters(blade, blade.parameterNames());
  const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
  for (int i = 0; i < all.size(); ++i) {
    auto exponentAt = [&](double value, Complex near) {
      auto copy = blade.clone();
      copy->setParameter(all.names[i], value);
      const ComplexVector reference = testing::referencePrincipalExponents(*copy, 4000);
      Complex best = reference(0);
      for (Eigen::Index k = 1; k < reference.size(); ++k)
        if (distanceModuloI(reference(k), near) < distanceModuloI(best, near)) best = reference(k);
      int m = 0;
      distanceModuloHarmonics(best, near, kTwoPi, &m);
      return best - Complex(0, m);
    };
    const double p = blade.parameter(all.names[i]), h = 1e-3;
    const Complex lambda = analysis.modes[0].exponent;
    auto central = [&](double step) { return (exponentAt(p + step, lambda) - exponentAt(p - step, lambda)) / (2 * step); };
    const Complex reference = (4.0 * central(h / 2) - central(h)) / 3.0;
    EXPECT_LE(std::abs(adjoint.d_exponent(0, i) - reference), 1e-8) << all.names[i];
  }
}

TEST(FloquetDiagnostics, PeriodicityQuadratureAndConditioning) {
  AutoDiffSystem<FlappingBlade> blade;
  const FloquetAnalysis analysis = analyzeFloquet(blade);
  EXPECT_LE(analysis.diagnostics.periodicity_residual, 1e-9);
  EXPECT_LE(analysis.diagnostics.normalization_quadrature, 1e-9);
  EXPECT_GE(analysis.diagnostics.max_condition_number, 1.0);
  EXPECT_GT(analysis.diagnostics.rhs_evaluations, 0);
  // V is biorthogonal to U (Eq. 20) and U is normalized (Eq. 28).
  for (size_t j = 0; j < analysis.U.size(); ++j)
    EXPECT_LE((analysis.V[j].transpose() * analysis.U[j] - ComplexMatrix::Identity(2, 2)).norm(), 1e-10);
  for (int k = 0; k < 2; ++k) {
    Complex integral = 0;
    for (const auto& U : analysis.U) integral += U.col(k).cwiseProduct(U.col(k)).sum();
    integral *= kTwoPi / analysis.U.size();
    EXPECT_LE(std::abs(integral - 1.0), 1e-12);
  }
}

// (T/M) Σ over every `stride`-th sample j of f(j): the periodic trapezoid rule on M = N/stride nodes.
template <class F>
auto trapezoid(int N, int stride, double T, F f) -> decltype(f(0)) {
  decltype(f(0)) sum = 0.0;
  for (int j = 0; j < N; j += stride) sum += f(j);
  return sum * (T * stride / N);
}

// The quadrature diagnostic is that of the integral each mode is normalized by: ∫uᵀu for Eq. 28,
// ∫uᴴu and the phase reference for the Hermitian modes. It was the N vs N/2 change of ∫uᵀu for
// every mode, on the principal branch, and the Hermitian modes' ∫uᵀu is ~1e-13: 0.0155 on the
// default rotating hover and 0.29 on the multiblade form at ν_β = 1, with every normalization
// holding to 1e-15. Here: round-off on both at N = 128 (the hover integrands have a few low
// harmonics), and on the flapping blade in forward flight at N = 8, where the rule's error is
// real, exactly the largest of the modes' own N vs N/2 changes, computed here from U.
TEST(FloquetDiagnostics, NormalizationQuadratureIsThatOfEachModesOwnIntegral) {
  AutoDiffSystem<RotorBodyHover> rotating;
  AutoDiffSystem<RotorBodyHoverMultiblade> multiblade;
  multiblade.setParameter("nu_beta", 1.0);
  EXPECT_LE(analyzeFloquet(rotating).diagnostics.normalization_quadrature, 1e-12);
  EXPECT_LE(analyzeFloquet(multiblade).diagnostics.normalization_quadrature, 1e-12);

  // The flapping blade in forward flight at N = 8: its u carries harmonics the half rule aliases.
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  for (NormalizationRule rule : {NormalizationRule::Equation28, NormalizationRule::Hermitian}) {
    FloquetOptions coarse;
    coarse.azimuth_steps = 8;
    coarse.normalization = rule;
    const FloquetAnalysis analysis = analyzeFloquet(blade, coarse);
    const int N = static_cast<int>(analysis.U.size());
    const double T = analysis.period;
    double largest = 0;
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      const auto u = [&](int j) { return ComplexVector(analysis.U[j].col(k)); };
      const EigenvectorNormalization& normalization = analysis.modes[k].normalization;
      const auto change = [](Complex full, Complex half) { return std::abs(full - half) / std::abs(full); };
      if (normalization.kind == EigenvectorNormalization::Kind::Transpose) {
        const auto transpose = [&](int j) { return Complex(u(j).transpose() * u(j)); };
        EXPECT_NEAR(std::abs(trapezoid(N, 1, T, transpose) - 1.0), 0.0, 1e-12) << "mode " << k;
        largest = std::max(largest, change(trapezoid(N, 1, T, transpose), trapezoid(N, 2, T, transpose)));
      } else {
        const auto power = [&](int j) { return Complex(u(j).squaredNorm()); };
        const auto coefficient = [&](int j) {
          return u(j)(normalization.phase_state) * std::exp(Complex(0, -normalization.phase_harmonic * analysis.azimuths[j]));
        };
        EXPECT_NEAR(std::abs(trapezoid(N, 1, T, power) - 1.0), 0.0, 1e-12) << "mode " << k;
        EXPECT_NEAR(std::arg(trapezoid(N, 1, T, coefficient)), 0.0, 1e-12) << "mode " << k;
        largest = std::max({largest, change(trapezoid(N, 1, T, power), trapezoid(N, 2, T, power)),
                            change(trapezoid(N, 1, T, coefficient), trapezoid(N, 2, T, coefficient))});
      }
    }
    EXPECT_GE(largest, 1e-6);  // N = 8 does not resolve the integrands: a real error to measure
    EXPECT_NEAR(analysis.diagnostics.normalization_quadrature, largest, 1e-9 * largest);
  }
}

// Forcing Eq. 28 on the rotating hover: its six cyclic modes (three pairs; Σ_m e^{2iψ_m} = 0 over
// the three blades) have ∫uᵀu ~ 1e-14 ∫uᴴu, and scaling by it wrote |u| ~ 4e6 and dU/dp ~ 1e10
// silently. Such a mode is normalized Hermitian as the automatic rule does (the same U), and a
// note names it; every other mode keeps Eq. 28.
TEST(Normalization, ForcedEquation28FallsBackToHermitianWhereItIsDegenerate) {
  AutoDiffSystem<RotorBodyHover> rotating;
  FloquetOptions forced;
  forced.normalization = NormalizationRule::Equation28;
  const FloquetAnalysis analysis = analyzeFloquet(rotating, forced);
  const FloquetAnalysis automatic = analyzeFloquet(rotating);
  EXPECT_TRUE(automatic.notes.empty());
  const int N = static_cast<int>(analysis.U.size());
  const double T = analysis.period;
  int degenerate = 0;
  for (size_t k = 0; k < analysis.modes.size(); ++k) {
    const auto u = [&](int j) { return ComplexVector(analysis.U[j].col(k)); };
    const Complex transpose = trapezoid(N, 1, T, [&](int j) { return Complex(u(j).transpose() * u(j)); });
    const double power = trapezoid(N, 1, T, [&](int j) { return u(j).squaredNorm(); });
    const std::string prefix = "mode " + std::to_string(k) + " (";
    const bool noted = std::any_of(analysis.notes.begin(), analysis.notes.end(),
                                   [&](const std::string& note) { return note.rfind(prefix, 0) == 0; });
    if (analysis.modes[k].normalization.kind == EigenvectorNormalization::Kind::Transpose) {
      EXPECT_NEAR(std::abs(transpose - 1.0), 0.0, 1e-12) << "mode " << k;
      EXPECT_GE(std::abs(transpose), 1e-6 * power) << "mode " << k;
      EXPECT_FALSE(noted) << "mode " << k;
    } else {
      ++degenerate;
      EXPECT_NEAR(power, 1.0, 1e-12) << "mode " << k;
      EXPECT_LT(std::abs(transpose), 1e-6 * power) << "mode " << k;
      EXPECT_TRUE(noted) << "mode " << k;
    }
    for (int j = 0; j < N; ++j) EXPECT_LE((u(j) - automatic.U[j].col(k)).norm(), 1e-12) << "mode " << k << ", node " << j;
  }
  EXPECT_EQ(degenerate, 6);
  EXPECT_EQ(analysis.notes.size(), static_cast<size_t>(degenerate));
}

TEST(FloquetDiagnostics, BiorthogonalModalMatricesOnTheHoverRotorBody) {
  // V(ψ_j) comes from a real LU of Φ(ψ_j) and S⁻¹ (not from inverting U): check Eq. 20 directly.
  AutoDiffSystem<RotorBodyHover> rotor;
  const FloquetAnalysis analysis = analyzeFloquet(rotor);
  for (size_t j = 0; j < analysis.U.size(); ++j)
    EXPECT_LE((analysis.V[j].transpose() * analysis.U[j] - ComplexMatrix::Identity(10, 10)).norm(), 1e-9) << "node " << j;
}

// The free body's roll and pitch angles do not enter A(ψ) (no restoring moment in hover), so
// e_αx and e_αy are eigenvectors of Φ(T) with multiplier 1: a semi-simple double root. Whatever
// mixture the eigensolver returns, the modes must come out as those two motions, one labelled
// body roll and one body pitch (each with its own participation), biorthogonal as every other mode.
TEST(RepeatedRoot, FreeBodyRollAndPitchAreSeparateModesWithTheirOwnLabels) {
  for (int multiblade = 0; multiblade < 2; ++multiblade) {
    std::unique_ptr<PeriodicSystem> rotor;
    if (multiblade) rotor = std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>();
    else rotor = std::make_unique<AutoDiffSystem<RotorBodyHover>>();
    for (double lock : {5.0, 8.0}) {
      rotor->setParameter("lock_number", lock);
      const FloquetAnalysis analysis = analyzeFloquet(*rotor);
      std::vector<std::string> labels;
      for (int state : {3, 4}) {  // α_x, α_y
        int found = -1;
        for (size_t k = 0; k < analysis.modes.size(); ++k) {
          const ComplexVector s = analysis.eigenvectors.col(k).normalized();
          if (std::abs(std::abs(s(state)) - 1.0) < 1e-9) found = static_cast<int>(k);
        }
        ASSERT_GE(found, 0) << "no eigenvector along state " << state << " (multiblade " << multiblade << ", γ " << lock << ")";
        EXPECT_NEAR(std::abs(analysis.modes[found].multiplier - 1.0), 0.0, 1e-9);
        EXPECT_GT(analysis.modes[found].participation(state), 0.99);
        labels.push_back(analysis.modes[found].label);
      }
      EXPECT_EQ(labels[0], "body roll") << "multiblade " << multiblade << ", γ " << lock;
      EXPECT_EQ(labels[1], "body pitch") << "multiblade " << multiblade << ", γ " << lock;
      for (size_t j = 0; j < analysis.U.size(); j += 16)
        EXPECT_LE((analysis.V[j].transpose() * analysis.U[j] - ComplexMatrix::Identity(10, 10)).norm(), 1e-9);
    }
  }
}

// Φ(T) = e^{AT}: two eigenvalues of A congruent modulo i give one multiplier, and every basis of
// its eigenspace diagonalizes Φ(T), but only A's own eigenvectors are modes of the system. The
// pivoted basis (for A's own repeated eigenvalues, the free body's zeros above) mixed them: the
// multiblade hover rotor's cyclic pair −0.1976 ± 1.5i got eigenvectors aligned 0.77 and 0.64 with
// A's, the coupled oscillators' normal modes 0.9968 (with u(ψ) carrying two harmonics). Against
// A's eigen-decomposition, on either branch: every mode's eigenvector is one of A's (the
// residual of A s = λ s), its system_eigenvalue that λ, on the dominant branch its exponent too,
// and its periodic eigenvector is constant over the period.
TEST(RepeatedRoot, ATimeInvariantSystemsCongruentRootsAreTheEigenvectorsOfA) {
  for (const auto& system : testing::congruentTimeInvariantSystems()) {
    const testing::SystemEigenReference reference = testing::systemEigenReference(*system, {});
    ASSERT_TRUE(testing::hasCongruentEigenvalues(reference, system->period()));
    const double size = reference.A.norm();
    for (BranchRule branch : {BranchRule::Dominant, BranchRule::Principal}) {
      FloquetOptions options;
      options.branch = branch;
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      int congruent = 0;
      for (const auto& pair : analysis.locked_pairs) congruent += branch == BranchRule::Principal || pair.harmonic != 0;
      ASSERT_GT(congruent, 0);
      for (size_t k = 0; k < analysis.modes.size(); ++k) {
        const FloquetMode& mode = analysis.modes[k];
        double residual = 0;
        const int j = testing::eigenvalueOf(reference, analysis.eigenvectors.col(k), &residual);
        const std::string where = system->parameterNames()[0] + " system, mode " + std::to_string(k) +
                                  (branch == BranchRule::Dominant ? " (dominant)" : " (principal)");
        EXPECT_LE(residual, 1e-9 * size) << where << ": not an eigenvector of A";
        EXPECT_LE(std::abs(mode.system_eigenvalue - reference.values(j)), 1e-9 * size) << where << " " << mode.system_eigenvalue;
        EXPECT_LE(distanceModuloI(mode.exponent, reference.values(j)), 1e-9 * size) << where;
        if (branch == BranchRule::Dominant) {
          EXPECT_LE(std::abs(mode.exponent - reference.values(j)), 1e-9 * size) << where << " " << mode.exponent;
          for (size_t s = 1; s < analysis.U.size(); ++s)
            EXPECT_LE((analysis.U[s].col(k) - analysis.U[0].col(k)).norm(), 1e-8 * analysis.U[0].col(k).norm()) << where << ", sample " << s;
        }
      }
    }
  }
}

// A hover mode in blade coordinates is the multiblade mode seen from the rotating frame. Every
// blade carries a body mode's whirl, so a participation summed over the three blades made body
// modes "rotor flap" (the body roll pair at -0.0882/rev at γ = 2.88, ν_β = 1.22, I_p = 7.76,
// I_q = 2.92, labelled body roll by the multiblade form). Measured in multiblade coordinates
// (RotorBodyHover::participationCoordinates) the periodic form's participations are the constant
// form's, root by root, and so are the labels; with or without the modal matrices.
TEST(ModeLabels, PeriodicAndMultibladeHoverFormsLabelEveryRootAlike) {
  std::vector<std::array<double, 4>> cases = {{5.0, 1.1, 3.0, 4.0}, {2.881, 1.2237, 7.7559, 2.9232}};
  std::mt19937 random(11);
  std::uniform_real_distribution<double> lock(1.0, 15.0), nu(0.8, 1.3), inertia(0.5, 10.0);
  for (int i = 0; i < 6; ++i) cases.push_back({lock(random), nu(random), inertia(random), inertia(random)});
  // The periodic form names the rotor's share "rotor flap"; the multiblade form says which flap.
  auto common = [](const std::string& label) { return label.find("flap") != std::string::npos ? std::string("rotor flap") : label; };
  int body_modes = 0;
  for (const auto& c : cases) {
    AutoDiffSystem<RotorBodyHover> periodic;
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    setHoverCase(periodic, c);
    setHoverCase(constant, c);
    FloquetOptions plain;
    plain.modal_matrices = false;
    const FloquetAnalysis rotating = analyzeFloquet(periodic), rotating_plain = analyzeFloquet(periodic, plain);
    const FloquetAnalysis multiblade = analyzeFloquet(constant);
    const std::string where = "γ " + std::to_string(c[0]) + ", ν_β " + std::to_string(c[1]) + ", I_p " +
                              std::to_string(c[2]) + ", I_q " + std::to_string(c[3]);
    ASSERT_EQ(rotating.modes.size(), multiblade.modes.size());
    for (size_t k = 0; k < rotating.modes.size(); ++k) {
      const FloquetMode& mode = rotating.modes[k];
      EXPECT_EQ(mode.label, rotating_plain.modes[k].label) << where << ", mode " << k;
      // The constant root equal modulo i (1/rev) with the closest participation (the double zero
      // root of the free body is two such roots).
      int match = -1;
      double best = INFINITY;
      for (size_t j = 0; j < multiblade.modes.size(); ++j) {
        const Complex d = mode.exponent - multiblade.modes[j].exponent;
        if (std::abs(d.real()) + std::abs(d.imag() - std::round(d.imag())) > 1e-7) continue;
        const double distance = (mode.participation - multiblade.modes[j].participation).lpNorm<Eigen::Infinity>();
        if (distance < best) best = distance, match = static_cast<int>(j);
      }
      ASSERT_GE(match, 0) << where << ": no constant root for " << mode.exponent;
      EXPECT_LE(best, 1e-6) << where << ", mode " << k;
      EXPECT_EQ(mode.label, common(multiblade.modes[match].label)) << where << ", mode " << k << " " << mode.exponent;
      body_modes += mode.label.rfind("body", 0) == 0 && std::abs(mode.multiplier - 1.0) > 1e-6;
    }
  }
  EXPECT_GT(body_modes, 0);  // coupled body modes, not only the free body's zero roots, are found
}

// A spec's objective mode is checked against the labels a model declares (possibleModeLabels)
// before anything runs. The declaration must hold every label the analyses give, and nothing
// else: over hover cases with coupled body modes each form's declared labels are all seen.
TEST(ModeLabels, EveryModelDeclaresExactlyTheLabelsItsAnalysesGive) {
  std::vector<std::array<double, 4>> cases = {{5.0, 1.1, 3.0, 4.0},
                                              {2.881, 1.2237, 7.7559, 2.9232},
                                              {8.779232600891262, 1.108426488249982, 1.0, 30.0},
                                              {18.195100317788043, 1.2592148136198245, 30.0, 0.5}};
  // values: hover cases, or one empty case (the model's defaults).
  auto seenLabels = [](PeriodicSystem& system, const std::vector<std::array<double, 4>>& values, bool hover) {
    std::set<std::string> seen;
    const std::vector<std::string> declared = system.possibleModeLabels();
    for (const auto& c : values) {
      if (hover) setHoverCase(system, c);
      for (const FloquetMode& mode : analyzeFloquet(system).modes) {
        EXPECT_NE(std::find(declared.begin(), declared.end(), mode.label), declared.end()) << mode.label;
        seen.insert(mode.label);
      }
    }
    return seen;
  };
  for (const std::string& name : {"rotor_body_hover", "rotor_body_hover_multiblade"}) {
    auto system = makePeriodicModel(name);
    const std::vector<std::string> declared = system->possibleModeLabels();
    EXPECT_EQ(seenLabels(*system, cases, true), std::set<std::string>(declared.begin(), declared.end())) << name;
  }
  for (const std::string& name : {"flapping_blade", "constant_oscillators"}) {
    auto system = makePeriodicModel(name);
    const std::vector<std::string> declared = system->possibleModeLabels();
    EXPECT_EQ(seenLabels(*system, {{}}, false), std::set<std::string>(declared.begin(), declared.end())) << name;
  }
}

// A real root was labelled by the combined participation of itself and the adjacent real root of
// its sign (pairPartners' real "pair"): at γ = 8.78, ν_β = 1.108, I_p = 1, I_q = 30 the root
// −0.0256, 72% body pitch, was "cyclic flap (cos)" ("rotor flap" in the rotating form) beside the
// −0.511 cyclic flap root. Its own participation, from the eigenvector of the multiblade form's A
// (a constant system's u is its eigenvector), must decide: in both forms, for every real root.
TEST(ModeLabels, ARealRootIsLabelledByItsOwnParticipation) {
  const std::vector<std::array<double, 4>> cases = {{8.779232600891262, 1.108426488249982, 1.0, 30.0},
                                                    {11.563518105983686, 1.2471561653193026, 1.0, 30.0},
                                                    {18.195100317788043, 1.2592148136198245, 30.0, 0.5},
                                                    {19.044889105823874, 1.526506623785866, 10.0, 30.0}};
  const char* flap_names[] = {"collective flap", "cyclic flap (cos)", "cyclic flap (sin)"};
  int real_roots = 0, body_beside_flap = 0;
  for (const auto& c : cases) {
    AutoDiffSystem<RotorBodyHover> periodic;
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    setHoverCase(periodic, c);
    setHoverCase(constant, c);
    Matrix A(10, 10);
    constant.systemMatrix(0.0, A);
    const Eigen::EigenSolver<Matrix> eigen(A);
    const FloquetAnalysis multiblade = analyzeFloquet(constant), rotating = analyzeFloquet(periodic);
    const std::string where = "γ " + std::to_string(c[0]) + ", ν_β " + std::to_string(c[1]);
    std::vector<std::string> real_labels;
    for (const FloquetMode& mode : multiblade.modes) {
      if (!mode.real_multiplier || std::abs(mode.exponent) < 1e-8) continue;  // not the free body's zeros
      Eigen::Index j;
      (eigen.eigenvalues().array() - mode.exponent).abs().minCoeff(&j);
      ASSERT_LT(std::abs(eigen.eigenvalues()(j) - mode.exponent), 1e-9) << where;
      const ComplexVector s = eigen.eigenvectors().col(j);
      double share[5];  // β₀, β₁c, β₁s, α_x, α_y: displacement and rate
      for (int d = 0; d < 5; ++d) share[d] = std::abs(s(d)) + std::abs(s(5 + d));
      const double rotor = share[0] + share[1] + share[2];
      std::string expected = share[3] >= share[4] ? "body roll" : "body pitch";
      if (rotor >= share[3] && rotor >= share[4]) expected = flap_names[std::max_element(share, share + 3) - share];
      EXPECT_EQ(mode.label, expected) << where << ", λ = " << mode.exponent;
      real_labels.push_back(expected);
      ++real_roots;
      // The same root (equal modulo i) in the rotating form, whose labels say "rotor flap".
      int found = 0;
      for (const FloquetMode& other : rotating.modes)
        if (distanceModuloHarmonics(other.exponent, mode.exponent, kTwoPi) < 1e-7) {
          ++found;
          EXPECT_EQ(other.label, expected.find("flap") != std::string::npos ? "rotor flap" : expected) << where;
        }
      EXPECT_EQ(found, 1) << where << ", λ = " << mode.exponent;
    }
    // The case that went wrong: a body root beside a flap root of the same sign.
    const bool body = std::any_of(real_labels.begin(), real_labels.end(), [](const std::string& l) { return l.rfind("body", 0) == 0; });
    const bool flap = std::any_of(real_labels.begin(), real_labels.end(), [](const std::string& l) { return l.find("flap") != std::string::npos; });
    body_beside_flap += body && flap;
  }
  EXPECT_EQ(real_roots, 8);
  EXPECT_GE(body_beside_flap, 1);
}

TEST(AdjointQuadrature, NestedLevelsStopEarlyOnlyWhereTheFullRuleAgrees) {
  // Eq. 24 by the plain periodic trapezoid rule over all N nodes, written out here, against the
  // library's nested levels, which stop when two agree: the hover integrand is smooth, so fewer
  // nodes suffice, and the answer must not change.
  AutoDiffSystem<RotorBodyHover> rotor;
  const FloquetAnalysis analysis = analyzeFloquet(rotor);
  const ParameterSelection all = selectParameters(rotor, rotor.parameterNames());
  const ExponentSensitivity adaptive = adjointExponentSensitivity(rotor, analysis, all);
  const int N = static_cast<int>(analysis.azimuths.size());
  EXPECT_LT(adaptive.quadrature_nodes, N);
  ComplexMatrix full = ComplexMatrix::Zero(10, all.size());
  Matrix A;
  std::vector<Matrix> dA;
  for (int j = 0; j < N; ++j) {
    rotor.systemMatrixDerivatives(analysis.azimuths[j], all.indices, A, dA);
    for (int i = 0; i < all.size(); ++i)
      full.col(i) += (analysis.V[j].transpose() * (dA[i].cast<Complex>() * analysis.U[j])).diagonal() / double(N);
  }
  const auto clusters = repeatedMultiplierClusters(analysis);
  int checked = 0;
  for (int k = 0; k < 10; ++k) {
    bool clustered = false;
    for (const auto& c : clusters) clustered |= std::find(c.begin(), c.end(), k) != c.end();
    if (clustered) continue;  // repeated roots: the library diagonalizes the cluster block
    ++checked;
    for (int i = 0; i < all.size(); ++i)
      EXPECT_LE(std::abs(adaptive.d_exponent(k, i) - full(k, i)), 1e-12 * std::max(1.0, std::abs(full(k, i))))
          << "mode " << k << " " << all.names[i];
  }
  EXPECT_GE(checked, 6);
}

TEST(AdjointQuadrature, PanelsAgreeWithTheConvergedTrapezoidWhereTheNodesCannotCheckIt) {
  // With an odd N the trapezoid levels cannot be compared, so Eq. 24 goes to the adaptive panels
  // (Φ interpolated between the samples, U and V rebuilt there). On the smooth hover rotor-body
  // (with its repeated body roots, whose cluster blocks the panels integrate too) and the flapping
  // blade in forward flight they must give what the converged trapezoid rule gives at N = 128.
  auto check = [](const PeriodicSystem& system, int odd_steps) {
    FloquetOptions odd;
    odd.azimuth_steps = odd_steps;
    const FloquetAnalysis reference_analysis = analyzeFloquet(system);
    const FloquetAnalysis odd_analysis = analyzeFloquet(system, odd);
    const ParameterSelection all = selectParameters(system, system.parameterNames());
    const ExponentSensitivity reference = adjointExponentSensitivity(system, reference_analysis, all);
    const ExponentSensitivity panels = adjointExponentSensitivity(system, odd_analysis, all);
    ASSERT_EQ(reference.quadrature_panels, 0);
    ASSERT_LE(reference.quadrature_error, kAdjointQuadratureTolerance);
    EXPECT_GT(panels.quadrature_panels, 0);
    EXPECT_LE(panels.quadrature_error, kAdjointAdaptiveTolerance);
    // N above kAdjointTrapezoidMaxNodes with no coarser level: the panels alone, not all N nodes.
    if (odd_steps > kAdjointTrapezoidMaxNodes) EXPECT_EQ(panels.quadrature_nodes % 15, 0) << panels.quadrature_nodes;
    for (Eigen::Index k = 0; k < reference.d_exponent.rows(); ++k)
      for (int i = 0; i < all.size(); ++i)
        EXPECT_LE(std::abs(panels.d_exponent(k, i) - reference.d_exponent(k, i)),
                  1e-10 * std::max(1.0, std::abs(reference.d_exponent(k, i))))
            << "mode " << k << " " << all.names[i];
  };
  AutoDiffSystem<RotorBodyHover> rotor;
  ASSERT_FALSE(repeatedMultiplierClusters(analyzeFloquet(rotor)).empty());
  check(rotor, 45);
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  check(blade, 45);
  check(blade, 1023);
}

template <int N>
void expectKronrodExactness() {
  // Closed form: ∫₋₁¹ x^d dx = 2/(d+1) for even d, 0 for odd d. The (2N+1)-point Kronrod rule is
  // exact through degree 3N+1 (and the next odd degree, by symmetry) and not beyond; the embedded
  // Gauss rule through 2N−1, on the Gauss–Legendre nodes.
  const GaussKronrodRule<N>& rule = gaussKronrod<N>();
  const GaussLegendreRule<N>& gauss = gaussLegendre<N>();
  int gauss_nodes = 0;
  for (int i = 0; i < rule.size; ++i) {
    EXPECT_GT(rule.weight[i], 0.0);
    if (i > 0) EXPECT_LT(rule.node[i - 1], rule.node[i]);
    if (rule.gauss_weight[i] != 0.0) {
      ++gauss_nodes;
      bool on_gauss_node = false;
      for (int g = 0; g < N; ++g) on_gauss_node |= std::abs(rule.node[i] - gauss.node[g]) < 1e-15;
      EXPECT_TRUE(on_gauss_node) << rule.node[i];
    }
  }
  EXPECT_EQ(gauss_nodes, N);
  auto integrate = [&](const double* weights, int degree) {
    double sum = 0;
    for (int i = 0; i < rule.size; ++i) sum += weights[i] * std::pow(rule.node[i], degree);
    return sum;
  };
  auto exact = [](int degree) { return degree % 2 ? 0.0 : 2.0 / (degree + 1); };
  for (int d = 0; d <= 3 * N + 1; ++d) EXPECT_NEAR(integrate(rule.weight, d), exact(d), 1e-14) << "Kronrod, degree " << d;
  for (int d = 0; d <= 2 * N - 1; ++d) EXPECT_NEAR(integrate(rule.gauss_weight, d), exact(d), 1e-14) << "Gauss, degree " << d;
  const int beyond = (3 * N + 2) % 2 == 0 ? 3 * N + 2 : 3 * N + 3;
  EXPECT_GT(std::abs(integrate(rule.weight, beyond) - exact(beyond)), 1e-12) << "degree " << beyond;
}

TEST(GaussKronrod, ExactThroughDegree3NPlus1WithTheGaussRuleEmbedded) {
  expectKronrodExactness<7>();
  expectKronrodExactness<8>();
  expectKronrodExactness<10>();
}

TEST(GaussKronrod, PartialIntegralWeightsIntegrateTheInterpolantUpToAnyPoint) {
  // Closed form: ∫₋₁ᵗ x^d dx = (t^(d+1) − (−1)^(d+1))/(d+1), exact through the interpolant's
  // degree 2N = 14; at t = 1 the weights are the Kronrod weights; beyond degree 14 they are not exact.
  const GaussKronrodRule<7>& rule = gaussKronrod<7>();
  double w[GaussKronrodRule<7>::size];
  for (double t : {-1.0, -0.73, -0.2, 0.0, 0.31, 0.9, 1.0}) {
    partialIntegralWeights(rule, t, w);
    for (int d = 0; d <= 14; ++d) {
      double sum = 0;
      for (int g = 0; g < rule.size; ++g) sum += w[g] * std::pow(rule.node[g], d);
      EXPECT_NEAR(sum, (std::pow(t, d + 1) - std::pow(-1.0, d + 1)) / (d + 1), 1e-14) << "t " << t << " degree " << d;
    }
  }
  partialIntegralWeights(rule, 1.0, w);
  for (int g = 0; g < rule.size; ++g) EXPECT_NEAR(w[g], rule.weight[g], 1e-15);
  partialIntegralWeights(rule, 0.31, w);
  double sum = 0;
  for (int g = 0; g < rule.size; ++g) sum += w[g] * std::pow(rule.node[g], 15);
  EXPECT_GT(std::abs(sum - (std::pow(0.31, 16) - 1.0) / 16), 1e-10);
}

// The Kronrod sum of f over a panel, its rule applied in the panel's variable (as the adjoint's panels do).
template <class F>
double kronrodOnPanel(const PanelMap& map, F&& f) {
  const GaussKronrodRule<7>& rule = gaussKronrod<7>();
  const double middle = 0.5 * (map.s_begin + map.s_end), half = 0.5 * (map.s_end - map.s_begin);
  double sum = 0;
  for (int g = 0; g < rule.size; ++g) {
    const double s = middle + half * rule.node[g];
    sum += half * rule.weight[g] * map.jacobian(s) * f(map.psi(s));
  }
  return sum;
}

TEST(PanelMap, StartingPanelsTileThePeriodAndBreakAtEachFeature) {
  const double T = kTwoPi;
  // Without features: the equal panels, exactly.
  const auto equal = startingPanels(T, 16, 8, {});
  ASSERT_EQ(equal.size(), 16u);
  for (int p = 0; p < 16; ++p) {
    EXPECT_EQ(equal[p].begin, T * p / 16);
    EXPECT_EQ(equal[p].end, T * (p + 1) / 16);
    EXPECT_FALSE(equal[p].mapped());
  }
  // Features (one given twice, one beyond T, one beside a grid point): the panels tile [0, T],
  // each centre is a break with sinh-mapped panels on both sides, and the grid point within a
  // quarter panel of a centre is gone.
  const std::vector<IntegrandFeature> features{{3.4, 0.004}, {3.41, 0.01}, {3.4, 0.002}, {T + 1.0, 0.1},
                                               {T / 8 + 0.01, 0.05}};
  const auto panels = startingPanels(T, 16, 8, features);
  EXPECT_EQ(panels.front().begin, 0.0);
  EXPECT_EQ(panels.back().end, T);
  for (size_t p = 0; p + 1 < panels.size(); ++p) EXPECT_EQ(panels[p].end, panels[p + 1].begin) << p;
  for (const auto& panel : panels) {
    EXPECT_LT(panel.begin, panel.end);
    EXPECT_NEAR(panel.psi(panel.s_begin), panel.begin, 1e-14);
    EXPECT_NEAR(panel.psi(panel.s_end), panel.end, 1e-14);
    EXPECT_NEAR(panel.toS(panel.psi(0.3 * panel.s_begin + 0.7 * panel.s_end)), 0.3 * panel.s_begin + 0.7 * panel.s_end,
                1e-12);
  }
  for (double centre : {3.4, 3.41, 1.0, T / 8 + 0.01}) {
    int beside = 0;
    for (const auto& panel : panels)
      if ((panel.begin == centre || panel.end == centre) && panel.mapped() && panel.centre == centre) ++beside;
    EXPECT_EQ(beside, 2) << centre;
  }
  for (const auto& panel : panels)
    if (panel.mapped() && panel.centre == 3.4) EXPECT_EQ(panel.width, 0.002);  // the narrowest of a centre's
  bool kept_half = false;  // 0.26 from 3.4: more than a quarter panel (0.196)
  for (const auto& panel : panels) {
    EXPECT_NE(panel.begin, T / 8) << "a sliver beside the centre at T/8 + 0.01";
    kept_half = kept_half || panel.begin == T / 2;
  }
  EXPECT_TRUE(kept_half);
  // 9 grid points less the one dropped (T/8), 4 centres: 12 breaks, 11 intervals, of which the two
  // between adjacent centres (T/8 + 0.01 and 1.0, 3.4 and 3.41) are split at their middles.
  EXPECT_EQ(panels.size(), 13u);
  // Bisection in s: the halves share the middle and tile the panel.
  for (const auto& panel : panels) {
    const auto halves = panel.bisect();
    EXPECT_EQ(halves.first.begin, panel.begin);
    EXPECT_EQ(halves.second.end, panel.end);
    EXPECT_EQ(halves.first.end, halves.second.begin);
    EXPECT_EQ(halves.first.s_end, 0.5 * (panel.s_begin + panel.s_end));
  }
}

TEST(PanelMap, TheSinhMapIntegratesANearlySingularPeakToRoundOffWhateverItsWidth) {
  // f(ψ) = w/((ψ − c)² + w²), poles at c ± iw: ∫_a^b f = atan((b − c)/w) − atan((a − c)/w). In
  // ψ = c + w sinh(s) the poles are at s = ±iπ/2 for any w (the integrand in s is 1/cosh s), so
  // pieces of the same length in s converge alike; the panel's length in s grows only as
  // asinh(L/w). Bisected in s into pieces no longer than 1.5, each mapped panel of startingPanels
  // is exact to round-off; the same number of nodes on equal pieces in ψ are far off. Round-off
  // here is that of ψ itself: a node holds ψ − c only to ε·c, a relative error ε·c/w of the
  // integrand beside the centre (7e-8 at w = 1e-8; a system evaluated at ψ has the same limit),
  // which left errors of 0.06 ε·c/w at most.
  const double c = 3.4;
  for (double w : {1e-2, 4e-3, 1e-3, 1e-5, 1e-8}) {
    auto f = [&](double psi) { return w / ((psi - c) * (psi - c) + w * w); };
    int mapped_panels = 0;
    for (const auto& panel : startingPanels(kTwoPi, 16, 16, {{c, w}})) {
      if (!panel.mapped()) continue;
      ++mapped_panels;
      const double exact = std::atan((panel.end - c) / w) - std::atan((panel.begin - c) / w);
      std::vector<PanelMap> in_s{panel};
      for (;;) {  // bisect the longest in s until none is longer than 1.5
        auto longest = std::max_element(in_s.begin(), in_s.end(), [](const PanelMap& a, const PanelMap& b) {
          return a.s_end - a.s_begin < b.s_end - b.s_begin;
        });
        if (longest->s_end - longest->s_begin <= 1.5) break;
        const auto halves = longest->bisect();
        *longest = halves.first;
        in_s.push_back(halves.second);
      }
      double mapped = 0, plain = 0;
      for (const auto& piece : in_s) mapped += kronrodOnPanel(piece, f);
      for (size_t k = 0; k < in_s.size(); ++k) {
        const double a = panel.begin + (panel.end - panel.begin) * k / in_s.size();
        const double b = panel.begin + (panel.end - panel.begin) * (k + 1) / in_s.size();
        plain += kronrodOnPanel(plainPanel(a, b), f);
      }
      const double representable = std::numeric_limits<double>::epsilon() * c / w;
      EXPECT_NEAR(mapped, exact, (1e-13 + 0.1 * representable) * std::abs(exact)) << "w " << w << " pieces " << in_s.size();
      if (w <= 1e-3) EXPECT_GT(std::abs(plain - exact), 1e-4 * std::abs(exact)) << "w " << w;
    }
    EXPECT_EQ(mapped_panels, 2);
  }
}

TEST(TransitionInterpolant, IsTheMatrixExponentialOfAConstantSystemAndMatchesSamplesItDidNotProduce) {
  AutoDiffSystem<ConstantOscillators> oscillators;
  oscillators.setParameter("coupling", 0.3);
  Matrix A(4, 4);
  oscillators.systemMatrix(0.0, A);
  TransitionInterpolant constant;
  const TransitionMatrixHistory dense = integrateTransitionMatrix(oscillators, IntegratorOptions{}, 4, nullptr, &constant);
  const TransitionMatrixHistory samples = integrateTransitionMatrix(oscillators, IntegratorOptions{}, 4);
  EXPECT_GT(constant.steps(), 4);
  EXPECT_NEAR(constant.start(), 0.0, 1e-15);
  EXPECT_NEAR(constant.end(), kTwoPi, 1e-14);
  for (double psi : {0.0, 1e-3, 0.4, 1.0, 2.5, 4.0, kTwoPi}) {
    const Matrix exact = (A * psi).exp();
    EXPECT_LE((constant(psi) - exact).norm(), 1e-10 * exact.norm()) << "psi " << psi;
  }
  // Keeping the polynomials changes nothing: the same steps, and the samples of an integration
  // without them are the polynomials' values.
  EXPECT_EQ(dense.steps, samples.steps);
  EXPECT_EQ(dense.rhs_evaluations, samples.rhs_evaluations);
  for (size_t j = 0; j < samples.phi.size(); ++j) {
    EXPECT_LE((dense.phi[j] - samples.phi[j]).norm(), 1e-15 * samples.phi[j].norm()) << "sample " << j;
    EXPECT_LE((constant(samples.azimuths[j]) - samples.phi[j]).norm(), 1e-14 * samples.phi[j].norm()) << "sample " << j;
  }
  EXPECT_THROW(constant(-0.01), std::out_of_range);
  EXPECT_THROW(constant(kTwoPi + 0.01), std::out_of_range);

  // A periodic system: between 16 samples, against the samples of an independent integration at
  // 48 azimuths (two of every three fall between the first integration's samples).
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  TransitionInterpolant periodic;
  integrateTransitionMatrix(blade, IntegratorOptions{}, 16, nullptr, &periodic);
  const TransitionMatrixHistory finer = integrateTransitionMatrix(blade, IntegratorOptions{}, 48);
  double worst = 0;
  for (size_t j = 0; j < finer.phi.size(); ++j)
    worst = std::max(worst, (periodic(finer.azimuths[j]) - finer.phi[j]).norm() / finer.phi[j].norm());
  EXPECT_LE(worst, 1e-10);
  EXPECT_GT(worst, 0.0);  // different step sequences: agreement to the tolerance, not identity
}

TEST(TransitionInterpolant, KeepsTheStepLimitPerSampleInterval) {
  AutoDiffSystem<FlappingBlade> blade;
  IntegratorOptions few;
  few.max_steps = 5;
  TransitionInterpolant interpolant;
  EXPECT_THROW(integrateTransitionMatrix(blade, few, 2, nullptr, &interpolant), IntegrationError);
  EXPECT_THROW(integrateTransitionMatrix(blade, few, 2), IntegrationError);
}

TEST(FrequencyLock, ConstantSystemWithIntegerFrequencyDifferenceIsFlagged) {
  AutoDiffSystem<ConstantOscillators> system;
  // Same damping, damped frequencies 0.7 and 1.7: λ₂ − λ₁ = i exactly (ζω equal too).
  system.setParameter("damping_1", 0.0);
  system.setParameter("damping_2", 0.0);
  system.setParameter("frequency_1", 0.7);
  system.setParameter("frequency_2", 1.7);
  const FloquetAnalysis analysis = analyzeFloquet(system);
  ASSERT_FALSE(analysis.locked_pairs.empty());
  for (const auto& pair : analysis.locked_pairs) EXPECT_NE(pair.harmonic, 0);
  system.setParameter("frequency_2", 1.9);
  EXPECT_TRUE(analyzeFloquet(system).locked_pairs.empty());
}

}  // namespace
}  // namespace rotorsens
