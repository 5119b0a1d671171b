// The paper's Tables 4–6 (isolated flapping blade, γ = 6, k_β = 0.21, μ = 0.3) and the multiblade
// equivalence behind Table 1, asserted as ERRATA.md says they can be.

#include <cmath>

#include <gtest/gtest.h>

#include "rotorsens/finite_difference.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"
#include "../tools/paper_table3.hpp"

namespace rotorsens {
namespace {

using models::FlappingBlade;

// Table 4: |U_11| (= |U_12|) and |U_21| (= |U_22|) at ψ = 0, 2π/5, …, 8π/5, rows (β, β̇) (ERRATA 7).
const double kPsi[5] = {0.0, 1.2566, 2.5133, 3.7699, 5.0265};
const double kTable4Lambda1[2][5] = {{0.31246, 0.28770, 0.37784, 0.15251, 0.36839},
                                     {0.49625, 0.26737, 0.26203, 0.38446, 0.19917}};
const double kTable4Lambda2[2][5] = {{0.54536, 0.50215, 0.65947, 0.26618, 0.64299},
                                     {0.86615, 0.46667, 0.45734, 0.67102, 0.34762}};

FloquetAnalysis bladeAnalysis(BranchRule branch) {
  AutoDiffSystem<FlappingBlade> blade;
  FloquetOptions options;
  options.azimuth_steps = 100;  // ψ_j = 2πj/100 contains the table's ψ = 2πm/5 (j = 20m)
  options.branch = branch;
  options.normalization = NormalizationRule::Equation28;
  return analyzeFloquet(blade, options);
}

// Table 4's shape: |U_ij(ψ)| / |U_ij(0)|, which does not depend on the unstated variant of Eq. 28
// behind its absolute scale (ERRATA 8).
void expectTable4Shape(const FloquetAnalysis& analysis, const double table[2][5]) {
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 2; ++col)
      for (int m = 0; m < 5; ++m) {
        const double ours = std::abs(analysis.U[20 * m](row, col)) / std::abs(analysis.U[0](row, col));
        const double paper = table[row][m] / table[row][0];
        EXPECT_NEAR(ours, paper, 2e-5 * paper + 1e-5) << "row " << row << " psi " << kPsi[m];
      }
}

TEST(Table4, EigenvectorShapeOnPrincipalBranch) {
  const FloquetAnalysis analysis = bladeAnalysis(BranchRule::Principal);
  EXPECT_NEAR(std::abs(analysis.modes[0].exponent.imag()), 0.016222, 5e-7);
  expectTable4Shape(analysis, kTable4Lambda1);
}

TEST(Table4, EigenvectorShapeOnDominantBranch) {
  const FloquetAnalysis analysis = bladeAnalysis(BranchRule::Dominant);
  EXPECT_NEAR(std::abs(analysis.modes[0].exponent.imag()), 1.016222, 5e-7);
  expectTable4Shape(analysis, kTable4Lambda2);
}

TEST(Table4, BranchesGiveEigenvectorsProportionalInModulus) {
  // U(λ₂) = U(λ₁)e^{∓iψ}·const: equal moduli up to one constant factor (Table 4 text).
  const FloquetAnalysis one = bladeAnalysis(BranchRule::Principal), two = bladeAnalysis(BranchRule::Dominant);
  const double ratio = std::abs(two.U[0](0, 0)) / std::abs(one.U[0](0, 0));
  for (size_t j = 0; j < one.U.size(); ++j)
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) EXPECT_NEAR(std::abs(two.U[j](r, c)) / std::abs(one.U[j](r, c)), ratio, 1e-9);
}

