// The three sensitivity methods against each other, against finite differences and against
// closed-form results (ERRATA items 5, 10, 12).

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <random>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>

#include "rotorsens/analysis.hpp"
#include "rotorsens/chain_rule.hpp"
#include "rotorsens/defective_root.hpp"
#include "rotorsens/finite_difference.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/memoized_system.hpp"
#include "rotorsens/models/constant_oscillators.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"
#include "congruent_roots.hpp"
#include "observed_from.hpp"
#include "reference_integration.hpp"

namespace rotorsens {
namespace {

using models::ConstantOscillators;
using models::FlappingBlade;
using models::RotorBodyHover;
using models::RotorBodyHoverMultiblade;

// Tight settings for method-versus-method comparisons.
FloquetOptions tightOptions() {
  FloquetOptions options;
  options.integrator.relative_tolerance = 1e-13;
  options.integrator.absolute_tolerance = 1e-15;
  return options;
}

FiniteDifferenceOptions richardson() {
  FiniteDifferenceOptions fd;
  fd.scheme = FiniteDifferenceOptions::Scheme::Richardson;
  return fd;
}

// Left/right eigenvector derivative of a constant matrix: dλ = wᵀ A′ s / (wᵀ s) (Ref. 1 of the paper).
ComplexVector constantSystemDerivative(const PeriodicSystem& system, const std::string& name,
                                       ComplexVector* eigenvalues) {
  Matrix A;
  std::vector<Matrix> dA;
  system.systemMatrixDerivatives(0.0, selectParameters(system, {name}).indices, A, dA);
  Eigen::EigenSolver<Matrix> eigen(A);
  const ComplexMatrix S = eigen.eigenvectors();
  const ComplexMatrix W = S.inverse();
  *eigenvalues = eigen.eigenvalues();
  return (W * dA[0].cast<Complex>() * S).diagonal();
}

TEST(RotorBodyHover, LockNumberDerivativeFourWaysAgree) {
  AutoDiffSystem<RotorBodyHover> periodic;
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(periodic, options);
  const ParameterSelection gamma = selectParameters(periodic, {"lock_number"});
  const auto adjoint = adjointExponentSensitivity(periodic, analysis, gamma);
  const auto chain = chainRuleExponentSensitivity(periodic, analysis, gamma, options.integrator);
  const auto fd = finiteDifferenceExponentSensitivity(periodic, analysis, gamma, options, richardson());
  ComplexVector constant_lambda;
  const ComplexVector constant_derivative = constantSystemDerivative(constant, "lock_number", &constant_lambda);

  for (size_t k = 0; k < analysis.modes.size(); ++k) {
    const Complex a = adjoint.d_exponent(k, 0);
    EXPECT_LE(std::abs(a - chain.d_exponent(k, 0)), 1e-7) << "mode " << k;
    EXPECT_LE(std::abs(a - fd.d_exponent(k, 0)), 1e-7) << "mode " << k;
    if (std::abs(analysis.modes[k].multiplier - 1.0) < 1e-9) {
      EXPECT_LE(std::abs(a), 1e-9);  // rigid-body zero pair stays at zero
      continue;
    }
    // The constant-system root that equals this one modulo i.
    int match = -1;
    for (Eigen::Index c = 0; c < constant_lambda.size(); ++c)
      if (distanceModuloHarmonics(analysis.modes[k].exponent, constant_lambda(c), kTwoPi) < 1e-8) match = c;
    ASSERT_GE(match, 0);
    EXPECT_LE(std::abs(a - constant_derivative(match)), 1e-7) << "mode " << k;
  }
}

// The flapping blade in hover has the roots of λ² + (γ/8)λ + 1 + k_β = 0: at γ = 50, k_β = 0.21
// −0.2 and −6.05, multipliers 0.28 and 3e-17 (docs/models.md N-7), with dλ/dk_β = −1/(2λ + γ/8)
// and dλ/dγ = −(λ/8)/(2λ + γ/8). Before segments the adjoint was NaN and the chain rule had the
// wrong sign for the damped root.
TEST(HeavilyDampedModes, AdjointAndChainRuleGiveTheClosedFormDerivativesOfBothRoots) {
  const double lock = 50, stiffness = 0.21;
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", lock);
  blade.setParameter("k_beta", stiffness);
  blade.setParameter("advance_ratio", 0.0);
  const FloquetOptions options;
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  EXPECT_GT(analysis.diagnostics.segments, 1);
  const ParameterSelection selection = selectParameters(blade, {"lock_number", "k_beta"});
  const auto adjoint = adjointExponentSensitivity(blade, analysis, selection);
  const auto chain = chainRuleExponentSensitivity(blade, analysis, selection, options.integrator);
  const double root_offset = std::sqrt(lock * lock / 256 - (1 + stiffness));
  for (double exact : {-lock / 16 + root_offset, -lock / 16 - root_offset}) {
    int k = -1;
    for (size_t m = 0; m < analysis.modes.size(); ++m)
      if (distanceModuloHarmonics(analysis.modes[m].exponent, exact, kTwoPi) < 1e-9) k = static_cast<int>(m);
    ASSERT_GE(k, 0) << "root " << exact << " not found";
    const double denominator = 2 * exact + lock / 8;
    const Complex d_lock(-(exact / 8) / denominator, 0), d_stiffness(-1 / denominator, 0);
    for (const auto* method : {&adjoint, &chain}) {
      EXPECT_LE(std::abs(method->d_exponent(k, 0) - d_lock), 1e-9) << "root " << exact;
      EXPECT_LE(std::abs(method->d_exponent(k, 1) - d_stiffness), 1e-9) << "root " << exact;
    }
  }
}

// The blade damped on both roots (γ = 50, k_β = 100: both multipliers 2.9e-9, Φ(T)'s entries near
// the absolute tolerance; docs/models.md N-7, HeavilyDampedModes.MultipliersSmallInAbsoluteTerms…
// in test_floquet.cpp), at the default tolerances. Unsegmented, at μ = 1 the chain rule's dλ/dμ
// was 3.6e-5 and Richardson differences' 2.2e-2 off, and in hover the finite differences called the
// root not smooth in μ and wrote null. In hover λ = −γ/16 ± i w, w = √(1 + k_β − γ²/256), so
// dλ/dγ = −1/16 ∓ i γ/(256 w), dλ/dk_β = ±i/(2w) and dλ/dμ = 0 (μ enters A only through
// harmonics of zero mean); at μ = 1, Richardson differences of RK4 exponents (an integrator
// without an absolute tolerance).
TEST(HeavilyDampedModes, BothRootsBelowTheAbsoluteToleranceHaveTheReferenceDerivativesByEveryMethod) {
  const double lock = 50, stiffness = 100;
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", lock);
  blade.setParameter("k_beta", stiffness);
  const ParameterSelection all = selectParameters(blade, {"lock_number", "k_beta", "advance_ratio"});
  for (double mu : {0.0, 1.0}) {
    blade.setParameter("advance_ratio", mu);
    const FloquetOptions options;
    const FloquetAnalysis analysis = analyzeFloquet(blade, options);
    EXPECT_GT(analysis.diagnostics.segments, 1) << "μ " << mu;
    const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
    const auto chain = chainRuleExponentSensitivity(blade, analysis, all, options.integrator);
    const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, all, options, richardson());
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      const Complex lambda = analysis.modes[k].exponent;
      for (int i = 0; i < all.size(); ++i) {
        Complex reference;
        if (mu == 0) {
          const double w = std::sqrt(1 + stiffness - lock * lock / 256), sign = lambda.imag() > 0 ? 1 : -1;
          reference = i == 0 ? Complex(-1.0 / 16, -sign * lock / (256 * w)) : i == 1 ? Complex(0, sign / (2 * w)) : 0.0;
        } else {
          auto exponentAt = [&](double value) {  // the reference root nearest λ, on λ's branch
            auto copy = blade.clone();
            copy->setParameter(all.names[i], value);
            const ComplexVector roots = testing::referencePrincipalExponents(*copy, 20000);
            const Complex best = distanceModuloHarmonics(roots(0), lambda, kTwoPi) < distanceModuloHarmonics(roots(1), lambda, kTwoPi)
                                     ? roots(0) : roots(1);
            int m = 0;
            distanceModuloHarmonics(best, lambda, kTwoPi, &m);
            return best - Complex(0, m);
          };
          const double p = blade.parameter(all.names[i]), h = 1e-3 * std::max(1.0, std::abs(p));
          auto central = [&](double step) { return (exponentAt(p + step) - exponentAt(p - step)) / (2 * step); };
          reference = (4.0 * central(h / 2) - central(h)) / 3.0;
        }
        // Liouville: Re λ = −γ/16 for the pair at any k_β, μ.
        ASSERT_LE(std::abs(reference.real() - (i == 0 ? -1.0 / 16 : 0.0)), 1e-8) << all.names[i] << ", μ " << mu;
        const std::string where = "mode " + std::to_string(k) + ", " + all.names[i] + ", μ " + std::to_string(mu);
        EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - reference), 1e-8) << where << ": " << adjoint.d_exponent(k, i) << " for " << reference;
        EXPECT_LE(std::abs(chain.d_exponent(k, i) - reference), 1e-8) << where << ": " << chain.d_exponent(k, i) << " for " << reference;
        EXPECT_LE(std::abs(fd.d_exponent(k, i) - reference), 1e-6) << where << ": " << fd.d_exponent(k, i) << " for " << reference;
      }
    }
  }
}

// In forward flight (μ = 0.7, γ = 40) there is no closed form, but the two independent methods
// must agree on the least damped root too: the damped one's error reached it through V = U^(−T)
// (2.6% before segments), and Richardson differences of the whole analysis confirm both.
TEST(HeavilyDampedModes, AdjointChainRuleAndFiniteDifferencesAgreeInForwardFlight) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 40.0);
  blade.setParameter("k_beta", 0.5);
  blade.setParameter("advance_ratio", 0.7);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  EXPECT_GT(analysis.diagnostics.segments, 1);
  const ParameterSelection selection = selectParameters(blade, {"lock_number", "k_beta", "advance_ratio"});
  const auto adjoint = adjointExponentSensitivity(blade, analysis, selection);
  const auto chain = chainRuleExponentSensitivity(blade, analysis, selection, options.integrator);
  const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, selection, options, richardson());
  for (size_t k = 0; k < analysis.modes.size(); ++k)
    for (int i = 0; i < selection.size(); ++i) {
      const Complex a = adjoint.d_exponent(k, i);
      EXPECT_LE(std::abs(a - chain.d_exponent(k, i)), 1e-9 * (1 + std::abs(a))) << "mode " << k << ", " << selection.names[i];
      EXPECT_LE(std::abs(a - fd.d_exponent(k, i)), 1e-6 * (1 + std::abs(a))) << "mode " << k << ", " << selection.names[i];
    }
}

// Just past critical damping (γ = 16.0001, k_β = 0, hover) the two real roots bend sharply in μ
// (λ'' ≈ 1e3) while dλ/dμ = 0 by symmetry: the one-sided differences disagreed by 0.101 at the
// default h and 0.0126 at h/8 — h|λ''|, smooth — and the central scheme wrote null. A disagreement
// that shrinks 8× with the step is a smooth root's: its differences are given, with a note.
TEST(FiniteDifferenceSmoothness, ARootThatBendsWithinTheStepIsDifferencedNotNulled) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 16.0001);
  blade.setParameter("k_beta", 0.0);
  blade.setParameter("advance_ratio", 0.0);
  const FloquetOptions options;
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  ASSERT_EQ(analysis.modes.size(), 2u);
  for (const auto& mode : analysis.modes) EXPECT_EQ(mode.exponent.imag(), 0.0);
  const ParameterSelection mu = selectParameters(blade, {"advance_ratio"});
  const auto adjoint = adjointExponentSensitivity(blade, analysis, mu);
  const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, mu, options, FiniteDifferenceOptions{});
  bool noted = false;
  for (const auto& note : fd.notes) noted = noted || note.find("bends within ±h") != std::string::npos;
  EXPECT_TRUE(noted);
  for (int k = 0; k < 2; ++k) {
    EXPECT_LE(std::abs(adjoint.d_exponent(k, 0)), 1e-10) << "mode " << k;  // the symmetry's 0
    ASSERT_TRUE(std::isfinite(std::abs(fd.d_exponent(k, 0)))) << "mode " << k;
    EXPECT_LE(std::abs(fd.d_exponent(k, 0)), 1e-6) << "mode " << k;
  }
}

// The hover blade at γ = 16, k_β = 0 is critically damped: λ² + 2λ + 1 = 0 has the double,
// defective root −1 (one eigenvector), where λ(k_β) = −1 ± i√k_β has no derivative. The three
// methods gave unrelated finite numbers there; now each writes NaN (null) with a note, and the
// analysis is still a success. Just off it (k_β = 0.01, λ = −1 ± 0.1i) the derivative exists,
// dλ/dk_β = −1/(2λ + 2) = ±5i, and the methods give it.
TEST(DefectiveRoot, CriticallyDampedBladeHasNoDerivativeAndItsNeighbourTheClosedForm) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 16.0);
  blade.setParameter("advance_ratio", 0.0);
  AnalysisRequest request;
  request.parameters = {"lock_number", "k_beta"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule, SensitivityMethod::FiniteDifference};

  // Critical damping, γ/16 = √(1 + k_β): at γ = 17.6, k_β = 0.21 (N = 64) the integration's error
  // splits the double root by 1.1e-6, more than lock_tolerance, and the "derivatives" were 1.2e5.
  for (const auto& [lock, stiffness, steps] : {std::tuple{16.0, 0.0, 128}, std::tuple{17.6, 0.21, 64}}) {
    blade.setParameter("lock_number", lock);
    blade.setParameter("k_beta", stiffness);
    request.floquet.azimuth_steps = steps;
    const AnalysisReport critical = runAnalysis(blade, request);
    ASSERT_EQ(defectiveClusters(critical.floquet).size(), 1u) << "γ " << lock;
    for (const auto& outcome : critical.methods) {
      EXPECT_TRUE(outcome.ok) << methodName(outcome.method) << ", γ " << lock;
      EXPECT_FALSE(outcome.exponents.d_exponent.allFinite()) << methodName(outcome.method) << ", γ " << lock;
      bool noted = false;
      for (const auto& note : outcome.exponents.notes) noted |= note.find("defective") != std::string::npos;
      EXPECT_TRUE(noted) << methodName(outcome.method) << ", γ " << lock;
    }
  }
  blade.setParameter("lock_number", 16.0);
  request.floquet.azimuth_steps = 128;

  blade.setParameter("k_beta", 0.01);
  const AnalysisReport near = runAnalysis(blade, request);
  EXPECT_TRUE(defectiveClusters(near.floquet).empty());
  for (const auto& outcome : near.methods) {
    ASSERT_TRUE(outcome.ok) << methodName(outcome.method);
    for (size_t k = 0; k < near.floquet.modes.size(); ++k) {
      const Complex lambda = near.floquet.modes[k].principal_exponent;
      const Complex exact = -1.0 / (2.0 * lambda + 2.0);
      const double tolerance = outcome.method == SensitivityMethod::FiniteDifference ? 1e-4 : 1e-8;
      EXPECT_LE(std::abs(outcome.exponents.d_exponent(k, 1) - exact), tolerance * std::abs(exact))
          << methodName(outcome.method) << ", mode " << k;
    }
  }
}

// The rate at which two of the hover rotor-body's four free-body zero roots leave ν_β = 1 (the
// upper-half-plane one): eigenvalues of the multiblade A at ν_β = 1 ± δ, over ±δ. Linear, not √:
// the same slope from either side to O(δ) (a √ root's would differ by a factor i), asserted; their
// mean is the central difference, O(δ²).
Complex freeBodyLeavingRate() {
  const double delta = 1e-5;
  Complex slope[2];
  for (int side = 0; side < 2; ++side) {
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    const double step = side == 0 ? delta : -delta;
    constant.setParameter("nu_beta", 1.0 + step);
    Matrix A(10, 10);
    constant.systemMatrix(0.0, A);
    const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(A, false).eigenvalues();
    int found = 0;
    for (int j = 0; j < 10; ++j)
      if (std::abs(eigenvalues(j)) > 0.5 * delta && std::abs(eigenvalues(j)) < 10 * delta && eigenvalues(j).imag() * step > 0)
        slope[side] = eigenvalues(j) / step, ++found;
    EXPECT_EQ(found, 1) << "ν_β = 1 + " << step;
  }
  EXPECT_LE(std::abs(slope[0] - slope[1]), 1e-3 * std::abs(slope[0]));
  return 0.5 * (slope[0] + slope[1]);
}

