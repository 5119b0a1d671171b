#pragma once
/// \file constant_oscillators.hpp
/// Two uncoupled damped oscillators, constant coefficients: the closed-form case
/// (λ = −ζω ± iω√(1−ζ²), multipliers e^{λT}). With ω₁√(1−ζ₁²) − ω₂√(1−ζ₂²) an integer and equal
/// damping it is frequency-locked, so it also exercises the lock detection.

#include <string>
#include <vector>

#include "rotorsens/autodiff_system.hpp"

namespace rotorsens::models {

struct ConstantOscillators {
  template <class S>
  struct Parameters {
    S frequency_1 = S(0.7);   ///< ω₁ (per rev)
    S damping_1 = S(0.05);    ///< ζ₁
    S frequency_2 = S(1.9);   ///< ω₂
    S damping_2 = S(0.1);     ///< ζ₂
    S coupling = S(0.0);      ///< stiffness coupling between the two (symmetric)
  };

  template <class P, class F>
  static void visit(P& p, F&& f) {
    f("frequency_1", p.frequency_1);
    f("damping_1", p.damping_1);
    f("frequency_2", p.frequency_2);
    f("damping_2", p.damping_2);
    f("coupling", p.coupling);
  }

  static constexpr int kDimension = 4;
  static constexpr bool kTimeInvariant = true;
  static std::vector<std::string> stateNames() { return {"x_1", "x_2", "x_1_dot", "x_2_dot"}; }

  template <class S>
  static void systemMatrix(const S&, const Parameters<S>& p, MatrixX<S>& A) {
    MatrixX<S> M = MatrixX<S>::Identity(2, 2), C = MatrixX<S>::Zero(2, 2), K(2, 2);
    C(0, 0) = S(2.0) * p.damping_1 * p.frequency_1;
    C(1, 1) = S(2.0) * p.damping_2 * p.frequency_2;
    K(0, 0) = p.frequency_1 * p.frequency_1;
    K(1, 1) = p.frequency_2 * p.frequency_2;
    K(0, 1) = p.coupling;
    K(1, 0) = p.coupling;
    secondOrderToFirstOrder(M, C, K, A);
  }

  static std::string modeLabel(const Vector& participation) {
    return participation(0) + participation(2) >= participation(1) + participation(3)
               ? "oscillator 1"
               : "oscillator 2";
  }
  static std::vector<std::string> modeLabelNames() { return {"oscillator 1", "oscillator 2"}; }
};

}  // namespace rotorsens::models
