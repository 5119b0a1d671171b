#pragma once
/// \file rotor_body_hover.hpp
/// Coupled rotor-body in hover (paper Eq. 32 / Appendix Eq. A1): three flapping blades in
/// individual blade coordinates plus body roll α_x and pitch α_y. Periodic in ψ with period 2π
/// (really 2π/3); its multiblade equivalent is RotorBodyHoverMultiblade.
///
/// Corrections from ERRATA.md: the damping matrix C(ψ) is derived (item 1), a = −ω_β²/I_p (item 2),
/// and M(m, α_y) = −C_m (item 3). The body row of K for α_y multiplies cos ψ_m, which the printed
/// "bS_m" cannot be if K*(5,2) = 3b/2 (a typo of the same extraction); see docs/models.md.

#include <cmath>
#include <string>
#include <vector>

#include "rotorsens/autodiff_system.hpp"

namespace rotorsens::models {

struct RotorBodyHover {
  /// All nondimensional: Ω = 1, inertias divided by the blade flap inertia I_β.
  template <class S>
  struct Parameters {
    S lock_number = S(5.0);    ///< γ = ρacR⁴/I_β
    S nu_beta = S(1.1);        ///< rotating flap frequency ν_β (per rev), ν_β² = 1 + ω_β²
    S roll_inertia = S(3.0);   ///< I_p: body roll inertia / I_β
    S pitch_inertia = S(4.0);  ///< I_q: body pitch inertia / I_β
  };

  template <class P, class F>
  static void visit(P& p, F&& f) {
    f("lock_number", p.lock_number);
    f("nu_beta", p.nu_beta);
    f("roll_inertia", p.roll_inertia);
    f("pitch_inertia", p.pitch_inertia);
  }

  static constexpr int kBlades = 3;
  static constexpr int kDofs = kBlades + 2;
  static constexpr int kDimension = 2 * kDofs;
  static constexpr bool kTimeInvariant = false;

  static std::vector<std::string> stateNames() {
    return {"beta_1", "beta_2", "beta_3", "alpha_x", "alpha_y",
            "beta_1_dot", "beta_2_dot", "beta_3_dot", "alpha_x_dot", "alpha_y_dot"};
  }

  /// M(ψ), C(ψ), K(ψ) of Eq. A1 for X = (β⁽¹⁾, β⁽²⁾, β⁽³⁾, α_x, α_y), ψ_m = ψ + 2πm/3.
  template <class S>
  static void structuralMatrices(const S& psi, const Parameters<S>& p, MatrixX<S>& M,
                                 MatrixX<S>& C, MatrixX<S>& K) {
    using std::cos;
    using std::sin;
    M = MatrixX<S>::Identity(kDofs, kDofs);
    C = MatrixX<S>::Zero(kDofs, kDofs);
    K = MatrixX<S>::Zero(kDofs, kDofs);
    const S gamma = p.lock_number;
    const S nu2 = p.nu_beta * p.nu_beta;
    const S omega2 = nu2 - S(1.0);              // nonrotating ω_β² = ν_β² − 1
    const S a = -omega2 / p.roll_inertia;       // ERRATA 2: over I_p
    const S b = omega2 / p.pitch_inertia;
    for (int m = 0; m < kBlades; ++m) {
      const S psi_m = psi + S(kTwoPi * (m + 1) / kBlades);
      const S s = sin(psi_m);
      const S c = cos(psi_m);
      M(m, 3) = s;
      M(m, 4) = -c;                             // ERRATA 3
      C(m, m) = gamma / S(8.0);                 // ERRATA 1: quasi-steady flap damping
      C(m, 3) = S(2.0) * c + gamma * s / S(8.0);
      C(m, 4) = S(2.0) * s - gamma * c / S(8.0);
      K(m, m) = nu2;
      K(3, m) = a * s;
      K(4, m) = b * c;
    }
  }