TEST(DefectiveRoot, TheFreeBodysZeroRootsAtUnitFlapFrequencyMoveLinearly) {
  // At ν_β = 1 the blades exert no moment on the body (a = b = 0): α̈_x = α̈_y = 0, two Jordan
  // blocks at λ = 0, coinciding eigenvectors (defective). Yet the parameter does not split them
  // like a square root: two roots stay at 0 and two leave linearly, λ ≈ d (ν_β − 1) on both sides
  // (the other parameters keep all four at 0). Every method called them square-root branch points
  // and wrote null. The reference d: eigenvalues of the multiblade A at ν_β = 1 ± δ, over ±δ.
  const Complex d = freeBodyLeavingRate();  // −2.80 + 0.77i
  ASSERT_GT(std::abs(d), 1.0);
  std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                             std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
  for (auto& system : forms) {
    system->setParameter("nu_beta", 1.0);
    const FloquetAnalysis analysis = analyzeFloquet(*system, tightOptions());
    ASSERT_FALSE(defectiveClusters(analysis).empty()) << system->isTimeInvariant();
    const auto nu = selectParameters(*system, {"nu_beta"});
    for (const auto& fd : {FiniteDifferenceOptions{}, richardson()}) {
      const auto differences = finiteDifferenceExponentSensitivity(*system, analysis, nu, tightOptions(), fd);
      std::vector<Complex> zero_roots;
      for (size_t k = 0; k < analysis.modes.size(); ++k)
        if (std::abs(analysis.modes[k].exponent) < 1e-6) zero_roots.push_back(differences.d_exponent(k, 0));
      ASSERT_EQ(zero_roots.size(), 4u);
      // {0, 0, d, d̄} in some order.
      std::vector<Complex> expected = {0.0, 0.0, d, std::conj(d)};
      for (const Complex& want : expected) {
        size_t nearest = 0;
        double distance = INFINITY;
        for (size_t j = 0; j < zero_roots.size(); ++j)
          if (std::abs(zero_roots[j] - want) < distance) distance = std::abs(zero_roots[j] - want), nearest = j;  // NaN never
        EXPECT_LE(distance, 1e-5 * std::abs(d)) << "want " << want << " (multiblade " << system->isTimeInvariant() << ")";
        if (distance < INFINITY) zero_roots.erase(zero_roots.begin() + nearest);
      }
      bool noted = false;
      for (const auto& note : differences.notes) noted |= note.find("move linearly with nu_beta") != std::string::npos;
      EXPECT_TRUE(noted) << system->isTimeInvariant();
    }
  }
}

// At a loose tolerance (rtol 2e-3, allowed) "eigenvectors within 10√rtol" is 0.45: the flapping
// blade's flap pair −0.375 ± 1.017i (condition number 2.1) was called one defective root and every
// method wrote null. Its derivatives are those of two distinct roots: the adjoint's at this
// tolerance within the tolerance's error of the chain rule's at a tight one.
TEST(DefectiveRoot, ALooseToleranceDoesNotMakeDistinctRootsDefective) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 6.0);
  blade.setParameter("k_beta", 0.21);
  blade.setParameter("advance_ratio", 0.3);
  FloquetOptions loose;
  loose.integrator.relative_tolerance = 2e-3;
  loose.integrator.absolute_tolerance = 2e-5;
  const FloquetAnalysis analysis = analyzeFloquet(blade, loose);
  EXPECT_TRUE(defectiveClusters(analysis).empty());
  const auto lock = selectParameters(blade, {"lock_number"});
  const auto adjoint = adjointExponentSensitivity(blade, analysis, lock);
  const FloquetAnalysis tight = analyzeFloquet(blade, tightOptions());
  const auto reference = chainRuleExponentSensitivity(blade, tight, lock, tightOptions().integrator);
  const auto match = matchModes(tight, analysis);
  for (size_t k = 0; k < tight.modes.size(); ++k)
    EXPECT_LE(std::abs(adjoint.d_exponent(match[k], 0) - reference.d_exponent(k, 0)), 0.02 * std::abs(reference.d_exponent(k, 0)))
        << "mode " << k << ": " << adjoint.d_exponent(match[k], 0) << " for " << reference.d_exponent(k, 0);
}

// The multiblade hover rotor at ν_β = 1 with I_p = 2, I_q = 6 (roll, pitch): four zero roots, of which one
// pair's eigenvectors coincide and the other's overlap 0.9997 (no two within 10√rtol, but together
// they span fewer dimensions than four; condition numbers 5.7e16). Only the first pair was called
// defective: the adjoint and the chain rule wrote 0 and −1.5 on the other, where the roots move at
// {0, 0, −2.5, −1.5} (the eigenvalues of A at ν_β = 1 ± δ, over ±δ). All four are one defective
// cluster, whose linear rates every method gives (docs/models.md D-6 to D-9), as a set.
TEST(DefectiveRoot, ZeroRootsWhoseEigenvectorsSpanTooFewDimensionsAreOneDefectiveCluster) {
  const double delta = 1e-6;
  std::vector<double> reference;
  {
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    constant.setParameter("lock_number", 8.0);
    constant.setParameter("roll_inertia", 2.0);
    constant.setParameter("pitch_inertia", 6.0);
    constant.setParameter("nu_beta", 1.0 + delta);
    Matrix A(10, 10);
    constant.systemMatrix(0.0, A);
    const ComplexVector eigenvalues = Eigen::EigenSolver<Matrix>(A, false).eigenvalues();
    for (int j = 0; j < 10; ++j)
      if (std::abs(eigenvalues(j)) < 100 * delta) reference.push_back(eigenvalues(j).real() / delta);
    ASSERT_EQ(reference.size(), 4u);
  }
  AutoDiffSystem<RotorBodyHoverMultiblade> rotor;
  rotor.setParameter("lock_number", 8.0);
  rotor.setParameter("roll_inertia", 2.0);
  rotor.setParameter("pitch_inertia", 6.0);
  rotor.setParameter("nu_beta", 1.0);
  const FloquetAnalysis analysis = analyzeFloquet(rotor, tightOptions());
  std::vector<int> zero_roots;
  for (size_t k = 0; k < analysis.modes.size(); ++k)
    if (std::abs(analysis.modes[k].exponent) < 1e-6) zero_roots.push_back(static_cast<int>(k));
  ASSERT_EQ(zero_roots.size(), 4u);
  const auto clusters = defectiveClusters(analysis);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0], zero_roots);
  const auto nu = selectParameters(rotor, {"nu_beta"});
  const auto adjoint = adjointExponentSensitivity(rotor, analysis, nu);
  const auto chain = chainRuleExponentSensitivity(rotor, analysis, nu, tightOptions().integrator);
  const auto differences = finiteDifferenceExponentSensitivity(rotor, analysis, nu, tightOptions());
  std::sort(reference.begin(), reference.end());
  const std::pair<const char*, const ExponentSensitivity*> methods[] = {
      {"adjoint", &adjoint}, {"chain rule", &chain}, {"finite differences", &differences}};
  for (const auto& [method, sensitivity] : methods) {
    std::vector<double> found;
    for (int k : zero_roots) {
      EXPECT_LE(std::abs(sensitivity->d_exponent(k, 0).imag()), 1e-6) << method << ", mode " << k;
      found.push_back(sensitivity->d_exponent(k, 0).real());
    }
    std::sort(found.begin(), found.end());
    for (size_t j = 0; j < 4; ++j) EXPECT_NEAR(found[j], reference[j], 1e-4) << method << ", " << j;
  }
}

// The left eigenvectors of the modes outside a defective cluster vanish on its invariant
// subspace; formed from S⁻¹ they vanished on the span of the eigensolver's coalescing columns
// instead, which is tilted from it by O(√ε): at ν_β = 1, γ = 8 with the default tolerances
// (rtol 1e-12; cond S = 1.1e17) the multiblade rotor's cyclic root −0.5 + 0.134i had
// dλ/dν_β = 1.865196 − 0.076758i (adjoint) and 1.863414 − 0.054190i (chain rule) at I_p = 2,
// I_q = 6, and 1.863536 − 0.075573i and 1.858191 − 0.007870i at I_p = 6, I_q = 2, for
// 1 + √3/2 − (1/√3 − 1/2)i. With the cluster's Jordan basis in S (docs/models.md D-10) every other
// mode's derivative is its eigenvalue's of A, w_jᵀ(∂A/∂ν_β)s_j/(w_jᵀs_j) with w_j an eigenvector of
// Aᵀ (not a row of the inverse of A's own eigenvector matrix, which the same Jordan blocks make
// singular) and ∂A/∂ν_β a central difference of A (quadratic in ν_β: exact to round-off); that
// reference is checked against central differences of A's eigenvalues. The rotating form (cond S
// 1.7e15, not visibly affected) is held to the same: its blade roots are three at each multiplier
// (at ν_β = 1 the body feels no blade moment), the multiblade roots congruent to them modulo i,
// and their derivatives are those roots' as a set.
TEST(DefectiveRoot, TheOtherModesDerivativesAreTheirEigenvaluesOfABesideADefectiveCluster) {
  for (const auto& [roll, pitch] : {std::pair{2.0, 6.0}, std::pair{6.0, 2.0}}) {
    auto configure = [roll = roll, pitch = pitch](PeriodicSystem& system) {
      system.setParameter("lock_number", 8.0);
      system.setParameter("roll_inertia", roll);    // I_p
      system.setParameter("pitch_inertia", pitch);  // I_q
      system.setParameter("nu_beta", 1.0);
    };
    // The reference: the multiblade A's simple eigenvalues and their derivatives.
    std::vector<Complex> values, rates;
    {
      AutoDiffSystem<RotorBodyHoverMultiblade> constant;
      configure(constant);
      auto at = [&](double nu) {
        auto copy = constant.clone();
        copy->setParameter("nu_beta", nu);
        return testing::systemMatrixOf(*copy);
      };
      const Matrix A = at(1.0);
      const double h = 1e-4, delta = 1e-6;
      const ComplexMatrix dA = ((at(1.0 + h) - at(1.0 - h)) / (2 * h)).cast<Complex>();
      const Eigen::EigenSolver<Matrix> right(A), left(Matrix(A.transpose()));
      const ComplexVector plus = Eigen::EigenSolver<Matrix>(at(1.0 + delta), false).eigenvalues();
      const ComplexVector minus = Eigen::EigenSolver<Matrix>(at(1.0 - delta), false).eigenvalues();
      auto nearest = [](const ComplexVector& set, Complex value) {
        Eigen::Index best = 0;
        (set.array() - value).abs().minCoeff(&best);
        return best;
      };
      for (Eigen::Index j = 0; j < A.rows(); ++j) {
        const Complex lambda = right.eigenvalues()(j);
        if (std::abs(lambda) < 1e-3) continue;  // the free body's four zero roots: the cluster
        const ComplexVector s = right.eigenvectors().col(j);
        const ComplexVector w = left.eigenvectors().col(nearest(left.eigenvalues(), lambda));
        const Complex rate = (w.transpose() * dA * s)(0) / (w.transpose() * s)(0);
        const Complex differenced = (plus(nearest(plus, lambda)) - minus(nearest(minus, lambda))) / (2 * delta);
        EXPECT_LE(std::abs(rate - differenced), 1e-7) << lambda;
        values.push_back(lambda);
        rates.push_back(rate);
      }
      ASSERT_EQ(values.size(), 6u);
      // The cyclic root nearest 0 (the one the note named): 1 + √3/2 in its real part.
      const Eigen::Index cyclic =
          nearest(Eigen::Map<ComplexVector>(values.data(), values.size()), Complex(-0.5, 1 - std::sqrt(3.0) / 2));
      EXPECT_NEAR(rates[cyclic].real(), 1 + std::sqrt(3.0) / 2, 1e-8);
      EXPECT_NEAR(std::abs(rates[cyclic].imag()), 1 / std::sqrt(3.0) - 0.5, 1e-8);
    }
    std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>(),
                                               std::make_unique<AutoDiffSystem<RotorBodyHover>>()};
    for (auto& system : forms) {
      configure(*system);
      const std::string form = std::string(system->isTimeInvariant() ? "multiblade" : "rotating") + ", I_p = " +
                               std::to_string(roll) + ", I_q = " + std::to_string(pitch);
      const FloquetAnalysis analysis = analyzeFloquet(*system, FloquetOptions());
      const auto clusters = defectiveClusters(analysis);
      ASSERT_EQ(clusters.size(), 1u) << form;
      ASSERT_GT(analysis.diagnostics.modal_matrix_condition, 1e12) << form;  // the case's premise
      const auto nu = selectParameters(*system, {"nu_beta"});
      const auto adjoint = adjointExponentSensitivity(*system, analysis, nu);
      const auto chain = chainRuleExponentSensitivity(*system, analysis, nu, analysis.integrator);
      for (const auto* method : {&adjoint, &chain}) {
        const std::string what = form + ", " + methodName(method->method);
        for (const auto& note : method->notes) EXPECT_EQ(note.find("condition number"), std::string::npos) << what << ": " << note;
        // Per mode outside the cluster: the multiblade roots congruent to it modulo i (one in the
        // multiblade form, whose modes' eigenvalues of A pick it; three in the rotating form), and
        // its derivative must be one of theirs, each taken once per multiplier.
        std::vector<bool> taken(values.size(), false);
        for (int k = 0; k < static_cast<int>(analysis.modes.size()); ++k) {
          if (std::find(clusters[0].begin(), clusters[0].end(), k) != clusters[0].end()) continue;
          const Complex lambda = analysis.modes[k].exponent;
          const Complex d = method->d_exponent(k, 0);
          int best = -1;
          double distance = INFINITY;
          for (size_t j = 0; j < values.size(); ++j) {
            const bool congruent = system->isTimeInvariant()
                                       ? std::abs(values[j] - analysis.modes[k].system_eigenvalue) < 1e-6
                                       : distanceModuloHarmonics(values[j], lambda, analysis.period) < 1e-6;
            if (congruent && !taken[j] && std::abs(d - rates[j]) < distance) best = int(j), distance = std::abs(d - rates[j]);
          }
          ASSERT_GE(best, 0) << what << ", mode " << k << " (λ = " << lambda << ")";
          taken[best] = true;
          EXPECT_LE(distance, 1e-7) << what << ", mode " << k << " (λ = " << lambda << "): " << d << " for " << rates[best];
        }
      }
    }
  }
}

// The four zero roots of the hover rotor's free body at ν_β = 1 (two Jordan chains: the static
// tilts and the body rates) move linearly, and the analytic methods now give those rates
// (docs/models.md D-6 to D-9): the static tilts enter no equation for any parameter value, so
// they stay eigenvectors, two roots stay at 0 and two leave at the eigenvalues of the tops' block.
// For ν_β the reference is the multiblade A's eigenvalues at ν_β = 1 ± δ over ±δ (−2.80 ± 0.77i);
// for γ, I_p and I_q it is 0: at ω_β = 0 the body rows of A vanish for every value of them, so
// λ⁴ divides det(λI − A). Before, both methods wrote null for all four modes and parameters.
TEST(DefectiveRoot, TheAnalyticMethodsGiveTheFreeBodysLinearRatesAtUnitFlapFrequency) {
  const Complex d = freeBodyLeavingRate();
  ASSERT_GT(std::abs(d), 1.0);
  std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                             std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
  // Tight tolerances, and the defaults at N = 64 (rtol 1e-12: the roots split by 1e-6 at the base).
  FloquetOptions defaults;
  defaults.azimuth_steps = 64;
  for (const auto& [options, tolerance] : {std::pair{tightOptions(), 1e-6}, std::pair{defaults, 1e-5}})
  for (auto& system : forms) {
    system->setParameter("nu_beta", 1.0);
    const FloquetAnalysis analysis = analyzeFloquet(*system, options);
    ASSERT_FALSE(defectiveClusters(analysis).empty()) << system->isTimeInvariant();
    const auto all = selectParameters(*system, {"nu_beta", "lock_number", "roll_inertia", "pitch_inertia"});
    const auto adjoint = adjointExponentSensitivity(*system, analysis, all);
    const auto chain = chainRuleExponentSensitivity(*system, analysis, all, options.integrator);
    for (const auto* method : {&adjoint, &chain}) {
      const std::string what = std::string(methodName(method->method)) + (system->isTimeInvariant() ? ", multiblade" : ", rotating");
      std::vector<int> zero_roots;
      for (size_t k = 0; k < analysis.modes.size(); ++k)
        if (std::abs(analysis.modes[k].exponent) < 1e-6) zero_roots.push_back(static_cast<int>(k));
      ASSERT_EQ(zero_roots.size(), 4u) << what;
      for (int i = 0; i < all.size(); ++i) {
        std::vector<Complex> rates;
        for (int k : zero_roots) rates.push_back(method->d_exponent(k, i));
        const std::vector<Complex> expected =
            i == 0 ? std::vector<Complex>{d, std::conj(d), 0.0, 0.0} : std::vector<Complex>(4, 0.0);
        for (const Complex& want : expected) {
          size_t nearest = 0;
          double distance = INFINITY;
          for (size_t j = 0; j < rates.size(); ++j)
            if (std::abs(rates[j] - want) < distance) distance = std::abs(rates[j] - want), nearest = j;  // NaN never
          EXPECT_LE(distance, tolerance * std::abs(d)) << what << ", " << all.names[i] << ": want " << want
                                                       << " (rtol " << options.integrator.relative_tolerance << ")";
          if (distance < INFINITY) rates.erase(rates.begin() + nearest);
        }
      }
      for (int k : zero_roots)
        EXPECT_EQ(std::count(method->undefined_modes.begin(), method->undefined_modes.end(), k), 0) << what;
      bool noted = false;
      for (const auto& note : method->notes) noted |= note.find("move linearly") != std::string::npos;
      EXPECT_TRUE(noted) << what;
    }
  }
}

