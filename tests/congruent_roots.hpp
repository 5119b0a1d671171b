#pragma once
// For tests only: time-invariant systems with two eigenvalues of A congruent modulo i (distinct
// eigenvalues whose multipliers e^{λT} are one), and the reference built from A alone: its
// eigen-decomposition and each eigenvalue's derivative w_jᵀ(∂A/∂p)s_j/(w_jᵀs_j), with ∂A/∂p a
// central difference of A (independent of the Floquet analysis and of the AD derivatives).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "rotorsens/models/constant_oscillators.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"

namespace rotorsens::testing {

// The hover rotor-body (either form) where the multiblade form's cyclic pair is −0.1976 ± 1.5i
// exactly (ν_β by bisection on A's eigenvalues; near the ν_β = 1.878 of the finite-difference
// tests, whose pair is 1.50006): in the multiblade form one multiplier −0.289 of λ and λ̄.
inline void setCongruentHoverCase(PeriodicSystem& system) {
  system.setParameter("lock_number", 4.789348296088829);
  system.setParameter("nu_beta", 1.8779197375019572);
  system.setParameter("roll_inertia", 29.084058715884378);
  system.setParameter("pitch_inertia", 1.8269596737223663);
}

// Two undamped oscillators at 0.7 and 1.6598/rev coupled by κ = 0.3: normal modes at 0.6715 and
// 1.6715/rev (ω₂ by bisection), one apart: e^{iΩ₁T} = e^{iΩ₂T}, and the normal modes mix both
// oscillators, so a mixture of them is no normal mode.
inline std::unique_ptr<PeriodicSystem> congruentOscillators() {
  auto system = std::make_unique<AutoDiffSystem<models::ConstantOscillators>>();
  system->setParameter("damping_1", 0.0);
  system->setParameter("damping_2", 0.0);
  system->setParameter("coupling", 0.3);
  system->setParameter("frequency_1", 0.7);
  system->setParameter("frequency_2", 1.6597924762051881);
  return system;
}

inline std::vector<std::unique_ptr<PeriodicSystem>> congruentTimeInvariantSystems() {
  std::vector<std::unique_ptr<PeriodicSystem>> systems;
  systems.push_back(std::make_unique<AutoDiffSystem<models::RotorBodyHoverMultiblade>>());
  setCongruentHoverCase(*systems.back());
  systems.push_back(congruentOscillators());
  return systems;
}

struct SystemEigenReference {
  Matrix A;
  ComplexVector values;        // λ_j
  ComplexMatrix vectors;       // s_j
  ComplexMatrix derivatives;   // dλ_j/dp_i (j × i); meaningful for eigenvalues A does not repeat
};

inline Matrix systemMatrixOf(const PeriodicSystem& system) {
  Matrix A(system.dimension(), system.dimension());
  system.systemMatrix(0.0, A);
  return A;
}

inline SystemEigenReference systemEigenReference(const PeriodicSystem& system, const std::vector<std::string>& parameters) {
  SystemEigenReference reference;
  reference.A = systemMatrixOf(system);
  const Eigen::EigenSolver<Matrix> eigen(reference.A);
  reference.values = eigen.eigenvalues();
  reference.vectors = eigen.eigenvectors();
  const ComplexMatrix W = reference.vectors.inverse();
  reference.derivatives.resize(reference.values.size(), parameters.size());
  for (size_t i = 0; i < parameters.size(); ++i) {
    const double p = system.parameter(parameters[i]), h = 1e-6 * std::max(1.0, std::abs(p));
    auto copy = system.clone();
    copy->setParameter(parameters[i], p + h);
    const Matrix plus = systemMatrixOf(*copy);
    copy->setParameter(parameters[i], p - h);
    const ComplexMatrix dA = ((plus - systemMatrixOf(*copy)) / (2 * h)).cast<Complex>();
    for (Eigen::Index j = 0; j < reference.values.size(); ++j)
      reference.derivatives(j, i) = (W.row(j) * dA * reference.vectors.col(j))(0) / (W.row(j) * reference.vectors.col(j))(0);
  }
  return reference;
}

// The eigenvalue j of A that s is an eigenvector of: least ‖(A − λ_j)s‖/‖s‖, written to *residual.
inline int eigenvalueOf(const SystemEigenReference& reference, const ComplexVector& s, double* residual) {
  int best = 0;
  *residual = INFINITY;
  for (Eigen::Index j = 0; j < reference.values.size(); ++j) {
    const double r = (reference.A.cast<Complex>() * s - reference.values(j) * s).norm() / s.norm();
    if (r < *residual) *residual = r, best = static_cast<int>(j);
  }
  return best;
}

// Whether A has another eigenvalue equal to λ_j (then its derivative is not w_jᵀA′s_j alone).
inline bool repeatedInA(const SystemEigenReference& reference, int j) {
  for (Eigen::Index i = 0; i < reference.values.size(); ++i)
    if (i != j && std::abs(reference.values(i) - reference.values(j)) < 1e-6) return true;
  return false;
}

// Whether two distinct eigenvalues of A have one multiplier e^{λT} (to 1e-12): the case's premise.
inline bool hasCongruentEigenvalues(const SystemEigenReference& reference, double period) {
  for (Eigen::Index a = 0; a < reference.values.size(); ++a)
    for (Eigen::Index b = a + 1; b < reference.values.size(); ++b) {
      const Complex x = std::exp(reference.values(a) * period), y = std::exp(reference.values(b) * period);
      if (std::abs(reference.values(a) - reference.values(b)) > 0.5 && std::abs(x - y) <= 1e-12 * std::abs(x)) return true;
    }
  return false;
}

}  // namespace rotorsens::testing