  template <class S>
  static void systemMatrix(const S& psi, const Parameters<S>& p, MatrixX<S>& A) {
    MatrixX<S> M, C, K;
    structuralMatrices(psi, p, M, C, K);
    secondOrderToFirstOrder(M, C, K, A);
  }

  /// Multiblade coordinates y = (β₀, β₁c, β₁s, α_x, α_y and their rates) of the rotating state x,
  /// β_m = β₀ + β₁c cos ψ_m + β₁s sin ψ_m (the inverse Coleman transform, rates by d/dψ). A hover
  /// mode is constant there up to e^(ikψ), so its participation, and label, are those of
  /// RotorBodyHoverMultiblade: in blade coordinates every blade carries a body mode's whirl, and
  /// summing three blades made the body modes "rotor flap" (docs/models.md).
  static void participationCoordinates(double psi, Matrix& L);

  static std::string modeLabel(const Vector& participation);
  static std::vector<std::string> modeLabelNames();
};

/// The constant-coefficient multiblade form (paper Eq. 33 / A2) with
/// X* = (β₀, β₁c, β₁s, α_x, α_y) and the damping C* of ERRATA item 1.
struct RotorBodyHoverMultiblade {
  template <class S>
  using Parameters = RotorBodyHover::Parameters<S>;

  template <class P, class F>
  static void visit(P& p, F&& f) {
    RotorBodyHover::visit(p, f);
  }

  static constexpr int kDofs = 5;
  static constexpr int kDimension = 10;
  static constexpr bool kTimeInvariant = true;

  static std::vector<std::string> stateNames() {
    return {"beta_0", "beta_1c", "beta_1s", "alpha_x", "alpha_y",
            "beta_0_dot", "beta_1c_dot", "beta_1s_dot", "alpha_x_dot", "alpha_y_dot"};
  }

  template <class S>
  static void structuralMatrices(const Parameters<S>& p, MatrixX<S>& M, MatrixX<S>& C,
                                 MatrixX<S>& K) {
    const S gamma = p.lock_number;
    const S nu2 = p.nu_beta * p.nu_beta;
    const S omega2 = nu2 - S(1.0);
    const S a = -omega2 / p.roll_inertia;
    const S b = omega2 / p.pitch_inertia;
    M = MatrixX<S>::Identity(kDofs, kDofs);
    M(0, 0) = S(3.0);
    M(1, 1) = S(1.5);
    M(2, 2) = S(1.5);
    M(1, 4) = S(-1.5);
    M(2, 3) = S(1.5);
    C = MatrixX<S>::Zero(kDofs, kDofs);
    C(0, 0) = S(3.0) * gamma / S(8.0);
    C(1, 1) = S(3.0) * gamma / S(16.0);
    C(1, 2) = S(3.0);
    C(1, 3) = S(3.0);
    C(1, 4) = S(-3.0) * gamma / S(16.0);
    C(2, 1) = S(-3.0);
    C(2, 2) = S(3.0) * gamma / S(16.0);
    C(2, 3) = S(3.0) * gamma / S(16.0);
    C(2, 4) = S(3.0);
    K = MatrixX<S>::Zero(kDofs, kDofs);
    K(0, 0) = S(3.0) * nu2;
    K(1, 1) = S(1.5) * omega2;
    K(1, 2) = S(3.0) * gamma / S(16.0);
    K(2, 1) = S(-3.0) * gamma / S(16.0);
    K(2, 2) = S(1.5) * omega2;
    K(3, 2) = S(1.5) * a;
    K(4, 1) = S(1.5) * b;
  }

  template <class S>
  static void systemMatrix(const S&, const Parameters<S>& p, MatrixX<S>& A) {
    MatrixX<S> M, C, K;
    structuralMatrices(p, M, C, K);
    secondOrderToFirstOrder(M, C, K, A);
  }

  static std::string modeLabel(const Vector& participation);
  static std::vector<std::string> modeLabelNames();
};

}  // namespace rotorsens::models