// Which computed mode of the coalesced zero roots "is" the one that leaves is the integration's
// accident, so every method writes the rates in one order (orderDefectiveRates: decreasing
// modulus, then imaginary part). Finite differences paired the perturbed roots with the base modes
// by their coinciding eigenvectors instead: at ν_β = 1 (periodic form) they wrote d̄, d on modes 8,
// 9 and 0 on 6, 7, where the adjoint and the chain rule wrote d, d̄ on 6, 7 — the same set, on
// other modes, which a user comparing the methods mode by mode reads as a disagreement.
TEST(DefectiveRoot, EveryMethodWritesTheLinearRatesToTheSameModes) {
  const Complex d = freeBodyLeavingRate();  // reference from A's eigenvalues at ν_β = 1 ± δ
  ASSERT_GT(d.imag(), 0.1);
  std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                             std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
  for (auto& system : forms) {
    system->setParameter("nu_beta", 1.0);
    const FloquetAnalysis analysis = analyzeFloquet(*system, tightOptions());
    const auto all = selectParameters(*system, {"nu_beta", "lock_number", "roll_inertia", "pitch_inertia"});
    std::vector<int> zero_roots;
    for (size_t k = 0; k < analysis.modes.size(); ++k)
      if (std::abs(analysis.modes[k].exponent) < 1e-6) zero_roots.push_back(static_cast<int>(k));
    ASSERT_EQ(zero_roots.size(), 4u);
    const auto adjoint = adjointExponentSensitivity(*system, analysis, all);
    const auto chain = chainRuleExponentSensitivity(*system, analysis, all, tightOptions().integrator);
    const auto central = finiteDifferenceExponentSensitivity(*system, analysis, all, tightOptions());
    const auto extrapolated = finiteDifferenceExponentSensitivity(*system, analysis, all, tightOptions(), richardson());
    const std::string form = system->isTimeInvariant() ? "multiblade" : "rotating";
    // The canonical order against the reference: d, d̄, 0, 0 for ν_β; zeros for the others.
    const Complex expected[] = {d, std::conj(d), 0.0, 0.0};
    for (int j = 0; j < 4; ++j)
      EXPECT_LE(std::abs(adjoint.d_exponent(zero_roots[j], 0) - expected[j]), 1e-6 * std::abs(d)) << form << ", " << j;
    const std::pair<const char*, const ExponentSensitivity*> others[] = {
        {"chain rule", &chain}, {"central differences", &central}, {"Richardson", &extrapolated}};
    for (const auto& [method, sensitivity] : others)
      for (int i = 0; i < all.size(); ++i)
        for (int k : zero_roots)
          EXPECT_LE(std::abs(sensitivity->d_exponent(k, i) - adjoint.d_exponent(k, i)), 1e-5 * std::abs(d))
              << form << ", " << method << ", " << all.names[i] << ", mode " << k << ": "
              << sensitivity->d_exponent(k, i) << " against the adjoint's " << adjoint.d_exponent(k, i);
  }
}

// Just off ν_β = 1 the hover rotor's four free-body roots are distinct: two stay at 0 (the body
// angles enter no equation) and two are at (ν_β − 1)(−2.8 ± 0.768i), at ν_β = 1 ± 1e-6 1.5e-6
// apart and 2.9e-6 from 0, their eigenvectors nearly coinciding (condition number 0.39/|ν_β − 1|).
// defectiveClusters takes them for one defective root, and the analytic methods' Jordan analysis
// said "a Jordan chain longer than two" (multiblade: (Φ(T) − Λ₀)² vanished on 3 of the 4
// directions) or "the starts do not stay eigenvectors" (rotating form: the basis's starts tilt by
// O(ν_β − 1)), structures they do not have. They are distinct roots (docs/models.md D-11), whose
// Eq. 24 values are as sensitive as κ²·rtol = 0.15 here: null, with a note saying so and giving
// the numbers, which are checked against A's eigen-decomposition (closed form). Finite differences
// write each root's rate on its own mode (the canonical order of D-7 put the conjugates' below
// ν_β = 1). Neither the Jordan point itself nor the critically damped blade is called distinct,
// and at ν_β = 1 ± 1e-5 (resolved) both analytic methods give A's eigenvalue derivatives.
TEST(DefectiveRoot, DistinctRootsJustOffUnitFlapFrequencyAreNotCalledAJordanStructure) {
  auto nearZero = [](const FloquetAnalysis& analysis) {
    std::vector<int> modes;
    for (size_t k = 0; k < analysis.modes.size(); ++k)
      if (std::abs(analysis.modes[k].exponent) < 1e-3) modes.push_back(static_cast<int>(k));
    return modes;
  };
  const Complex d = freeBodyLeavingRate();  // −2.80 + 0.77i, from A's eigenvalues at ν_β = 1 ± 1e-5
  FloquetOptions options;  // the CLI's: rtol 1e-12
  options.azimuth_steps = 128;
  for (const double offset : {1e-6, -1e-6, 1e-7, -1e-7}) {
    // Closed form at ±1e-6 (at ±1e-7 A's own eigenvalues in double are 1e-3 off the split): the
    // roots 0, 0, δd, δd̄, so the spread |δd| and the split 2|δ Im d| (to O(δ)); and the leaving
    // pair's condition number ‖w‖‖s‖/|ws| from A's eigenvectors (a simple root's: basis-free).
    const bool numbers = std::abs(offset) > 5e-7;
    double condition = 0;
    {
      AutoDiffSystem<RotorBodyHoverMultiblade> constant;
      constant.setParameter("nu_beta", 1.0 + offset);
      Matrix A(10, 10);
      constant.systemMatrix(0.0, A);
      const Eigen::EigenSolver<Matrix> eigen(A);
      const ComplexMatrix S = eigen.eigenvectors();
      const ComplexMatrix W = S.inverse();
      for (int j = 0; j < 10; ++j) {
        const double size = std::abs(eigen.eigenvalues()(j));
        if (size > 0.5 * std::abs(offset) && size < 1e-3)
          condition = std::max(condition, W.row(j).norm() * S.col(j).norm() / std::abs((W.row(j) * S.col(j))(0, 0)));
      }
    }
    std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                               std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
    for (auto& system : forms) {
      std::ostringstream label;
      label << (system->isTimeInvariant() ? "multiblade" : "rotating") << ", ν_β − 1 = " << offset;
      const std::string what = label.str();
      system->setParameter("nu_beta", 1.0 + offset);
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      const std::vector<int> modes = nearZero(analysis);
      ASSERT_EQ(modes.size(), 4u) << what;
      const auto groups = defectiveMultiplierGroups(analysis);
      ASSERT_EQ(groups.size(), 1u) << what;
      ASSERT_EQ(groups[0], modes) << what;
      const CloseDistinctRoots close = closeDistinctRoots(analysis, groups[0]);
      EXPECT_TRUE(close.distinct) << what << ": σ " << close.sigma << ", floor " << close.floor;
      if (numbers) {
        const double spread = std::abs(offset * d), pair = 2 * std::abs(offset * d.imag());
        EXPECT_LE(std::abs(close.spread - spread), 1e-3 * spread) << what;
        EXPECT_LE(std::abs(close.closest - pair), 1e-3 * pair) << what;
        EXPECT_LE(std::abs(close.condition - condition), 0.05 * condition) << what;
      }
      const auto all = selectParameters(*system, {"nu_beta", "lock_number", "roll_inertia", "pitch_inertia"});
      const auto adjoint = adjointExponentSensitivity(*system, analysis, all);
      const auto chain = chainRuleExponentSensitivity(*system, analysis, all, options.integrator);
      for (const auto* method : {&adjoint, &chain}) {
        for (int k : modes)
          for (int i = 0; i < all.size(); ++i)
            EXPECT_FALSE(std::isfinite(method->d_exponent(k, i).real())) << what << ", " << methodName(method->method);
        std::string note;
        std::ostringstream prefix;
        prefix << "modes";
        for (int k : modes) prefix << ' ' << k;
        for (const auto& text : method->notes)
          if (text.rfind(prefix.str() + " are", 0) == 0) note = text;
        EXPECT_NE(note.find("are distinct roots closer than the analysis resolves"), std::string::npos) << what << ": " << note;
        EXPECT_EQ(note.find("Jordan chain"), std::string::npos) << what << ": " << note;
        EXPECT_EQ(note.find("do not stay eigenvectors"), std::string::npos) << what << ": " << note;
        std::ostringstream sensitivity;
        sensitivity << std::setprecision(2) << "up to " << close.sensitivity() << " relative";
        EXPECT_NE(note.find(sensitivity.str()), std::string::npos) << what << ": " << note;
      }
      // Finite differences write them, each on its own mode: the roots are 0 at ν_β = 1, so
      // dλ_k/dν_β = λ_k/(ν_β − 1) + O(ν_β − 1) (47·|ν_β − 1| here). Put in the canonical order of a
      // defective root (D-7), below ν_β = 1 each leaving root took its conjugate's rate (off by 1.5).
      const auto differences = finiteDifferenceExponentSensitivity(*system, analysis, all, options);
      for (int k : modes) {
        const Complex expected = analysis.modes[k].exponent / offset;
        EXPECT_LE(std::abs(differences.d_exponent(k, 0) - expected), 1e-3 * std::abs(d))
            << what << ", finite differences, mode " << k << ": " << differences.d_exponent(k, 0) << " for " << expected;
      }
    }
  }
  // A Jordan block is not distinct: the rotor at ν_β = 1 (both forms), the critically damped blade.
  std::unique_ptr<PeriodicSystem> jordan[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                              std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>(),
                                              std::make_unique<AutoDiffSystem<FlappingBlade>>()};
  jordan[0]->setParameter("nu_beta", 1.0);
  jordan[1]->setParameter("nu_beta", 1.0);
  jordan[2]->setParameter("lock_number", 16.0);
  jordan[2]->setParameter("k_beta", 0.0);
  jordan[2]->setParameter("advance_ratio", 0.0);
  for (auto& system : jordan) {
    const FloquetAnalysis analysis = analyzeFloquet(*system, options);
    const auto groups = defectiveMultiplierGroups(analysis);
    ASSERT_EQ(groups.size(), 1u);
    const CloseDistinctRoots close = closeDistinctRoots(analysis, groups[0]);
    EXPECT_FALSE(close.distinct) << "σ " << close.sigma << ", floor " << close.floor;
    EXPECT_LT(close.sigma, 1e-3 * close.floor);
  }
  // Resolved (ν_β = 1 ± 1e-5): both methods give the derivatives of A's eigenvalues, both forms.
  for (const double offset : {1e-5, -1e-5}) {
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    constant.setParameter("nu_beta", 1.0 + offset);
    std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                               std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
    for (const std::string name : {"nu_beta", "lock_number"}) {
      ComplexVector eigenvalues;
      const ComplexVector exact = constantSystemDerivative(constant, name, &eigenvalues);
      for (auto& system : forms) {
        system->setParameter("nu_beta", 1.0 + offset);
        const FloquetAnalysis analysis = analyzeFloquet(*system, options);
        const auto one = selectParameters(*system, {name});
        const auto adjoint = adjointExponentSensitivity(*system, analysis, one);
        const auto chain = chainRuleExponentSensitivity(*system, analysis, one, options.integrator);
        for (int k : nearZero(analysis)) {
          int j = 0;
          for (int c = 1; c < eigenvalues.size(); ++c)
            if (std::abs(eigenvalues(c) - analysis.modes[k].exponent) < std::abs(eigenvalues(j) - analysis.modes[k].exponent)) j = c;
          for (const auto* method : {&adjoint, &chain})
            EXPECT_LE(std::abs(method->d_exponent(k, 0) - exact(j)), 1e-6 * std::max(1.0, std::abs(exact(j))))
                << methodName(method->method) << ", " << name << ", ν_β − 1 = " << offset << ", mode " << k << " ("
                << (system->isTimeInvariant() ? "multiblade" : "rotating") << "): " << method->d_exponent(k, 0)
                << " for " << exact(j);
        }
      }
    }
  }
}

// orderDefectiveRates on its own: ties within kDefectiveRateTie of the largest modulus (a finite
// difference's truncation error) neither reorder a conjugate pair nor two roots that stay.
TEST(DefectiveRoot, TheCanonicalRateOrderIgnoresDifferencesBelowItsTie) {
  const double e = 1e-6;
  std::vector<Complex> rates = {{0.0, e}, {-2.8 + e, -0.77}, {e, -e}, {-2.8, 0.77 + e}};
  orderDefectiveRates(rates);
  const Complex expected[] = {{-2.8, 0.77 + e}, {-2.8 + e, -0.77}, {e, -e}, {0.0, e}};  // the last two by real part
  for (int j = 0; j < 4; ++j) EXPECT_EQ(rates[j], expected[j]) << j;
  // Real rates of one modulus: the larger real part first, whatever the imaginary round-off.
  std::vector<Complex> real = {{-1.5, 1e-9}, {1.5, -1e-9}, {-2.5, 0.0}};
  orderDefectiveRates(real);
  EXPECT_EQ(real[0], Complex(-2.5, 0.0));
  EXPECT_EQ(real[1], Complex(1.5, -1e-9));
  EXPECT_EQ(real[2], Complex(-1.5, 1e-9));
}

// The critically damped blade (γ = 16, k_β = 0, μ = 0) is a Jordan chain whose coupling G_tx does
// not vanish for γ and k_β (λ = −1 ± i√k_β: a square-root branch point), and vanishes for μ while
// the roots still leave linearly, at a rate only the second order gives (docs/models.md D-5): the
// first harmonic averages out of the first-order block. A method that took the eigenvalues of that
// block (0) would be wrong: the Floquet roots at μ = h and h/2 (independent analyses) show a
// nonzero linear rate. The analytic methods must write null for all three, saying which case.
TEST(DefectiveRoot, ACriticallyDampedBladesAdvanceRatioRateIsNotFirstOrder) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("lock_number", 16.0);
  blade.setParameter("k_beta", 0.0);
  blade.setParameter("advance_ratio", 0.0);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  ASSERT_EQ(defectiveClusters(analysis).size(), 1u);
  // The rate: |λ(μ) + 1|/μ at μ = h and h/2 agree (linear), and is not 0.
  double rate[2];
  for (int level = 0; level < 2; ++level) {
    const double h = level == 0 ? 1e-3 : 5e-4;
    auto copy = blade.clone();
    copy->setParameter("advance_ratio", h);
    const FloquetAnalysis moved = analyzeFloquet(*copy, options);
    double largest = 0;
    for (const auto& mode : moved.modes) largest = std::max(largest, std::abs(mode.principal_exponent + 1.0));
    rate[level] = largest / h;
  }
  EXPECT_GT(rate[1], 1.0);  // λ = −1 ± 1.886iμ
  EXPECT_LE(std::abs(rate[0] - rate[1]), 1e-2 * rate[1]);  // a √ rate would differ by √2
  const auto all = selectParameters(blade, {"lock_number", "k_beta", "advance_ratio"});
  const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
  const auto chain = chainRuleExponentSensitivity(blade, analysis, all, options.integrator);
  for (const auto* method : {&adjoint, &chain}) {
    EXPECT_FALSE(method->d_exponent.array().isFinite().any()) << methodName(method->method);
    std::string note;
    for (const auto& text : method->notes)
      if (text.find("defective") != std::string::npos) note = text;
    EXPECT_NE(note.find("with lock_number, k_beta the coupling"), std::string::npos) << note;
    EXPECT_NE(note.find("with advance_ratio that coupling vanishes"), std::string::npos) << note;
  }
}

