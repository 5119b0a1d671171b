#pragma once
/// \file flapping_blade.hpp
/// Isolated flapping blade in forward flight (paper Tables 4–6; ERRATA item 6):
///   β̈ + γ(1/8 + μ sinψ/6) β̇ + [1 + k_β + γ(μ cosψ/6 + μ² sin2ψ/8)] β = 0
/// (uniform blade, no root cutout, no reverse flow), state (β, β̇) (ERRATA 7).

#include <cmath>
#include <string>
#include <vector>

#include "rotorsens/autodiff_system.hpp"

namespace rotorsens::models {

struct FlappingBlade {
  template <class S>
  struct Parameters {
    S lock_number = S(6.0);    ///< γ
    S k_beta = S(0.21);        ///< k_β/(Ω² I_β), so ν_β² = 1 + k_β
    S advance_ratio = S(0.3);  ///< μ
  };

  template <class P, class F>
  static void visit(P& p, F&& f) {
    f("lock_number", p.lock_number);
    f("k_beta", p.k_beta);
    f("advance_ratio", p.advance_ratio);
  }

  static constexpr int kDimension = 2;
  static constexpr bool kTimeInvariant = false;

  static std::vector<std::string> stateNames() { return {"beta", "beta_dot"}; }

  template <class S>
  static void systemMatrix(const S& psi, const Parameters<S>& p, MatrixX<S>& A) {
    using std::cos;
    using std::sin;
    const S mu = p.advance_ratio;
    const S damping = p.lock_number * (S(1.0 / 8.0) + mu * sin(psi) / S(6.0));
    const S stiffness = S(1.0) + p.k_beta +
                        p.lock_number * (mu * cos(psi) / S(6.0) + mu * mu * sin(S(2.0) * psi) / S(8.0));
    A.resize(2, 2);
    A(0, 0) = S(0.0);
    A(0, 1) = S(1.0);
    A(1, 0) = -stiffness;
    A(1, 1) = -damping;
  }

  static std::string modeLabel(const Vector&) { return "flap"; }
  static std::vector<std::string> modeLabelNames() { return {"flap"}; }
};

}  // namespace rotorsens::models
