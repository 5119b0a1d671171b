#pragma once
/// \file transition_matrix.hpp
/// The state transition matrix Φ(ψ, 0) of dΦ/dψ = A(ψ) Φ, Φ(0) = I (paper Eq. 2), integrated with
/// SUNDIALS CVODES and sampled at N equally spaced azimuths; optionally with CVODES forward
/// sensitivities dΦ/dp (the augmented system of Lim & Chopra).

#include <vector>

#include "rotorsens/periodic_system.hpp"
#include "rotorsens/transition_interpolant.hpp"

namespace rotorsens {

/// Integrator settings (SUNDIALS CVODES).
struct IntegratorOptions {
  enum class Method { Adams, Bdf };
  Method method = Method::Adams;       ///< Adams–Moulton with fixed-point iteration (non-stiff)
  double relative_tolerance = 1e-12;
  double absolute_tolerance = 1e-14;
  long max_steps = 200000;             ///< per output interval
  int max_order = 0;                   ///< 0: CVODES default (12 Adams, 5 BDF)
};

/// Φ at ψ_j = jT/N, j = 0..N (N+1 samples, Φ_0 = I, Φ_N = Φ(T) the Floquet transition matrix).
///
/// A segmented integration (m > 1 segments [σ_s, σ_s+1], σ_s = sT/m) restarts from Φ = I at every
/// σ_s: Φ(T) = G_m−1 ⋯ G_0 is then never formed, so a mode damped far more than the others is not
/// lost below the integrator's tolerance relative to them (docs/models.md N-7).
struct TransitionMatrixHistory {
  std::vector<double> azimuths;      ///< ψ_j (dim N+1)
  std::vector<Matrix> phi;           ///< Φ(ψ_j, σ_s) of the sample's segment s (N+1 matrices n×n; m = 1: Φ(ψ_j))
  std::vector<int> sample_segment;   ///< s of each sample: σ_s ≤ ψ_j < σ_s+1 (ψ_N = T in the last)
  std::vector<double> segment_starts;        ///< σ_0..σ_m (σ_m = T)
  std::vector<Matrix> segment_transitions;   ///< G_s = Φ(σ_s+1, σ_s) (m = 1: Φ(T))
  std::vector<std::vector<Matrix>> segment_dphi_dp;  ///< [s][i]: dG_s/dp_i (with a selection)
  std::vector<Matrix> dphi_dp_end;   ///< m = 1: dΦ(T)/dp_i, i over the selection (else empty)
  long rhs_evaluations = 0;          ///< CVODES right-hand-side calls for Φ
  long sensitivity_rhs_evaluations = 0;  ///< CVODES sensitivity right-hand-side calls
  long steps = 0;
};

/// Integrates Φ over one period with output at `intervals` (N ≥ 1) equal steps.
/// With a non-empty `sensitivities` selection, also integrates dΦ/dp with CVODES forward
/// sensitivity analysis (simultaneous corrector, error control on the sensitivities).
/// With `interpolant`, also records CVODES's polynomial of every step into it (Φ anywhere in
/// the period; the samples are that polynomial's values). With `segments` m > 1, every segment
/// is integrated from Φ = I (see TransitionMatrixHistory). Throws IntegrationError (with CVODES'
/// flag name) when the integrator fails.
TransitionMatrixHistory integrateTransitionMatrix(const PeriodicSystem& system,
                                                  const IntegratorOptions& options, int intervals,
                                                  const ParameterSelection* sensitivities = nullptr,
                                                  TransitionInterpolant* interpolant = nullptr,
                                                  int segments = 1);

}  // namespace rotorsens