TEST(RepeatedRoot, AFrequencyLockedClusterSplitsAsTheChainRuleSays) {
  // Undamped oscillators at 0.7 and 1.7/rev: λ₂ − λ₁ = i, one repeated multiplier whose exponents
  // lie on different branches. Its cluster block carries e^{(λ_b−λ_a)ψ} (the block is
  // W_c Φ⁻¹A′Φ S_c); without it the adjoint split a derivative the chain rule (and finite
  // differences) put at zero into ±0.46i. Seen as a periodic system (ObservedFrom): as a
  // time-invariant one its two eigenvalues of A are two modes, no degenerate cluster.
  AutoDiffSystem<ConstantOscillators> oscillators;
  oscillators.setParameter("damping_1", 0.0);
  oscillators.setParameter("damping_2", 0.0);
  oscillators.setParameter("frequency_1", 0.7);
  oscillators.setParameter("frequency_2", 1.7);
  const testing::ObservedFrom system(oscillators, 0.0, true);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  bool harmonic_cluster = false;
  for (const auto& cluster : repeatedMultiplierClusters(analysis))
    for (const auto& pair : analysis.locked_pairs) harmonic_cluster |= pair.harmonic != 0 && pair.first == cluster[0];
  ASSERT_TRUE(harmonic_cluster);
  const auto all = selectParameters(system, system.parameterNames());
  const auto adjoint = adjointExponentSensitivity(system, analysis, all);
  const auto chain = chainRuleExponentSensitivity(system, analysis, all, options.integrator);
  for (Eigen::Index k = 0; k < adjoint.d_exponent.rows(); ++k)
    for (int i = 0; i < all.size(); ++i)
      EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - chain.d_exponent(k, i)), 1e-7 * std::max(1.0, std::abs(chain.d_exponent(k, i))))
          << "mode " << k << " " << all.names[i] << ": adjoint " << adjoint.d_exponent(k, i) << ", chain rule "
          << chain.d_exponent(k, i);
}

// A time-invariant system's eigenvalues of A congruent modulo i are one multiplier but two modes,
// each with the derivative of its own eigenvalue of A, w_jᵀ(∂A/∂p)s_j/(w_jᵀs_j) (∂A/∂p by central
// differences of A). Treated as a degenerate cluster in a mixed basis, the split roots went to the
// wrong modes, differently per method and parameter: the multiblade hover rotor's −0.1976 + 1.5i
// had dλ/dγ −0.0408 + 0.0062i (adjoint) for −0.0408 − 0.0062i and dλ/dν_β −0.0427 − 1.1956i (chain
// rule) for −0.0427 + 1.1956i. Every mode, parameter and method, from a base on either branch;
// no degenerate-cluster note for such a pair.
TEST(RepeatedRoot, ATimeInvariantSystemsCongruentRootsHaveTheDerivativesOfTheirEigenvaluesOfA) {
  for (const auto& system : testing::congruentTimeInvariantSystems()) {
    const auto all = selectParameters(*system, system->parameterNames());
    const testing::SystemEigenReference reference = testing::systemEigenReference(*system, all.names);
    ASSERT_TRUE(testing::hasCongruentEigenvalues(reference, system->period()));
    for (BranchRule branch : {BranchRule::Dominant, BranchRule::Principal}) {
      FloquetOptions options = tightOptions();
      options.branch = branch;
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      ASSERT_FALSE(analysis.locked_pairs.empty());
      const ExponentSensitivity methods[] = {
          adjointExponentSensitivity(*system, analysis, all),
          chainRuleExponentSensitivity(*system, analysis, all, options.integrator),
          finiteDifferenceExponentSensitivity(*system, analysis, all, options, FiniteDifferenceOptions{})};
      int checked = 0;
      for (size_t k = 0; k < analysis.modes.size(); ++k) {
        double residual = 0;
        const int j = testing::eigenvalueOf(reference, analysis.eigenvectors.col(k), &residual);
        EXPECT_LE(residual, 1e-9 * reference.A.norm()) << "mode " << k << " is no eigenvector of A (the reference below is a guess)";
        if (testing::repeatedInA(reference, j)) continue;  // the free body's double zero (its own cluster)
        for (const auto& method : methods)
          for (int i = 0; i < all.size(); ++i) {
            const Complex want = reference.derivatives(j, i), got = method.d_exponent(k, i);
            EXPECT_LE(std::abs(got - want), 1e-6 * std::max(1.0, std::abs(want)))
                << methodName(method.method) << ", " << all.names[i] << ", mode " << k << " " << analysis.modes[k].exponent
                << (branch == BranchRule::Dominant ? " (dominant)" : " (principal)") << ": " << got << " for " << want;
            ++checked;
          }
      }
      EXPECT_GE(checked, 3 * 4 * all.size()) << system->parameterNames()[0];  // the congruent pair and its conjugate, or the hover rotor's other roots too
      for (const auto& cluster : repeatedMultiplierClusters(analysis))
        for (int k : cluster) {
          double residual = 0;
          EXPECT_TRUE(testing::repeatedInA(reference, testing::eigenvalueOf(reference, analysis.eigenvectors.col(k), &residual)))
              << "mode " << k << " " << analysis.modes[k].exponent << " in a degenerate cluster";
        }
    }
  }
}

// A time-invariant system's congruent pair has unique eigenvectors (A's) and eigenvector
// derivatives (docs/models.md N-9): the adjoint's, against A's own eigenvectors at p ± h
// normalized as the analysis normalizes u_k (Eq. 28, or Hermitian with the phase reference; an
// eigendecomposition of A, no Floquet analysis). They were reported unavailable as a locked pair.
TEST(RepeatedRoot, ATimeInvariantSystemsCongruentPairHasTheEigenvectorDerivativesOfA) {
  for (const auto& system : testing::congruentTimeInvariantSystems()) {
    const auto all = selectParameters(*system, system->parameterNames());
    const double T = system->period();
    for (BranchRule branch : {BranchRule::Dominant, BranchRule::Principal}) {
      FloquetOptions options = tightOptions();
      options.branch = branch;
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      const EigenvectorSensitivity adjoint = adjointEigenvectorSensitivity(*system, analysis, all);
      EigenvectorSensitivity differenced;
      finiteDifferenceExponentSensitivity(*system, analysis, all, options, FiniteDifferenceOptions{}, &differenced);
      int checked = 0;
      for (const auto& pair : analysis.locked_pairs) {
        if (!distinctSystemEigenvalues(analysis, pair.first, pair.second)) continue;
        for (int k : {pair.first, pair.second}) {
          const std::string where = system->parameterNames()[0] + " system, mode " + std::to_string(k) +
                                    (branch == BranchRule::Dominant ? " (dominant)" : " (principal)");
          ASSERT_TRUE(adjoint.available[k]) << where << ": " << adjoint.unavailable_reason[k];
          EXPECT_FALSE(differenced.available[k]) << where;
          EXPECT_NE(differenced.unavailable_reason[k].find("congruent modulo i"), std::string::npos) << where;
          const EigenvectorNormalization& rule = analysis.modes[k].normalization;
          const ComplexVector u0 = analysis.U[0].col(k);
          int largest = 0;
          u0.cwiseAbs().maxCoeff(&largest);
          // A's eigenvector nearest μ_k, normalized as u_k(0) is.
          auto normalized = [&](const PeriodicSystem& at) {
            const Eigen::EigenSolver<Matrix> eigen(testing::systemMatrixOf(at));
            Eigen::Index j = 0;
            (eigen.eigenvalues().array() - analysis.modes[k].system_eigenvalue).abs().minCoeff(&j);
            ComplexVector s = eigen.eigenvectors().col(j);
            if (rule.kind == EigenvectorNormalization::Kind::Transpose) {
              s /= std::sqrt(T * Complex(s.transpose() * s));
              if ((s + u0).norm() < (s - u0).norm()) s = -s;
            } else {
              s /= s.norm() * std::sqrt(T);
              s *= std::conj(s(rule.phase_state)) / std::abs(s(rule.phase_state));
            }
            return s;
          };
          ASSERT_LE((normalized(*system) - u0).norm(), 1e-9 * u0.norm()) << where << ": the reference's normalization is not the analysis's";
          for (int i = 0; i < all.size(); ++i) {
            const double p = system->parameter(all.names[i]), h = 1e-5 * std::max(1.0, std::abs(p));
            auto copy = system->clone();
            copy->setParameter(all.names[i], p + h);
            const ComplexVector plus = normalized(*copy);
            copy->setParameter(all.names[i], p - h);
            const ComplexVector ds = (plus - normalized(*copy)) / (2 * h);
            for (size_t j = 0; j < analysis.U.size(); j += 7) {
              // u_k(ψ) = s_k e^{i m ω ψ} (m = 0 on the dominant branch): the same factor on du_k
              const Complex factor = analysis.U[j](largest, k) / u0(largest);
              const ComplexVector want = ds * factor, got = adjoint.dU[i][j].col(k);
              EXPECT_LE((got - want).norm(), 1e-6 * std::max(1.0, want.norm()))
                  << where << ", d/d" << all.names[i] << ", sample " << j << ": |du| " << got.norm() << " for " << want.norm();
            }
            ++checked;
          }
        }
      }
      EXPECT_GE(checked, 2 * all.size()) << system->parameterNames()[0];
    }
  }
}

// The same hover case in the rotating frame: a periodic system, whose repeated multiplier of the
// cyclic pair (−0.1976 ± 2.5i on the dominant branch, 5i apart) is genuine (no A to tell its
// modes apart): degenerate perturbation theory, as documented. The cluster's derivatives, as a
// set, are the multiblade pair's (w_jᵀA′s_j of the constant A), by every method.
TEST(RepeatedRoot, TheRotatingFramesGenuineRepeatedMultiplierSplitsIntoTheMultibladePair) {
  AutoDiffSystem<RotorBodyHover> rotor;
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  testing::setCongruentHoverCase(rotor);
  testing::setCongruentHoverCase(constant);
  const auto all = selectParameters(rotor, rotor.parameterNames());
  const testing::SystemEigenReference reference = testing::systemEigenReference(constant, all.names);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
  const ExponentSensitivity methods[] = {
      adjointExponentSensitivity(rotor, analysis, all), chainRuleExponentSensitivity(rotor, analysis, all, options.integrator),
      finiteDifferenceExponentSensitivity(rotor, analysis, all, options, FiniteDifferenceOptions{})};
  int pairs = 0;
  for (const auto& cluster : repeatedMultiplierClusters(analysis)) {
    if (std::abs(analysis.modes[cluster[0]].exponent) < 1e-6) continue;  // the free body's double zero
    ASSERT_EQ(cluster.size(), 2u);
    ++pairs;
    // The multiblade roots congruent with the cluster's exponent: the cyclic pair.
    std::vector<int> roots;
    for (Eigen::Index j = 0; j < reference.values.size(); ++j)
      if (distanceModuloHarmonics(reference.values(j), analysis.modes[cluster[0]].exponent, kTwoPi) < 1e-9) roots.push_back(static_cast<int>(j));
    ASSERT_EQ(roots.size(), 2u);
    for (const auto& method : methods)
      for (int i = 0; i < all.size(); ++i) {
        const Complex a = method.d_exponent(cluster[0], i), b = method.d_exponent(cluster[1], i);
        const Complex x = reference.derivatives(roots[0], i), y = reference.derivatives(roots[1], i);
        const double tolerance = 1e-6 * std::max(1.0, std::abs(x));
        EXPECT_LE(std::min(std::abs(a - x) + std::abs(b - y), std::abs(a - y) + std::abs(b - x)), tolerance)
            << methodName(method.method) << ", " << all.names[i] << ": {" << a << ", " << b << "} for {" << x << ", " << y << "}";
      }
  }
  EXPECT_EQ(pairs, 1);
}

// floquet.lock_tolerance may be raised to 0.01 (docs/spec_format.md): a pair of distinct roots
// within it is locked, so its eigenvector derivatives are withheld, but its eigenvalue
// derivatives are still those of two distinct roots. The flapping blade at k_β = 0.202, μ = 0.3
// has its pair 0.017 apart modulo i (Im ±0.0086 per rev); treated as a repeated multiplier, the
// adjoint gave dλ/dμ = −0.12 and the chain rule +0.12 (both real) for −0.49i. Checked against
// central differences of independent analyses.
TEST(FrequencyLock, AWideLockToleranceDoesNotMakeDistinctRootsADegenerateCluster) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("k_beta", 0.202);
  blade.setParameter("advance_ratio", 0.3);
  FloquetOptions options = tightOptions();
  options.lock_tolerance = 0.01;
  const FloquetAnalysis analysis = analyzeFloquet(blade, options);
  ASSERT_EQ(analysis.locked_pairs.size(), 1u);
  ASSERT_GT(analysis.locked_pairs[0].distance, 1e-3);  // distinct roots, locked by the wide tolerance
  const auto all = selectParameters(blade, blade.parameterNames());
  const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
  const auto chain = chainRuleExponentSensitivity(blade, analysis, all, options.integrator);
  const auto eigenvectors = adjointEigenvectorSensitivity(blade, analysis, all);
  for (size_t k = 0; k < analysis.modes.size(); ++k) EXPECT_FALSE(eigenvectors.available[k]);
  for (int i = 0; i < all.size(); ++i) {
    const double p = blade.parameter(all.names[i]), h = 1e-6;
    FloquetAnalysis side[2];
    for (int s = 0; s < 2; ++s) {
      auto copy = blade.clone();
      copy->setParameter(all.names[i], p + (s ? -h : h));
      side[s] = analyzeFloquet(*copy, tightOptions());
    }
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      Complex at[2];
      for (int s = 0; s < 2; ++s) {  // the nearest root modulo i, moved onto the base's branch
        double best = INFINITY;
        for (const auto& mode : side[s].modes) {
          int harmonic = 0;
          const double d = distanceModuloHarmonics(mode.exponent, analysis.modes[k].exponent, kTwoPi, &harmonic);
          if (d < best) best = d, at[s] = mode.exponent - Complex(0, harmonic);
        }
      }
      const Complex difference = (at[0] - at[1]) / (2 * h);
      EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - difference), 1e-5 * std::max(1.0, std::abs(difference)))
          << all.names[i] << " mode " << k << ": adjoint " << adjoint.d_exponent(k, i) << ", differences " << difference;
      EXPECT_LE(std::abs(chain.d_exponent(k, i) - difference), 1e-5 * std::max(1.0, std::abs(difference)))
          << all.names[i] << " mode " << k << ": chain rule " << chain.d_exponent(k, i) << ", differences " << difference;
    }
  }
  EXPECT_TRUE(adjoint.notes.empty()) << adjoint.notes.front();
}

// At ν_β = 1 the body does not feel the blades' stiffness and the three blade roots coincide
// (a repeated multiplier: in the multiblade form the exponents −γ/16 + i(√(1−γ²/256) + m) on three
// branches). The parameter splits them: every split root's derivative, as the adjoint's degenerate
// perturbation theory gives it, must be among the finite differences of the cluster. Matching
// each side to the base paired one root at +h with another at −h (the mean of two derivatives).
// The multiblade form seen as a periodic system (ObservedFrom): as a time-invariant one its three
// roots are distinct eigenvalues of A, no cluster, each checked against A in
// FiniteDifferences.ATimeInvariantSystemsRootsNearlyCongruentModuloIAreNotSwapped.
TEST(FrequencyLock, FiniteDifferencesOfARepeatedRootPairTheSplitRootsAcrossTheStep) {
  for (auto scheme : {FiniteDifferenceOptions::Scheme::Central, FiniteDifferenceOptions::Scheme::Richardson}) {
    AutoDiffSystem<RotorBodyHoverMultiblade> multiblade;
    multiblade.setParameter("nu_beta", 1.0);
    testing::ObservedFrom rotor(multiblade, 0.0, true);
    const FloquetOptions options = tightOptions();
    const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
    const auto clusters = repeatedMultiplierClusters(analysis);
    const auto all = selectParameters(rotor, {"nu_beta", "lock_number"});
    const auto adjoint = adjointExponentSensitivity(rotor, analysis, all);
    FiniteDifferenceOptions fd;
    fd.scheme = scheme;
    const auto differences = finiteDifferenceExponentSensitivity(rotor, analysis, all, options, fd);
    const auto defective = defectiveClusters(analysis);
    int checked = 0;
    for (const auto& cluster : clusters) {
      bool body = false;  // the defective body roots (DefectiveRoot.TheAnalyticMethodsGiveTheFreeBodys…)
      for (const auto& other : defective) body |= std::find(other.begin(), other.end(), cluster[0]) != other.end();
      if (body) continue;
      ASSERT_EQ(cluster.size(), 3u);
      for (int i = 0; i < all.size(); ++i)
        for (int a : cluster) {
          double nearest = INFINITY;
          for (int b : cluster) nearest = std::min(nearest, std::abs(differences.d_exponent(b, i) - adjoint.d_exponent(a, i)));
          EXPECT_LE(nearest, 1e-5 * std::max(1.0, std::abs(adjoint.d_exponent(a, i))))
              << all.names[i] << " mode " << a << ": adjoint " << adjoint.d_exponent(a, i);
          ++checked;
        }
    }
    EXPECT_EQ(checked, 12);  // two clusters (the conjugate triples), three modes, two parameters
  }
}