TEST(Tables5And6, PaperVariantDiffersFromFiniteDifferencesExactDoesNot) {
  // ERRATA 10: the paper's analytic dU holds dη_kk constant and misses finite differences by
  // 2–12%; the exact dη_kk(ψ) agrees with them.
  AutoDiffSystem<FlappingBlade> blade;
  const FloquetAnalysis analysis = bladeAnalysis(BranchRule::Dominant);
  FloquetOptions options;
  options.azimuth_steps = 100;
  options.normalization = NormalizationRule::Equation28;
  const auto all = selectParameters(blade, blade.parameterNames());
  const auto exact = adjointEigenvectorSensitivity(blade, analysis, all);
  const auto paper = adjointEigenvectorSensitivity(blade, analysis, all, EigenvectorDiagonal::PaperConstant);
  FiniteDifferenceOptions fd_options;
  fd_options.scheme = FiniteDifferenceOptions::Scheme::Richardson;
  EigenvectorSensitivity fd;
  finiteDifferenceExponentSensitivity(blade, analysis, all, options, fd_options, &fd);
  for (int i = 0; i < all.size(); ++i) {
    double worst_paper = 0, worst_exact = 0;
    for (int m = 0; m < 5; ++m)
      for (int r = 0; r < 2; ++r) {
        const double reference = std::abs(fd.dU[i][20 * m](r, 0));
        worst_paper = std::max(worst_paper, std::abs(std::abs(paper.dU[i][20 * m](r, 0)) - reference) / reference);
        worst_exact = std::max(worst_exact, std::abs(std::abs(exact.dU[i][20 * m](r, 0)) - reference) / reference);
      }
    EXPECT_GT(worst_paper, 0.02) << all.names[i];
    EXPECT_LT(worst_paper, 0.25) << all.names[i];
    EXPECT_LT(worst_exact, 1e-6) << all.names[i];
  }
}

TEST(Table1, MultibladeTransformOfThePeriodicModelGivesTheConstantMatrices) {
  // β_m = β₀ + β₁c cos ψ_m + β₁s sin ψ_m, equations combined as Σ_m, Σ_m cos ψ_m, Σ_m sin ψ_m:
  // the periodic M, C, K of Eq. A1 must become the printed M*, K* and the C* of ERRATA 1.
  using models::RotorBodyHover;
  using models::RotorBodyHoverMultiblade;
  const RotorBodyHover::Parameters<double> p;
  MatrixX<double> Ms, Cs, Ks;
  RotorBodyHoverMultiblade::structuralMatrices(p, Ms, Cs, Ks);
  for (double psi : {0.0, 0.3, 1.9, 4.4}) {
    MatrixX<double> M, C, K;
    RotorBodyHover::structuralMatrices(psi, p, M, C, K);
    // X = L(ψ) X*,  Ẋ = L X*' + L' X*,  Ẍ = L X*'' + 2L' X*' + L'' X*;  rows combined by R(ψ).
    Matrix L = Matrix::Zero(5, 5), dL = Matrix::Zero(5, 5), ddL = Matrix::Zero(5, 5), R = Matrix::Zero(5, 5);
    for (int m = 0; m < 3; ++m) {
      const double pm = psi + kTwoPi * (m + 1) / 3;
      L.row(m) << 1, std::cos(pm), std::sin(pm), 0, 0;
      dL.row(m) << 0, -std::sin(pm), std::cos(pm), 0, 0;
      ddL.row(m) << 0, -std::cos(pm), -std::sin(pm), 0, 0;
      R.col(m) << 1, std::cos(pm), std::sin(pm), 0, 0;
    }
    L(3, 3) = L(4, 4) = R(3, 3) = R(4, 4) = 1;
    const Matrix M_star = R * M * L;
    const Matrix C_star = R * (2 * M * dL + C * L);
    const Matrix K_star = R * (M * ddL + C * dL + K * L);
    EXPECT_LE((M_star - Ms).cwiseAbs().maxCoeff(), 1e-12) << "psi " << psi;
    EXPECT_LE((C_star - Cs).cwiseAbs().maxCoeff(), 1e-12) << "psi " << psi;
    EXPECT_LE((K_star - Ks).cwiseAbs().maxCoeff(), 1e-12) << "psi " << psi;
  }
}

}  // namespace
}  // namespace rotorsens

// results/forward_flight.md compares Table 3's frequencies with ours modulo whole harmonics: the
// locked flap root at μ = 0.55 (reported at 3 per rev, dominant branch) was counted as 138.7 % off
// the paper's 1.257 instead of 20.4 % (1 per rev).
TEST(Table3, FrequenciesAreComparedOnTheNearestBranch) {
  EXPECT_NEAR(rotorsens::paper::frequencyDifference(3.0, 1.257), 1.257 / 1.257 - 1.0 / 1.257, 1e-15);
  EXPECT_NEAR(rotorsens::paper::frequencyDifference(2.803, 0.738), 0.803 / 0.738 - 1, 1e-12);
  EXPECT_NEAR(rotorsens::paper::frequencyDifference(1.2348, 1.077), 1.2348 / 1.077 - 1, 1e-15);
  EXPECT_NEAR(rotorsens::paper::frequencyDifference(-0.2, 0.6798), 0.8 / 0.6798 - 1, 1e-12);
}