// Two identical oscillators (ω = 0.8, ζ = 0.05): each root pair is a repeated multiplier with a
// two-dimensional eigenspace, whose basis the analysis takes concentrated on oscillator 1 and on
// oscillator 2 (alignRepeatedEigenvectors). A parameter of oscillator 1 splits it: the root it
// moves is oscillator 1's, at the closed form dλ/dω₁ = −ζ ± i√(1−ζ²), dλ/dζ₁ = −ω ∓ iωζ/√(1−ζ²),
// and oscillator 2's stays. Every method must put the moving root on the mode labelled
// oscillator 1. Finite differences, whose two split roots start at the same λ, decided between
// them by their exponents, i.e. at random: in the bench's rotor-body the free body's pitch
// stiffness moved body roll by −3.9948 in finite differences and body pitch in the adjoint.
TEST(RepeatedRoot, EveryMethodPutsASplitRootOnTheModeItContinues) {
  AutoDiffSystem<ConstantOscillators> system;
  const double omega = 0.8, zeta = 0.05;
  for (const char* name : {"frequency_1", "frequency_2"}) system.setParameter(name, omega);
  for (const char* name : {"damping_1", "damping_2"}) system.setParameter(name, zeta);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  ASSERT_EQ(repeatedMultiplierClusters(analysis).size(), 2u);
  const auto all = selectParameters(system, {"frequency_1", "damping_1", "frequency_2", "damping_2"});
  std::vector<std::pair<std::string, ExponentSensitivity>> methods;
  methods.emplace_back("adjoint", adjointExponentSensitivity(system, analysis, all));
  methods.emplace_back("chain rule", chainRuleExponentSensitivity(system, analysis, all, options.integrator));
  methods.emplace_back("central differences", finiteDifferenceExponentSensitivity(system, analysis, all, options));
  methods.emplace_back("Richardson", finiteDifferenceExponentSensitivity(system, analysis, all, options, richardson()));
  int labelled[2] = {0, 0};
  for (size_t k = 0; k < analysis.modes.size(); ++k) {
    const int oscillator = analysis.modes[k].label == "oscillator 1" ? 0 : 1;
    ++labelled[oscillator];
    const double side = analysis.modes[k].exponent.imag() > 0 ? 1.0 : -1.0;
    const double root = std::sqrt(1 - zeta * zeta);
    for (int i = 0; i < all.size(); ++i) {
      const bool own = all.names[i].back() == (oscillator == 0 ? '1' : '2');
      const bool frequency = all.names[i].rfind("frequency", 0) == 0;
      const Complex exact = !own ? Complex(0.0)
                            : frequency ? Complex(-zeta, side * root)
                                        : Complex(-omega, -side * omega * zeta / root);
      for (const auto& [method, sensitivity] : methods)
        EXPECT_LE(std::abs(sensitivity.d_exponent(k, i) - exact), 1e-6)
            << method << ", mode " << k << " (" << analysis.modes[k].label << "), " << all.names[i] << ": "
            << sensitivity.d_exponent(k, i) << " for " << exact;
    }
  }
  EXPECT_EQ(labelled[0], 2);
  EXPECT_EQ(labelled[1], 2);
}

// Two identical oscillators, differentiated by their coupling κ at κ = 0: each of the two repeated
// multipliers splits into the symmetric and antisymmetric motions, λ = −ζω ± i√(ω²(1 − ζ²) ± κ), so
// dλ/dκ = ±i/(2ω_d), and both split roots hold the two oscillators equally (1/√2 each): the tie goes
// by the split values' order (assignSplitRoots), the same in every method. Finite differences took
// it from their one-sided offsets, whose common curvature h·λ''/2 made the −i/(2ω_d) root the larger
// |Im| at +1.29i: mode by mode they gave the adjoint's and the chain rule's values with the sign
// flipped there.
TEST(RepeatedRoot, ASplitThatHoldsBothModesEquallyGoesToTheSameModeInEveryMethod) {
  AutoDiffSystem<ConstantOscillators> system;
  const double omega = 1.3, zeta = 0.1;
  for (const char* name : {"frequency_1", "frequency_2"}) system.setParameter(name, omega);
  for (const char* name : {"damping_1", "damping_2"}) system.setParameter(name, zeta);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  ASSERT_EQ(repeatedMultiplierClusters(analysis).size(), 2u);
  const auto coupling = selectParameters(system, {"coupling"});
  FiniteDifferenceOptions forward;
  forward.scheme = FiniteDifferenceOptions::Scheme::Forward;
  const auto adjoint = adjointExponentSensitivity(system, analysis, coupling);
  std::vector<std::pair<std::string, ExponentSensitivity>> methods;
  methods.emplace_back("chain rule", chainRuleExponentSensitivity(system, analysis, coupling, options.integrator));
  methods.emplace_back("central differences", finiteDifferenceExponentSensitivity(system, analysis, coupling, options));
  methods.emplace_back("Richardson", finiteDifferenceExponentSensitivity(system, analysis, coupling, options, richardson()));
  methods.emplace_back("forward differences", finiteDifferenceExponentSensitivity(system, analysis, coupling, options, forward));
  const double split = 1.0 / (2.0 * omega * std::sqrt(1.0 - zeta * zeta));
  for (const auto& cluster : repeatedMultiplierClusters(analysis)) {
    ASSERT_EQ(cluster.size(), 2u);
    // The adjoint's pair is the closed form's, ±i/(2ω_d), one on each mode.
    EXPECT_LE(std::abs(adjoint.d_exponent(cluster[0], 0) + adjoint.d_exponent(cluster[1], 0)), 1e-9);
    EXPECT_LE(std::abs(std::abs(adjoint.d_exponent(cluster[0], 0).imag()) - split), 1e-9);
    EXPECT_LE(std::abs(adjoint.d_exponent(cluster[0], 0).real()), 1e-9);
    for (int k : cluster)
      for (const auto& [method, sensitivity] : methods)
        EXPECT_LE(std::abs(sensitivity.d_exponent(k, 0) - adjoint.d_exponent(k, 0)), 1e-5)
            << method << ", mode " << k << " (" << analysis.modes[k].label << ", λ = " << analysis.modes[k].exponent
            << "): " << sensitivity.d_exponent(k, 0) << ", adjoint " << adjoint.d_exponent(k, 0);
  }
}

// The constant oscillator at ω = 100, ζ = 0.99, λ = −99 ± 14.106736i (e^{λT} = 1e-270, 64 segments,
// docs/models.md N-7): each segment's Floquet form Φ(σ_s)S has that mode's column at e^{−99σ_s}
// (1e-160 at σ_s = 3.7) beside O(1) ones, and its inverse, taken as it was, divided by |pivot|²,
// which underflows: V was NaN from ψ = 3.73 on and the adjoint failed ("non-finite derivative")
// from ζω ≈ 59.5 on, on the samples' trapezoid rule (N = 128) and on the panels (N = 9) alike.
// Against the closed form λ = −ζω ± iω√(1 − ζ²).
TEST(HeavilyDampedModes, AModeDecayingByE270PerPeriodHasItsAdjointDerivatives) {
  AutoDiffSystem<ConstantOscillators> system;
  const double omega = 100.0, zeta = 0.99;
  system.setParameter("frequency_1", omega);
  system.setParameter("damping_1", zeta);
  const auto all = selectParameters(system, {"frequency_1", "damping_1", "frequency_2"});
  for (int N : {128, 9}) {
    FloquetOptions options = tightOptions();
    options.azimuth_steps = N;
    const FloquetAnalysis analysis = analyzeFloquet(system, options);
    for (int j = 0; j < N; ++j) ASSERT_TRUE(analysis.V[j].allFinite()) << "N = " << N << ", sample " << j;
    const auto adjoint = adjointExponentSensitivity(system, analysis, all);
    const double root = std::sqrt(1 - zeta * zeta);
    int checked = 0;
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      if (analysis.modes[k].label != "oscillator 1") continue;
      ++checked;
      const Complex lambda = analysis.modes[k].exponent;
      ASSERT_LE(std::abs(lambda.real() + zeta * omega), 1e-8);
      const double side = lambda.imag() > 0 ? 1.0 : -1.0;
      const Complex exact[] = {Complex(-zeta, side * root), Complex(-omega, -side * omega * zeta / root), Complex(0.0)};
      for (int i = 0; i < all.size(); ++i)
        EXPECT_LE(std::abs(adjoint.d_exponent(k, i) - exact[i]), 1e-7 * std::max(1.0, std::abs(exact[i])))
            << "N = " << N << ", mode " << k << ", " << all.names[i] << ": " << adjoint.d_exponent(k, i) << " for " << exact[i];
    }
    EXPECT_EQ(checked, 2);
  }
}

// The rotating-frame hover rotor at ν_β = 1: the blades' triple root is one multiplier, whose
// eigenspace basis is the single blades (each 1/√3 of every split root), so no mode is nearer one
// split root than another. The methods must still agree mode by mode (the tie goes by the split
// values' order, assignSplitRoots), on the derivatives the multiblade form's split gives.
TEST(RepeatedRoot, ASymmetricRotorsSplitRootsGoToTheSameModesInEveryMethod) {
  AutoDiffSystem<RotorBodyHover> rotor;
  rotor.setParameter("nu_beta", 1.0);
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
  const auto all = selectParameters(rotor, {"nu_beta", "lock_number"});
  const auto adjoint = adjointExponentSensitivity(rotor, analysis, all);
  const auto chain = chainRuleExponentSensitivity(rotor, analysis, all, options.integrator);
  const auto differences = finiteDifferenceExponentSensitivity(rotor, analysis, all, options);
  int compared = 0;
  std::vector<bool> defective(analysis.modes.size(), false);
  for (const auto& cluster : defectiveClusters(analysis))
    for (int k : cluster) defective[k] = true;
  for (const auto& cluster : repeatedMultiplierClusters(analysis)) {
    if (defective[cluster[0]]) continue;  // the body roots: their rates are a set (docs/models.md D-9)
    for (int i = 0; i < all.size(); ++i)
      for (int k : cluster) {
        const Complex a = adjoint.d_exponent(k, i);
        EXPECT_LE(std::abs(chain.d_exponent(k, i) - a), 1e-7 * std::max(1.0, std::abs(a))) << all.names[i] << " mode " << k;
        EXPECT_LE(std::abs(differences.d_exponent(k, i) - a), 1e-5 * std::max(1.0, std::abs(a)))
            << all.names[i] << " mode " << k << ": finite differences " << differences.d_exponent(k, i) << ", adjoint " << a;
        ++compared;
      }
  }
  EXPECT_GE(compared, 6);
}

// Two oscillators locked modulo i (λ₂ − λ₁ = i: ω₂√(1−ζ₂²) = ω₁√(1−ζ₁²) + 1, ζ₂ω₂ = ζ₁ω₁), one
// repeated multiplier. Their coupling κ moves both roots by O(κ²) (the symmetric stiffness
// coupling shifts ω₁² and ω₂² by ∓κ²/(ω₂² − ω₁²)): dλ/dκ = 0 for every root. Central differences
// paired the split roots across the step by λ(p+h) − λ ≈ −(λ(p−h) − λ), i.e. a root with the
// other's mirror, and gave ±2.1e-5i (O(h)).
TEST(RepeatedRoot, ASplitEvenInTheParameterHasZeroDerivative) {
  AutoDiffSystem<ConstantOscillators> system;
  const double omega_1 = 0.7, zeta_1 = 0.05;
  const double damped_2 = omega_1 * std::sqrt(1 - zeta_1 * zeta_1) + 1.0, decay = zeta_1 * omega_1;
  const double omega_2 = std::sqrt(damped_2 * damped_2 + decay * decay);
  system.setParameter("frequency_1", omega_1);
  system.setParameter("damping_1", zeta_1);
  system.setParameter("frequency_2", omega_2);
  system.setParameter("damping_2", decay / omega_2);
  // Time-invariant, its two eigenvalues of A are two modes (no cluster); seen as a periodic system
  // (ObservedFrom) they are one repeated multiplier, whose split roots the sides pair.
  const testing::ObservedFrom periodic(system, 0.0, true);
  const FloquetOptions options = tightOptions();
  for (const PeriodicSystem* view : {static_cast<const PeriodicSystem*>(&system), static_cast<const PeriodicSystem*>(&periodic)}) {
    const FloquetAnalysis analysis = analyzeFloquet(*view, options);
    ASSERT_EQ(repeatedMultiplierClusters(analysis).empty(), view->isTimeInvariant());
    const auto coupling = selectParameters(*view, {"coupling"});
    for (const auto& fd : {FiniteDifferenceOptions{}, richardson()}) {
      const auto differences = finiteDifferenceExponentSensitivity(*view, analysis, coupling, options, fd);
      for (size_t k = 0; k < analysis.modes.size(); ++k)
        EXPECT_LE(std::abs(differences.d_exponent(k, 0)), 1e-7)
            << "mode " << k << " (time-invariant " << view->isTimeInvariant() << "): " << differences.d_exponent(k, 0);
    }
  }
}

TEST(RotorBodyHover, EveryParameterAdjointMatchesChainRuleAndFiniteDifferences) {
  AutoDiffSystem<RotorBodyHover> periodic;
  const FloquetOptions options = tightOptions();
  const FloquetAnalysis analysis = analyzeFloquet(periodic, options);
  const auto all = selectParameters(periodic, periodic.parameterNames());
  const auto adjoint = adjointExponentSensitivity(periodic, analysis, all);
  const auto chain = chainRuleExponentSensitivity(periodic, analysis, all, options.integrator);
  const auto fd = finiteDifferenceExponentSensitivity(periodic, analysis, all, options, richardson());
  EXPECT_LE((adjoint.d_exponent - chain.d_exponent).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LE((adjoint.d_exponent - fd.d_exponent).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LE(adjoint.quadrature_error, 1e-10);
}

TEST(FlappingBlade, DerivativesIdenticalOnPrincipalAndDominantBranches) {
  AutoDiffSystem<FlappingBlade> blade;
  FloquetOptions principal_options = tightOptions();
  principal_options.branch = BranchRule::Principal;
  const FloquetAnalysis principal = analyzeFloquet(blade, principal_options);   // λ₁
  const FloquetAnalysis dominant = analyzeFloquet(blade, tightOptions());       // λ₂ = λ₁ ± i
  ASSERT_NE(principal.modes[0].branch_shift, dominant.modes[0].branch_shift);
  const auto all = selectParameters(blade, blade.parameterNames());
  const auto d1 = adjointExponentSensitivity(blade, principal, all);
  const auto d2 = adjointExponentSensitivity(blade, dominant, all);
  const auto fd = finiteDifferenceExponentSensitivity(blade, dominant, all, tightOptions(), richardson());
  const auto match = matchModes(dominant, principal);
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < all.size(); ++i) {
      const Complex on_dominant = d2.d_exponent(k, i);
      EXPECT_LE(std::abs(on_dominant - d1.d_exponent(match[k], i)), 1e-10) << all.names[i];
      EXPECT_LE(std::abs(on_dominant - fd.d_exponent(k, i)), 1e-7 * std::max(1.0, std::abs(on_dominant)))
          << all.names[i];
    }
}

TEST(ClosedForm, Equation24ReducesToLeftRightEigenvectorFormula) {
  AutoDiffSystem<ConstantOscillators> system;
  system.setParameter("coupling", 0.2);
  const FloquetAnalysis analysis = analyzeFloquet(system, tightOptions());
  for (const std::string name : {"frequency_1", "damping_2", "coupling"}) {
    ComplexVector lambda;
    const ComplexVector classic = constantSystemDerivative(system, name, &lambda);
    const auto adjoint = adjointExponentSensitivity(system, analysis, selectParameters(system, {name}));
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      int match = 0;
      for (Eigen::Index c = 0; c < lambda.size(); ++c)
        if (std::abs(lambda(c) - analysis.modes[k].exponent) < std::abs(lambda(match) - analysis.modes[k].exponent))
          match = c;
      EXPECT_LE(std::abs(adjoint.d_exponent(k, 0) - classic(match)), 1e-10) << name;
    }
  }
}

TEST(ClosedForm, UncoupledOscillatorDerivativeByHand) {
  // λ = −ζω + iω√(1−ζ²): ∂λ/∂ω = −ζ + i√(1−ζ²).
  AutoDiffSystem<ConstantOscillators> system;
  const FloquetAnalysis analysis = analyzeFloquet(system, tightOptions());
  const auto d = adjointExponentSensitivity(system, analysis, selectParameters(system, {"frequency_1"}));
  const double z = system.parameters().damping_1, w = system.parameters().frequency_1;
  const Complex root(-z * w, w * std::sqrt(1 - z * z));
  for (size_t k = 0; k < analysis.modes.size(); ++k) {
    const Complex lambda = analysis.modes[k].exponent;
    if (distanceModuloHarmonics(lambda, root, kTwoPi) < 1e-8)
      EXPECT_LE(std::abs(d.d_exponent(k, 0) - Complex(-z, std::sqrt(1 - z * z))), 1e-10);
    else if (distanceModuloHarmonics(lambda, std::conj(root), kTwoPi) < 1e-8)
      EXPECT_LE(std::abs(d.d_exponent(k, 0) - Complex(-z, -std::sqrt(1 - z * z))), 1e-10);
    else
      EXPECT_LE(std::abs(d.d_exponent(k, 0)), 1e-10);
  }
}

double relativeError(const std::vector<ComplexMatrix>& a, const std::vector<ComplexMatrix>& b, int column) {
  double diff = 0, size = 0;
  for (size_t j = 0; j < a.size(); ++j) {
    diff = std::max(diff, (a[j].col(column) - b[j].col(column)).cwiseAbs().maxCoeff());
    size = std::max(size, b[j].col(column).cwiseAbs().maxCoeff());
  }
  return diff / std::max(size, 1e-2);  // a vanishing derivative is compared with U's scale (~0.4)
}

TEST(EigenvectorDerivatives, AdjointEqualsFiniteDifferencesOfNormalizedU) {
  AutoDiffSystem<FlappingBlade> blade;
  AutoDiffSystem<RotorBodyHover> hover;
  for (const PeriodicSystem* system : {static_cast<const PeriodicSystem*>(&blade),
                                       static_cast<const PeriodicSystem*>(&hover)}) {
    const FloquetOptions options = tightOptions();
    const FloquetAnalysis analysis = analyzeFloquet(*system, options);
    const auto all = selectParameters(*system, system->parameterNames());
    const auto adjoint = adjointEigenvectorSensitivity(*system, analysis, all);
    EigenvectorSensitivity fd;
    finiteDifferenceExponentSensitivity(*system, analysis, all, options, richardson(), &fd);
    int checked = 0;
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      if (!adjoint.available[k]) continue;
      for (int i = 0; i < all.size(); ++i) {
        EXPECT_LE(relativeError(adjoint.dU[i], fd.dU[i], k), 1e-6) << all.names[i] << " mode " << k;
        ++checked;
      }
    }
    EXPECT_GE(checked, 2 * all.size());
  }
}

const char* ruleName(NormalizationRule rule) {
  return rule == NormalizationRule::Automatic ? "automatic" : rule == NormalizationRule::Hermitian ? "hermitian" : "equation_28";
}

// Counts of what compareWithIndependentDifferences checked.
struct IndependentDifferenceCounts {
  int checked = 0;              // (mode, parameter) pairs compared
  int hermitian = 0;            // of them, modes normalized Hermitian
  int off_mean = 0;             // of them, Hermitian modes whose phase reference is not the mean (harmonic ≠ 0)
  int finite_differences = 0;   // pairs where finite differences of the base record were compared too
};

// The reported U itself, re-analysed at p ± h (fresh analyses, each choosing its own
// normalization), against the adjoint dU/dp and against finite differences through the base
// analysis's normalization record (finiteDifferenceExponentSensitivity), for every available mode
// and every parameter of `system`.
IndependentDifferenceCounts compareWithIndependentDifferences(const PeriodicSystem& system, const FloquetOptions& options,
                                                              const std::string& context) {
  IndependentDifferenceCounts counts;
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  const auto all = selectParameters(system, system.parameterNames());
  const auto adjoint = adjointEigenvectorSensitivity(system, analysis, all);
  EigenvectorSensitivity fd;
  finiteDifferenceExponentSensitivity(system, analysis, all, options, richardson(), &fd);
  for (int i = 0; i < all.size(); ++i) {
    const double p = system.parameter(all.names[i]);
    const double h = 1e-5 * std::max(std::abs(p), 1.0);
    std::vector<FloquetAnalysis> side;
    for (double sign : {1.0, -1.0}) {
      auto copy = system.clone();
      copy->setParameter(all.names[i], p + sign * h);
      side.push_back(analyzeFloquet(*copy, options));
    }
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      if (!adjoint.available[k]) continue;
      int match[2];
      for (int s = 0; s < 2; ++s) {  // the same mode at p ± h: nearest exponent
        match[s] = 0;
        for (size_t q = 1; q < side[s].modes.size(); ++q)
          if (std::abs(side[s].modes[q].exponent - analysis.modes[k].exponent) <
              std::abs(side[s].modes[match[s]].exponent - analysis.modes[k].exponent))
            match[s] = static_cast<int>(q);
      }
      // Eq. 28 fixes u up to its sign: align each side with the base (the Hermitian one fixes the phase)
      Complex sign[2] = {1.0, 1.0};
      for (int s = 0; s < 2; ++s) {
        Complex overlap = 0;
        for (size_t j = 0; j < analysis.U.size(); ++j)
          overlap += analysis.U[j].col(k).dot(side[s].U[j].col(match[s]));
        if (overlap.real() < 0) sign[s] = -1.0;
      }
      std::vector<ComplexMatrix> difference(analysis.U.size(), analysis.U[0]);
      for (size_t j = 0; j < analysis.U.size(); ++j)
        difference[j].col(k) = (sign[0] * side[0].U[j].col(match[0]) - sign[1] * side[1].U[j].col(match[1])) / (2 * h);
      EXPECT_LE(relativeError(adjoint.dU[i], difference, static_cast<int>(k)), 1e-6)
          << context << ": adjoint, " << all.names[i] << " mode " << k << " (" << analysis.modes[k].label << ")";
      if (fd.available[k]) {
        EXPECT_LE(relativeError(fd.dU[i], difference, static_cast<int>(k)), 1e-6)
            << context << ": finite differences, " << all.names[i] << " mode " << k << " (" << analysis.modes[k].label << ")";
        ++counts.finite_differences;
      }
      ++counts.checked;
      const EigenvectorNormalization& normalization = analysis.modes[k].normalization;
      if (normalization.kind == EigenvectorNormalization::Kind::Hermitian) {
        ++counts.hermitian;
        if (normalization.phase_harmonic != 0) ++counts.off_mean;
      }
    }
  }
  return counts;
}

// The hover rotor in blade coordinates has cyclic modes with Eq. 28 degenerate, normalized
// Hermitian with the phase of one state fixed; its three blades have equal mean magnitudes, and
// choosing whichever was larger by round-off rotated U by e^{±2πi/3} between p and p + h (the
// difference quotient ~1e5 instead of dU/dp). Forcing Eq. 28 on them scaled by a round-off
// ∫uᵀu (|u| ~ 4e6, dU/dp ~ 1e10): they fall back to the Hermitian normalization, as Automatic does.
TEST(EigenvectorDerivatives, AdjointEqualsDifferencesOfIndependentlyNormalizedAnalyses) {
  for (NormalizationRule rule : {NormalizationRule::Automatic, NormalizationRule::Hermitian, NormalizationRule::Equation28}) {
    AutoDiffSystem<RotorBodyHover> hover;
    FloquetOptions options = tightOptions();
    options.normalization = rule;
    options.azimuth_steps = 32;
    const auto counts = compareWithIndependentDifferences(hover, options, std::string("rule ") + ruleName(rule));
    const int P = static_cast<int>(hover.parameterNames().size());
    EXPECT_GE(counts.checked, 8 * P);
    EXPECT_GE(counts.hermitian, 6 * P);  // the cyclic modes (and every mode with the Hermitian rule)
    EXPECT_GE(counts.finite_differences, 8 * P);
  }
}

// On the principal branch a mode's content may lie at harmonic ±1 (the multiblade hover's roots
// near ±1.05/rev have u(ψ) = s e^{±iψ}: mean 0 to round-off), and a phase set by the mean of the
// largest state was round-off's: u(0) turned 7.6° for Δγ = 1e-4 and dU/dp was 100% off the
// differences for four modes, in both hover forms. The phase reference is the largest Fourier
// coefficient over states and harmonics, recorded at the base.
TEST(EigenvectorDerivatives, PhaseReferenceIsWellDefinedOnThePrincipalBranch) {
  AutoDiffSystem<RotorBodyHover> periodic;
  AutoDiffSystem<RotorBodyHoverMultiblade> multiblade;
  int off_mean = 0;
  for (PeriodicSystem* system : {static_cast<PeriodicSystem*>(&periodic), static_cast<PeriodicSystem*>(&multiblade)}) {
    system->setParameter("lock_number", 5.0);
    for (NormalizationRule rule : {NormalizationRule::Automatic, NormalizationRule::Hermitian}) {
      FloquetOptions options = tightOptions();
      options.branch = BranchRule::Principal;
      options.normalization = rule;
      options.azimuth_steps = 32;
      const auto counts = compareWithIndependentDifferences(
          *system, options, std::string(system->isTimeInvariant() ? "multiblade" : "periodic") + ", rule " + ruleName(rule));
      const int P = static_cast<int>(system->parameterNames().size());
      EXPECT_GE(counts.checked, 8 * P);
      EXPECT_GE(counts.finite_differences, 8 * P);
      if (rule == NormalizationRule::Hermitian) EXPECT_EQ(counts.hermitian, counts.checked);
      off_mean += counts.off_mean;
    }
  }
  EXPECT_GE(off_mean, 4);  // the defect's case is exercised: modes whose phase is not set by a mean
}

TEST(EigenvectorDerivatives, PanelsEqualTheSpectralSolutionOnSmoothSystems) {
  // docs/models.md N-6: a system that says it is not azimuthally smooth gets Eq. 27a by
  // variation of constants over the sample intervals, with the forcing integrated on adaptive
  // panels. On smooth systems the DFT of the samples (Eq. 27b) is spectrally exact; the two must
  // agree for both diagonal treatments, for odd N, on the flapping blade in forward flight and the
  // rotor-body in hover (10 states, damping rates far apart: both recurrence directions).
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  AutoDiffSystem<RotorBodyHover> hover;
  for (const PeriodicSystem* system : {static_cast<const PeriodicSystem*>(&blade),
                                       static_cast<const PeriodicSystem*>(&hover)})
    for (int N : {64, 129}) {
      FloquetOptions options = tightOptions();
      options.azimuth_steps = N;
      const testing::ObservedFrom rough(*system, 0.0, false);
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      const auto all = selectParameters(*system, system->parameterNames());
      for (auto diagonal : {EigenvectorDiagonal::Exact, EigenvectorDiagonal::PaperConstant}) {
        const auto spectral = adjointEigenvectorSensitivity(*system, analysis, all, diagonal);
        const auto panels = adjointEigenvectorSensitivity(rough, analysis, all, diagonal);
        EXPECT_EQ(spectral.quadrature_panels, 0);
        EXPECT_GE(panels.quadrature_panels, kAdjointInitialPanels);
        EXPECT_LE(panels.quadrature_error, kAdjointEigenvectorTolerance);
        EXPECT_GT(panels.rhs_evaluations, panels.quadrature_nodes);  // Φ between the samples: one more integration
        for (size_t k = 0; k < analysis.modes.size(); ++k) {
          if (!spectral.available[k]) continue;
          for (int i = 0; i < all.size(); ++i)
            EXPECT_LE(relativeError(panels.dU[i], spectral.dU[i], k), 1e-11)
                << all.names[i] << " mode " << k << " N " << N;
        }
      }
    }
}

TEST(FiniteDifferences, RichardsonEstimatesTheTruncationErrorOfItsCentralDifference) {
  // With a step large enough for truncation to dominate, |D(h/2) − D(h)|/3 is the error of the
  // central difference at h/2 to leading order (against the adjoint, exact to 1e-12 here), and the
  // extrapolated value is far better. One-step schemes report no estimate. The blade in hover:
  // its roots (−0.375 ± 1.034i) are far from coalescing, so large steps stay on one branch.
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.0);
  const FloquetAnalysis analysis = analyzeFloquet(blade, tightOptions());
  const auto all = selectParameters(blade, {"lock_number", "k_beta"});
  const auto exact = adjointExponentSensitivity(blade, analysis, all);
  FiniteDifferenceOptions extrapolated = richardson(), half;
  extrapolated.relative_step = 2e-2;
  half.relative_step = 1e-2;
  const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, all, tightOptions(), extrapolated);
  const auto central = finiteDifferenceExponentSensitivity(blade, analysis, all, tightOptions(), half);
  auto error = [&](const ExponentSensitivity& d) {
    double worst = 0;
    for (int i = 0; i < all.size(); ++i)
      worst = std::max(worst, (d.d_exponent.col(i) - exact.d_exponent.col(i)).cwiseAbs().maxCoeff() /
                                  exact.d_exponent.col(i).cwiseAbs().maxCoeff());
    return worst;
  };
  EXPECT_GT(error(central), 1e-6);  // truncation, not round-off
  EXPECT_GT(fd.truncation_error, 0.5 * error(central));
  EXPECT_LT(fd.truncation_error, 2.0 * error(central));
  EXPECT_LT(error(fd), 0.1 * fd.truncation_error);
  EXPECT_TRUE(std::isnan(central.truncation_error));
  // dλ/dμ vanishes in hover by symmetry: its noise is not a truncation error (0.3 when measured
  // against its own vanishing size).
  const auto with_mu = finiteDifferenceExponentSensitivity(blade, analysis, selectParameters(blade, blade.parameterNames()),
                                                           tightOptions(), richardson());
  EXPECT_LT(with_mu.truncation_error, 1e-5);
}

TEST(FiniteDifferences, ATimeInvariantSystemsRootsNearlyCongruentModuloIAreNotSwapped) {
  // The multiblade hover rotor at ν_β = 1.878: its cyclic root −0.1976 ± 1.50006i has its
  // conjugate 1.2e-4 away modulo i, less than the central step moves it (h = 8.6e-5 at rtol
  // 1e-13, dλ/dν_β ≈ 1.2i); matched modulo i, the step at −h took the conjugate and dλ/dν_β
  // was 0.49 off (0.33i for 1.20i at the CLI's default 1e-12). At ν_β = 1 the collective and
  // cyclic roots are λ, λ ± i, one repeated multiplier: the split roots went to the wrong modes
  // (dλ/dν_β of −0.165 + 1.986i was 1.023 + 0.843i for 0.007 + 1.013i). A time-invariant
  // system's roots are the eigenvalues of A: against the left/right eigenvector derivative of
  // the constant matrix, mode by mode.
  struct Point {
    double gamma, nu, roll, pitch;
    double watched_imag;  // |Im λ| of the roots the point is about
  };
  for (const Point& point : {Point{4.789348296088829, 1.8779713866012344, 29.084058715884378, 1.8269596737223663, 1.5},
                             Point{2.6431252543928494, 1.0, 13.524844938992349, 25.31167470037941, 1.986}}) {
    AutoDiffSystem<RotorBodyHoverMultiblade> constant;
    constant.setParameter("lock_number", point.gamma);
    constant.setParameter("nu_beta", point.nu);
    constant.setParameter("roll_inertia", point.roll);
    constant.setParameter("pitch_inertia", point.pitch);
    const FloquetAnalysis analysis = analyzeFloquet(constant, tightOptions());
    const auto all = selectParameters(constant, constant.parameterNames());
    const auto fd = finiteDifferenceExponentSensitivity(constant, analysis, all, tightOptions(), FiniteDifferenceOptions{});
    int watched = 0;
    for (int i = 0; i < all.size(); ++i) {
      ComplexVector eigenvalues;
      const ComplexVector exact = constantSystemDerivative(constant, all.names[i], &eigenvalues);
      for (size_t k = 0; k < analysis.modes.size(); ++k) {
        const Complex lambda = analysis.modes[k].exponent;
        if (std::abs(lambda) < 1e-8) continue;  // the rigid-body zeros (repeated; defective at ν_β = 1)
        Eigen::Index j;
        (eigenvalues.array() - lambda).abs().minCoeff(&j);
        ASSERT_LT(std::abs(eigenvalues(j) - lambda), 1e-9) << k;  // the dominant branch: A's eigenvalue
        if (i == 0 && std::abs(std::abs(lambda.imag()) - point.watched_imag) < 1e-3) ++watched;
        EXPECT_LT(std::abs(fd.d_exponent(k, i) - exact(j)), 1e-6 * std::max(1.0, std::abs(exact(j))))
            << all.names[i] << " mode " << k << " " << lambda << " nu_beta " << point.nu;
      }
    }
    EXPECT_EQ(watched, 2) << point.nu;  // the pair each point is about
  }
}

TEST(FiniteDifferences, ATimeInvariantRootMovingMoreThanHalfAHarmonicPerStepIsNotWrapped) {
  // The multiblade hover rotor at γ = 50, ν_β = 10, I_p = 0.01, I_q = 100: its cyclic-flap root
  // −0.0202 ± 122.27i moves by dλ/dI_p = −2.0064 ∓ 6072.95i, 0.61/rev over the default central
  // step h = 1e-4. Folded modulo i onto the base exponent, both one-sided differences wrapped by
  // one harmonic alike (no disagreement to retry on) and −2.0064 ± 3926.66i was written; the
  // forward scheme's h = 1e-6 was right. Against the left/right eigenvector derivative of A,
  // within each scheme's truncation error: central (h/I_p)² ~ 1e-4 at h = 1e-4 (6e-5 measured),
  // Richardson's fourth order far below 1e-6; the wrapped difference was 1.6 off.
  AutoDiffSystem<RotorBodyHoverMultiblade> constant;
  constant.setParameter("lock_number", 50.0);
  constant.setParameter("nu_beta", 10.0);
  constant.setParameter("roll_inertia", 0.01);
  constant.setParameter("pitch_inertia", 100.0);
  const FloquetAnalysis analysis = analyzeFloquet(constant);
  const auto roll = selectParameters(constant, {"roll_inertia"});
  ComplexVector eigenvalues;
  const ComplexVector exact = constantSystemDerivative(constant, "roll_inertia", &eigenvalues);
  for (const auto& [fd, tolerance] : {std::pair{FiniteDifferenceOptions{}, 1e-3}, std::pair{richardson(), 1e-6}}) {
    const auto differences = finiteDifferenceExponentSensitivity(constant, analysis, roll, FloquetOptions{}, fd);
    int fast = 0;
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      const Complex lambda = analysis.modes[k].exponent;
      if (std::abs(lambda) < 1e-8) continue;  // the rigid-body zeros
      Eigen::Index j;
      (eigenvalues.array() - lambda).abs().minCoeff(&j);
      ASSERT_LT(std::abs(eigenvalues(j) - lambda), 1e-8) << k;
      if (std::abs(lambda.imag()) > 100) ++fast;
      EXPECT_LT(std::abs(differences.d_exponent(k, 0) - exact(j)), tolerance * exact.cwiseAbs().maxCoeff())
          << "mode " << k << " " << lambda << ": " << differences.d_exponent(k, 0) << " for " << exact(j);
    }
    EXPECT_EQ(fast, 2);
  }
}

TEST(FiniteDifferences, APeriodicSystemsRootsNearlyCongruentModuloIAreNotSwapped) {
  // The rotating-frame hover rotor at the point above (ν_β = 1.878): its cyclic root is
  // −0.1976 ± 2.50006i on the dominant branch, the conjugate multipliers near −0.289 only 1.2e-4
  // apart modulo i, and the step moves them 1e-4 through the negative real axis (they cross, one
  // root's multiplier passing the other's). Matched modulo i alone, the step at −h took the
  // conjugate: dλ/dν_β 0.33i for 1.20i. Every mode against the chain rule (CVODES's dΦ(T)/dp),
  // central and Richardson, at the test's and the CLI's tolerances.
  AutoDiffSystem<RotorBodyHover> rotor;
  rotor.setParameter("lock_number", 4.789348296088829);
  rotor.setParameter("nu_beta", 1.8779713866012344);
  rotor.setParameter("roll_inertia", 29.084058715884378);
  rotor.setParameter("pitch_inertia", 1.8269596737223663);
  const auto all = selectParameters(rotor, rotor.parameterNames());
  for (double rtol : {1e-13, 1e-12}) {
    FloquetOptions options = tightOptions();
    options.integrator.relative_tolerance = rtol;
    options.integrator.absolute_tolerance = rtol / 100;
    const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
    const auto chain = chainRuleExponentSensitivity(rotor, analysis, all, options.integrator);
    int watched = 0;
    for (const auto& mode : analysis.modes) watched += std::abs(std::abs(mode.exponent.imag()) - 2.50006) < 1e-4;
    ASSERT_EQ(watched, 2);
    for (const auto& fd : {FiniteDifferenceOptions{}, richardson()}) {
      const auto differences = finiteDifferenceExponentSensitivity(rotor, analysis, all, options, fd);
      for (size_t k = 0; k < analysis.modes.size(); ++k)
        for (int i = 0; i < all.size(); ++i)
          EXPECT_LE(std::abs(differences.d_exponent(k, i) - chain.d_exponent(k, i)),
                    (rtol < 1e-12 ? 1e-6 : 1e-5) * std::max(1.0, std::abs(chain.d_exponent(k, i))))
              << all.names[i] << " mode " << k << " " << analysis.modes[k].exponent << ": differences "
              << differences.d_exponent(k, i) << ", chain rule " << chain.d_exponent(k, i) << ", rtol " << rtol;
    }
  }
}

TEST(FiniteDifferences, AStepAcrossUnitFlapFrequencyKeepsTheBodyPairApart) {
  // At ν_β = 1.00001 the central step (h = 1e-4 at rtol 1e-12) passes ν_β = 1, where the body pair
  // λ ≈ (−2.80 ± 0.77i)(ν_β − 1) meets at 0: at ν_β − h each root is where its conjugate was,
  // −(ν_β − 1 − h)/(ν_β − 1) times further. Matched by exponent alone (A's eigenvalues in the
  // multiblade form) the step took the conjugate: dλ/dν_β −2.800 ± 0.078i for −2.800 ± 0.768i.
  // The eigenvectors tell them apart. Both forms, every mode, against the chain rule.
  std::unique_ptr<PeriodicSystem> forms[] = {std::make_unique<AutoDiffSystem<RotorBodyHover>>(),
                                             std::make_unique<AutoDiffSystem<RotorBodyHoverMultiblade>>()};
  FloquetOptions options;  // the CLI's rtol 1e-12: h = 1e-4 crosses ν_β = 1
  for (auto& system : forms) {
    system->setParameter("nu_beta", 1.00001);
    const FloquetAnalysis analysis = analyzeFloquet(*system, options);
    const auto nu = selectParameters(*system, {"nu_beta"});
    const auto chain = chainRuleExponentSensitivity(*system, analysis, nu, options.integrator);
    const auto differences = finiteDifferenceExponentSensitivity(*system, analysis, nu, options, FiniteDifferenceOptions{});
    int body_pair = 0;
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      body_pair += std::abs(analysis.modes[k].exponent) < 1e-4 && std::abs(chain.d_exponent(k, 0)) > 1.0;
      EXPECT_LE(std::abs(differences.d_exponent(k, 0) - chain.d_exponent(k, 0)), 1e-5 * std::max(1.0, std::abs(chain.d_exponent(k, 0))))
          << "mode " << k << " " << analysis.modes[k].exponent << ": differences " << differences.d_exponent(k, 0)
          << ", chain rule " << chain.d_exponent(k, 0) << " (multiblade " << system->isTimeInvariant() << ")";
    }
    EXPECT_EQ(body_pair, 2) << system->isTimeInvariant();
  }
}

TEST(FiniteDifferences, AStepAcrossAPointWhereTheRootsAreNotSmoothIsNotWrittenAsANumber) {
  // The rotating-frame hover rotor at ν_β = 1.0001, rtol 1e-10: the central step h = 4.6e-4
  // passes ν_β = 1, where the collective and cyclic roots λ, λ ± i are one repeated multiplier
  // (ω_β² = ν_β² − 1 changes sign). dλ/dν_β was written silently as 1.667 + 0.504i for the flap
  // root −0.3122 + 0.9499i (2.735 + 0.153i by the chain rule), −2.805 + 0.169i for the body roll
  // root (−2.805 + 0.770i). The one-sided differences disagree there: those modes are differenced
  // again at h/8 (which no longer crosses ν_β = 1), with a note naming them. Two flap roots 7e-6
  // apart, which any step moves past each other, cannot be told apart: null, or a note that the
  // value may be the other root's (it is then one of the cluster's true derivatives).
  AutoDiffSystem<RotorBodyHover> rotor;
  rotor.setParameter("nu_beta", 1.0001);
  FloquetOptions options;
  options.integrator.relative_tolerance = 1e-10;
  options.integrator.absolute_tolerance = 1e-12;
  const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
  const auto nu = selectParameters(rotor, {"nu_beta", "lock_number"});
  const auto chain = chainRuleExponentSensitivity(rotor, analysis, nu, options.integrator);
  const auto fd = finiteDifferenceExponentSensitivity(rotor, analysis, nu, options);
  EXPECT_DOUBLE_EQ(finiteDifferenceStep(1.0001, 1.0, {}, options.integrator), std::cbrt(1e-10) * 1.0001);
  auto noted = [&](int k, const std::string& parameter, const std::string& what) {
    const std::string mode = "mode " + std::to_string(k) + " (";
    for (const auto& note : fd.notes)
      if (note.rfind(mode, 0) == 0 && note.find("parameter " + parameter + ":") != std::string::npos &&
          note.find(what) != std::string::npos)
        return true;
    return false;
  };
  int right = 0;
  for (int i = 0; i < nu.size(); ++i)
    for (int k = 0; k < static_cast<int>(analysis.modes.size()); ++k) {
      const Complex exact = chain.d_exponent(k, i);
      ASSERT_TRUE(std::isfinite(exact.real()));
      const Complex given = fd.d_exponent(k, i);
      const double tolerance = 1e-3 * std::max(1.0, std::abs(exact));
      if (std::abs(given - exact) <= tolerance) {
        ++right;
        continue;
      }
      if (!std::isfinite(given.real())) {  // unresolved: says so, and is listed
        EXPECT_TRUE(noted(k, nu.names[i], "written null")) << k;
        EXPECT_NE(std::find(fd.undefined_modes.begin(), fd.undefined_modes.end(), k), fd.undefined_modes.end()) << k;
        continue;
      }
      // Otherwise only a root that says it may be another's, and is another root's derivative.
      EXPECT_TRUE(noted(k, nu.names[i], "may belong to the other root"))
          << nu.names[i] << " mode " << k << " " << analysis.modes[k].exponent << ": " << given << " for " << exact;
      double nearest = INFINITY;
      for (int j = 0; j < static_cast<int>(analysis.modes.size()); ++j)
        nearest = std::min(nearest, std::abs(given - chain.d_exponent(j, i)));
      EXPECT_LE(nearest, tolerance) << nu.names[i] << " mode " << k;
    }
  // The flap root −0.3122 ± 0.9499i and the body roll root, wrong before, are right.
  for (int k = 0; k < static_cast<int>(analysis.modes.size()); ++k)
    if (std::abs(std::abs(analysis.modes[k].exponent.imag()) - 0.949933) < 1e-5 ||
        (analysis.modes[k].label == "body roll" && std::abs(analysis.modes[k].exponent) > 1e-6))
      EXPECT_LE(std::abs(fd.d_exponent(k, 0) - chain.d_exponent(k, 0)), 1e-3 * std::abs(chain.d_exponent(k, 0)))
          << k << " " << analysis.modes[k].exponent;
  EXPECT_GE(right, 12);
}

TEST(FiniteDifferences, SmoothRootsNeedNoSecondStep) {
  // The smoothness check costs nothing where the roots are smooth: two analyses per parameter
  // (central), no note, the values those of the plain central difference.
  for (double nu : {1.1, 1.3}) {
    AutoDiffSystem<RotorBodyHover> rotor;
    rotor.setParameter("nu_beta", nu);
    const FloquetOptions options = tightOptions();
    const FloquetAnalysis analysis = analyzeFloquet(rotor, options);
    const auto all = selectParameters(rotor, rotor.parameterNames());
    const auto fd = finiteDifferenceExponentSensitivity(rotor, analysis, all, options);
    EXPECT_TRUE(fd.notes.empty()) << fd.notes.front();
    const auto adjoint = adjointExponentSensitivity(rotor, analysis, all);
    EXPECT_LE((adjoint.d_exponent - fd.d_exponent).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(EigenvectorDerivatives, ASmoothSystemsUnresolvedSamplesGoToThePanels) {
  // The flapping blade at μ = 0.4 on N = 8, 9 and 16 samples: its forcing has harmonics the DFT
  // aliases (1.5e-2, 4e-3 and 6e-7 off), so the panels take over; against the eigenvector
  // perturbation of the shifted monodromy matrix. At N = 64 the DFT resolves it and stays.
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  const auto all = selectParameters(blade, blade.parameterNames());
  for (int N : {8, 9, 16, 64}) {
    FloquetOptions options = tightOptions();
    options.azimuth_steps = N;
    const FloquetAnalysis analysis = analyzeFloquet(blade, options);
    const auto derivatives = adjointEigenvectorSensitivity(blade, analysis, all);
    if (N < 64) {
      EXPECT_GT(derivatives.quadrature_panels, 0) << N;
      EXPECT_LE(derivatives.quadrature_error, kAdjointEigenvectorTolerance) << N;
    } else {
      EXPECT_EQ(derivatives.quadrature_panels, 0);
      EXPECT_LE(derivatives.quadrature_error, kAdjointEigenvectorTolerance);
    }
    for (int j : {0, N / 3, N - 1})
      EXPECT_LE(testing::largestShiftedMonodromyError(blade, analysis, derivatives, all, j), 1e-9) << "N " << N << " sample " << j;
  }
}

TEST(MemoizedSystem, RecallsTheNodesEq24EvaluatedWithTheSameNumbers) {
  // The hover rotor-body's Eq. 24 converges on 32 of the 128 samples; the eigenvector
  // derivatives then need all 128: 32 recalled, 96 evaluated, every number bitwise the same.
  AutoDiffSystem<RotorBodyHover> hover;
  const FloquetAnalysis analysis = analyzeFloquet(hover, tightOptions());
  const auto all = selectParameters(hover, hover.parameterNames());
  const auto exponents = adjointExponentSensitivity(hover, analysis, all);
  const auto eigenvectors = adjointEigenvectorSensitivity(hover, analysis, all);
  const MemoizedSystem memoized(hover);
  const auto memo_exponents = adjointExponentSensitivity(memoized, analysis, all);
  const auto memo_eigenvectors = adjointEigenvectorSensitivity(memoized, analysis, all);
  EXPECT_EQ(exponents.quadrature_nodes, 32);
  EXPECT_EQ(memoized.recalled(), 32);
  EXPECT_EQ(memoized.evaluations(), 128);
  EXPECT_EQ(memo_exponents.d_exponent, exponents.d_exponent);
  for (int i = 0; i < all.size(); ++i)
    for (size_t j = 0; j < analysis.azimuths.size(); ++j) ASSERT_EQ(memo_eigenvectors.dU[i][j], eigenvectors.dU[i][j]);
  // Another selection is passed through; no capacity keeps nothing; the view is read-only.
  const auto one = selectParameters(hover, {"lock_number"});
  adjointExponentSensitivity(memoized, analysis, one);
  EXPECT_EQ(memoized.recalled(), 32);
  const MemoizedSystem forgetful(hover, 0);
  adjointExponentSensitivity(forgetful, analysis, all);
  adjointExponentSensitivity(forgetful, analysis, all);
  EXPECT_EQ(forgetful.recalled(), 0);
  MemoizedSystem view(hover);
  EXPECT_THROW(view.setParameter("lock_number", 6.0), std::logic_error);
}

TEST(EigenvectorDerivatives, PaperConstantDiagonalDiffersFromFiniteDifferences) {
  // ERRATA 10: holding dη_kk constant (Tables 5/6 "present") misses the ψ-varying part.
  AutoDiffSystem<FlappingBlade> blade;
  const FloquetAnalysis analysis = analyzeFloquet(blade, tightOptions());
  const auto gamma = selectParameters(blade, {"lock_number"});
  const auto paper = adjointEigenvectorSensitivity(blade, analysis, gamma, EigenvectorDiagonal::PaperConstant);
  EigenvectorSensitivity fd;
  finiteDifferenceExponentSensitivity(blade, analysis, gamma, tightOptions(), richardson(), &fd);
  EXPECT_GT(relativeError(paper.dU[0], fd.dU[0], 0), 1e-2);
}

// Eigen leaves a ComplexEigenSolver's eigenvalues uninitialised when its Schur iteration fails (a
// block with non-finite entries, e.g. the hover rotor-body at inertias of 1e300): the cluster's
// derivatives are NaN (null), not the denormal garbage the memory held; a good block is split.
TEST(FrequencyLock, ADegenerateBlockWhoseEigenvaluesFailGivesNaNNotGarbage) {
  ComplexMatrix d_exponent = ComplexMatrix::Constant(3, 1, Complex(7.0, 7.0));
  ComplexMatrix bad(2, 2);
  bad << Complex(NAN, 0.0), Complex(1.0, 0.0), Complex(INFINITY, 0.0), Complex(2.0, 0.0);
  applyDegenerateBlock({0, 2}, bad, d_exponent, 0);
  for (int k : {0, 2}) {
    EXPECT_TRUE(std::isnan(d_exponent(k, 0).real()) && std::isnan(d_exponent(k, 0).imag())) << k << ": " << d_exponent(k, 0);
  }
  EXPECT_EQ(d_exponent(1, 0), Complex(7.0, 7.0));  // not in the cluster
  ComplexMatrix good(2, 2);
  good << Complex(1.0, 0.0), Complex(0.0, 0.0), Complex(0.0, 0.0), Complex(-2.0, 0.0);
  applyDegenerateBlock({0, 2}, good, d_exponent, 0);
  EXPECT_NEAR(std::abs(d_exponent(0, 0) - Complex(1.0, 0.0)), 0.0, 1e-14);
  EXPECT_NEAR(std::abs(d_exponent(2, 0) - Complex(-2.0, 0.0)), 0.0, 1e-14);
}

// Eigenvector derivatives of a locked pair: unavailable where the pair is one eigenspace (a
// periodic system), the adjoint's where it is two eigenvalues of A (time invariant, N-9).
TEST(FrequencyLock, EigenvectorDerivativesUnavailableEigenvalueDerivativesGiven) {
  AutoDiffSystem<ConstantOscillators> system;
  system.setParameter("damping_1", 0.05);
  system.setParameter("damping_2", 0.05 * 0.7 / 1.7);  // equal ζω: equal real parts
  system.setParameter("frequency_1", 0.7);
  system.setParameter("frequency_2", 1.7);
  // Damped frequencies must differ by exactly 1: solve ω₂√(1−ζ₂²) = ω₁√(1−ζ₁²) + 1 for ω₂ with ζ₂ω₂ = ζ₁ω₁.
  const double sigma = 0.05 * 0.7, wd1 = std::sqrt(0.7 * 0.7 - sigma * sigma);
  const double w2 = std::sqrt((wd1 + 1) * (wd1 + 1) + sigma * sigma);
  system.setParameter("frequency_2", w2);
  system.setParameter("damping_2", sigma / w2);
  const FloquetAnalysis analysis = analyzeFloquet(system, tightOptions());
  ASSERT_FALSE(analysis.locked_pairs.empty());
  const auto all = selectParameters(system, {"frequency_1", "coupling"});
  const auto eigenvectors = adjointEigenvectorSensitivity(system, analysis, all);
  for (size_t k = 0; k < analysis.modes.size(); ++k)
    EXPECT_TRUE(eigenvectors.available[k]) << "mode " << k << " (A's eigenvector): " << eigenvectors.unavailable_reason[k];
  {
    const testing::ObservedFrom periodic(system, 0.0, true);
    FloquetOptions modal = tightOptions();
    const FloquetAnalysis seen = analyzeFloquet(periodic, modal);
    ASSERT_FALSE(seen.locked_pairs.empty());
    const auto periodic_eigenvectors = adjointEigenvectorSensitivity(periodic, seen, all);
    int unavailable = 0;
    for (size_t k = 0; k < seen.modes.size(); ++k)
      if (!periodic_eigenvectors.available[k]) {
        ++unavailable;
        EXPECT_NE(periodic_eigenvectors.unavailable_reason[k].find("frequency-locked"), std::string::npos);
      }
    EXPECT_EQ(unavailable, 4);
  }
  // The closed form: ω₁ moves only oscillator 1, dλ/dω₁ = −ζ₁ ± i√(1−ζ₁²) for its roots, 0 for
  // oscillator 2's. A time-invariant system's repeated multiplier of λ₁ and λ₂ = λ₁ + i is two
  // eigenvalues of A, each mode with its own derivative (no degenerate cluster, no note), by every
  // method. Seen as a periodic system (ObservedFrom) the multiplier is one eigenspace, split along
  // the eigenvalues of the restricted perturbation: as a set (which root is "which" is arbitrary
  // at a double root) the analytic methods give the closed form, with the note.
  const auto one = selectParameters(system, {"frequency_1"});
  const double z = 0.05;
  const std::vector<Complex> expected = {Complex(-z, -std::sqrt(1 - z * z)), Complex(-z, std::sqrt(1 - z * z)), 0.0, 0.0};
  {
    const auto adjoint = adjointExponentSensitivity(system, analysis, one);
    const auto chain = chainRuleExponentSensitivity(system, analysis, one, tightOptions().integrator);
    const auto differences = finiteDifferenceExponentSensitivity(system, analysis, one, tightOptions(), FiniteDifferenceOptions{});
    EXPECT_TRUE(adjoint.notes.empty()) << adjoint.notes.front();
    for (size_t k = 0; k < analysis.modes.size(); ++k) {
      const Complex lambda = analysis.modes[k].exponent;  // oscillator 1's at ±0.70i (dominant branch), 2's at ±1.70i
      const Complex exact = std::abs(lambda.imag()) < 1.2 ? Complex(-z, (lambda.imag() > 0 ? 1 : -1) * std::sqrt(1 - z * z)) : Complex(0.0);
      for (const auto* method : {&adjoint, &chain, &differences})
        EXPECT_LE(std::abs(method->d_exponent(k, 0) - exact), 1e-7) << methodName(method->method) << ", mode " << k << " "
                                                                     << lambda << ": " << method->d_exponent(k, 0);
    }
  }
  const testing::ObservedFrom periodic(system, 0.0, true);
  const FloquetAnalysis periodic_analysis = analyzeFloquet(periodic, tightOptions());
  const auto adjoint = adjointExponentSensitivity(periodic, periodic_analysis, one);
  const auto chain = chainRuleExponentSensitivity(periodic, periodic_analysis, one, tightOptions().integrator);
  EXPECT_FALSE(adjoint.notes.empty());
  for (const auto* d : {&adjoint.d_exponent, &chain.d_exponent}) {
    std::vector<Complex> got(d->data(), d->data() + d->size());
    for (const Complex e : expected) {  // multiset match
      auto nearest = std::min_element(got.begin(), got.end(), [&](Complex a, Complex b) {
        return std::abs(a - e) < std::abs(b - e);
      });
      EXPECT_LE(std::abs(*nearest - e), 1e-7) << e << " in\n" << *d;
      got.erase(nearest);
    }
  }
}

TEST(FrequencyLock, FiniteDifferenceEigenvectorDerivativesOfALockedPairAreUnavailableNotNumbers) {
  // Undamped oscillators at 0.5 and 1.5 per rev: ±0.5i and ±1.5i share one multiplier (−1), so
  // every mode is locked with the others. The differences of U across ±h were written as numbers
  // of order 1e5 (the unit eigenvectors' derivative is O(1)): they must be refused, with the
  // reason: as a periodic system's the eigenvectors are any combination within the eigenspace;
  // as a time-invariant one's they are A's, but a step splits the multiplier by O(h) (N-9).
  AutoDiffSystem<ConstantOscillators> system;
  system.setParameter("frequency_1", 0.5);
  system.setParameter("frequency_2", 1.5);
  system.setParameter("damping_1", 0.0);
  system.setParameter("damping_2", 0.0);
  FloquetOptions options = tightOptions();
  options.azimuth_steps = 16;
  const FloquetAnalysis analysis = analyzeFloquet(system, options);
  ASSERT_EQ(analysis.locked_pairs.size(), 6u);
  const auto coupling = selectParameters(system, {"coupling"});
  EigenvectorSensitivity eigenvectors;
  finiteDifferenceExponentSensitivity(system, analysis, coupling, options, {}, &eigenvectors);
  ASSERT_EQ(eigenvectors.available.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_FALSE(eigenvectors.available[k]) << "mode " << k;
    EXPECT_NE(eigenvectors.unavailable_reason[k].find("congruent modulo i with mode"), std::string::npos)
        << eigenvectors.unavailable_reason[k];
  }
  const testing::ObservedFrom periodic(system, 0.0, true);
  const FloquetAnalysis seen = analyzeFloquet(periodic, options);
  EigenvectorSensitivity periodic_eigenvectors;
  finiteDifferenceExponentSensitivity(periodic, seen, coupling, options, {}, &periodic_eigenvectors);
  ASSERT_EQ(periodic_eigenvectors.available.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_FALSE(periodic_eigenvectors.available[k]) << "mode " << k;
    EXPECT_NE(periodic_eigenvectors.unavailable_reason[k].find("frequency-locked with mode"), std::string::npos)
        << periodic_eigenvectors.unavailable_reason[k];
  }
}

TEST(FrequencyLock, RealMultiplierRegionOfTheFlappingBladeKeepsExactDerivatives) {
  // Past μ ≈ 0.31 the flap pair locks to 1/rev: two real multipliers with distinct real parts
  // (the paper's frequency-locked region). Eq. 24 and the eigenvector derivatives stay valid.
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.4);
  const FloquetAnalysis analysis = analyzeFloquet(blade, tightOptions());
  ASSERT_TRUE(analysis.modes[0].real_multiplier);
  ASSERT_TRUE(analysis.modes[1].real_multiplier);
  EXPECT_GT(std::abs(analysis.modes[0].exponent.real() - analysis.modes[1].exponent.real()), 1e-3);
  EXPECT_NEAR(std::abs(analysis.modes[0].exponent.imag()), 1.0, 1e-12);
  const auto all = selectParameters(blade, blade.parameterNames());
  const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
  const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, all, tightOptions(), richardson());
  EXPECT_LE((adjoint.d_exponent - fd.d_exponent).cwiseAbs().maxCoeff(), 1e-7);
  // Both multipliers real: the derivatives are real too.
  EXPECT_LE(adjoint.d_exponent.imag().cwiseAbs().maxCoeff(), 1e-9);
}

TEST(AnyParameters, ThreeMethodsAgreeAtRandomDesignPoints) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    AutoDiffSystem<FlappingBlade> blade;
    blade.setParameter("lock_number", 3.0 + 6.0 * unit(random));
    blade.setParameter("k_beta", 0.4 * unit(random));
    blade.setParameter("advance_ratio", 0.45 * unit(random));
    const FloquetOptions options = tightOptions();
    const FloquetAnalysis analysis = analyzeFloquet(blade, options);
    const auto all = selectParameters(blade, blade.parameterNames());
    const auto adjoint = adjointExponentSensitivity(blade, analysis, all);
    const auto chain = chainRuleExponentSensitivity(blade, analysis, all, options.integrator);
    const auto fd = finiteDifferenceExponentSensitivity(blade, analysis, all, options, richardson());
    EXPECT_LE((adjoint.d_exponent - chain.d_exponent).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    EXPECT_LE((adjoint.d_exponent - fd.d_exponent).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
  }
}

TEST(AutomaticDifferentiation, SystemMatrixDerivativesMatchFiniteDifferences) {
  AutoDiffSystem<RotorBodyHover> hover;
  AutoDiffSystem<FlappingBlade> blade;
  for (PeriodicSystem* system : {static_cast<PeriodicSystem*>(&hover), static_cast<PeriodicSystem*>(&blade)}) {
    const auto names = system->parameterNames();
    const auto all = selectParameters(*system, names);
    for (double psi : {0.0, 0.7, 2.9}) {
      Matrix A;
      std::vector<Matrix> dA;
      system->systemMatrixDerivatives(psi, all.indices, A, dA);
      for (int i = 0; i < all.size(); ++i) {
        auto copy = system->clone();
        const double p = system->parameter(names[i]), h = 1e-6 * std::max(1.0, std::abs(p));
        const int n = system->dimension();
        Matrix plus(n, n), minus(n, n);
        copy->setParameter(names[i], p + h);
        copy->systemMatrix(psi, plus);
        copy->setParameter(names[i], p - h);
        copy->systemMatrix(psi, minus);
        EXPECT_LE((dA[i] - (plus - minus) / (2 * h)).cwiseAbs().maxCoeff(), 1e-8) << names[i];
      }
    }
  }
}


// The flapping blade (γ = 6, k_β = 0.21) at μ = 0.328507838285077 is 1e-5/rev from its 1/rev lock
// (principal Im λ = ±1e-5; the pair coalesces and splits into real multipliers within μ ± 1e-4):
// the central differences of its exponent straddle the branch point, their one-sided
// differences disagree at h and at h/8, and they are null with a note. Its eigenvectors are then
// not differenced either, but for that reason: they were said to have an eigenvector range above
// the N-8 limit, where its range is 1.3 and the adjoint gives their derivatives.
TEST(FiniteDifferences, AnUnresolvedRootsEigenvectorsAreUnavailableForThatReason) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.328507838285077);
  AnalysisRequest request;
  request.parameters = {"advance_ratio"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::FiniteDifference};
  request.eigenvector_derivatives = true;
  const AnalysisReport report = runAnalysis(blade, request);
  ASSERT_EQ(report.methods.size(), 2u);
  ASSERT_TRUE(report.methods[0].ok) << report.methods[0].error;
  ASSERT_TRUE(report.methods[1].ok) << report.methods[1].error;
  const auto& modes = report.floquet.modes;
  ASSERT_EQ(modes.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(std::abs(modes[k].principal_exponent.imag()), 1e-4) << "mode " << k;
    EXPECT_LT(modes[k].eigenvector_range, 10.0) << "mode " << k;
    // The adjoint: derivatives of both (a pair 2e-5 apart modulo i is not locked at 1e-7).
    EXPECT_TRUE(std::isfinite(std::abs(report.methods[0].exponents.d_exponent(k, 0)))) << "mode " << k;
    EXPECT_TRUE(report.methods[0].eigenvectors.available[k]) << report.methods[0].eigenvectors.unavailable_reason[k];
    const MethodOutcome& fd = report.methods[1];
    EXPECT_FALSE(std::isfinite(std::abs(fd.exponents.d_exponent(k, 0)))) << "mode " << k;
    ASSERT_FALSE(fd.eigenvectors.available[k]) << "mode " << k;
    const std::string& reason = fd.eigenvectors.unavailable_reason[k];
    EXPECT_EQ(reason.find("N-8"), std::string::npos) << reason;
    EXPECT_NE(reason.find("not smooth within"), std::string::npos) << reason;
  }
}


// A retried root's note quotes the central difference at the step h that failed the one-sided
// check, beside the one at h/8 that is reported. It quoted h/8's twice: the flapping blade 0.002/rev
// from its 1/rev lock (μ = 0.32811361408845174) has (λ(k_β + h) − λ(k_β − h))/2h = 6.532i at
// h = 1e-4 and 6.181i at h/8, and the note said "(central difference … + 6.181i)" for h.
TEST(FiniteDifferences, ARetriedRootsNoteQuotesTheCentralDifferenceAtTheFailedStep) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.32811361408845174);
  const FloquetOptions options;
  const FloquetAnalysis base = analyzeFloquet(blade, options);
  const ParameterSelection stiffness = selectParameters(blade, {"k_beta"});
  const double k = blade.parameter("k_beta");
  const double h = finiteDifferenceStep(k, blade.parameterScale("k_beta"), FiniteDifferenceOptions{}, options.integrator);
  // The central difference at h, by hand: the +Im root on either side.
  const auto root = [&](double value) {
    AutoDiffSystem<FlappingBlade> moved;
    moved.setParameter("advance_ratio", 0.32811361408845174);
    moved.setParameter("k_beta", value);
    const FloquetAnalysis analysis = analyzeFloquet(moved, options);
    return analysis.modes[0].exponent;
  };
  const Complex at_h = (root(k + h) - root(k - h)) / (2.0 * h);
  const auto fd = finiteDifferenceExponentSensitivity(blade, base, stiffness, options);
  const Complex reported = fd.d_exponent(0, 0);
  ASSERT_GT(std::abs(at_h - reported), 0.1);  // the two steps differ, so the note can tell them apart
  const std::string key = "mode 0 (";
  const std::string quoted = "(central difference ";
  bool found = false;
  for (const auto& note : fd.notes) {
    if (note.rfind(key, 0) != 0 || note.find("k_beta") == std::string::npos) continue;
    const size_t at = note.find(quoted);
    ASSERT_NE(at, std::string::npos) << note;
    std::istringstream in(note.substr(at + quoted.size()));
    double re = NAN, im = NAN;
    std::string sign;
    in >> re >> sign >> im;
    if (sign == "-") im = -im;
    EXPECT_NEAR(im, at_h.imag(), 1e-3 * std::abs(at_h)) << note;
    EXPECT_GT(std::abs(im - reported.imag()), 0.1) << note;
    found = true;
  }
  EXPECT_TRUE(found);
}

// A relative_step below what the integration resolves (1e-13 at rtol 1e-12; the spec allows any
// step in [0, 0.1]) made the flapping blade's differences at μ = 0.5 wrong by 3% (central) and
// 14× (Richardson) without a note. The note is there where the integration's error over h is a
// sizeable part of the derivative, and its error estimate covers the error the adjoint shows;
// the default step has no such note.
TEST(FiniteDifferences, AStepTheIntegrationDoesNotResolveIsNoted) {
  AutoDiffSystem<FlappingBlade> blade;
  blade.setParameter("advance_ratio", 0.5);
  const FloquetOptions options;
  const FloquetAnalysis base = analyzeFloquet(blade, options);
  const ParameterSelection all = selectParameters(blade, blade.parameterNames());
  const auto adjoint = adjointExponentSensitivity(blade, base, all);
  auto noted = [](const ExponentSensitivity& s, const std::string& name) {
    for (const auto& note : s.notes)
      if (note.rfind("parameter " + name + ": the step h = ", 0) == 0 && note.find("too small for the integration") != std::string::npos)
        return true;
    return false;
  };
  const auto defaults = finiteDifferenceExponentSensitivity(blade, base, all, options);
  for (int i = 0; i < all.size(); ++i) EXPECT_FALSE(noted(defaults, all.names[i])) << all.names[i];
  FiniteDifferenceOptions tiny;
  tiny.relative_step = 1e-13;
  const auto small = finiteDifferenceExponentSensitivity(blade, base, all, options, tiny);
  double worst = 0;
  for (int i = 0; i < all.size(); ++i) {
    EXPECT_TRUE(noted(small, all.names[i])) << all.names[i];
    for (int k = 0; k < base.dimension; ++k)
      if (std::isfinite(std::abs(small.d_exponent(k, i))))
        worst = std::max(worst, std::abs(small.d_exponent(k, i) - adjoint.d_exponent(k, i)));
  }
  EXPECT_GT(worst, 1e-3) << "the step is unresolved: the differences are visibly off";
}

}  // namespace
}  // namespace rotorsens
