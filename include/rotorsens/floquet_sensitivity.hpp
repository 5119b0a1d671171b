#pragma once
/// \file floquet_sensitivity.hpp
/// The paper's formulation ("adjoint"): eigenvalue derivatives from the periodic eigenvectors u_k
/// and their biorthogonal v_k (Eq. 24), and eigenvector derivatives dU/dp = U dη/dp (Eqs. 21,
/// 26–31) with the exact, time-varying dη_kk (ERRATA item 10). One Floquet analysis serves any
/// number of parameters: the extra cost is one evaluation of ∂A/∂p per quadrature node.

#include <vector>

#include "rotorsens/panel_map.hpp"
#include "rotorsens/sensitivity.hpp"

namespace rotorsens {

/// Two successive trapezoid levels of Eq. 24 that agree to this (relative to each parameter's
/// own size: its largest derivative over the modes, or the integrand's mean magnitude where the
/// integral cancels; repeated-root blocks included) end the refinement: the integral is then
/// resolved far below the transition matrix's own accuracy.
constexpr double kAdjointQuadratureTolerance = 1e-13;

/// Where the trapezoid levels do not agree by all N nodes (at most kAdjointTrapezoidMaxNodes of
/// them: a smooth integrand converges long before; an N whose coarsest level has more goes to
/// the panels directly), Eq. 24 is integrated on adaptive Gauss–Kronrod panels (7-point Gauss,
/// 15-point Kronrod), started from kAdjointInitialPanels equal ones, bisecting the worst until
/// (1/T) Σ |Kronrod − Gauss|, relative to each parameter's size, is below
/// kAdjointAdaptiveTolerance (the Kronrod sums are far more accurate than that), kAdjointMaxPanels
/// are in use, or panels too narrow to bisect hold more than the tolerance (then
/// quadrature_error reports what was reached).
constexpr int kAdjointTrapezoidMaxNodes = 128;
constexpr int kAdjointPanelGaussNodes = 7;  ///< the 7-point Gauss rule and its 15-point Kronrod extension
constexpr int kAdjointInitialPanels = 16;
/// The equal grid the panels start from where the system reports integrand features
/// (PeriodicSystem::integrandFeatures): broken at every feature's centre, the panels beside it
/// sinh-mapped (panel_map.hpp). The same error control then decides.
constexpr int kAdjointInitialPanelsWithFeatures = 16;
constexpr double kAdjointAdaptiveTolerance = 1e-8;
constexpr int kAdjointMaxPanels = 2048;
/// The eigenvector derivatives' panels (docs/models.md N-6) stop at this instead: they need the
/// integral up to each sample inside a panel, which is only as accurate as the panel's
/// interpolant, about the Gauss rule's error, not the Kronrod sum's. At 1e-8 the forward blade
/// (flap-pitch-lag, μ = 0.3) kept errors of 7e-7 in du/dp; at 1e-10, 4e-9.
constexpr double kAdjointEigenvectorTolerance = 1e-10;

/// The panels the adaptive quadratures of Eq. 24 and of the eigenvector derivatives start from
/// on `system`: kAdjointInitialPanels equal ones, or with the system's integrand features a grid
/// of kAdjointInitialPanelsWithFeatures broken at each feature's centre, the panels beside it
/// sinh-mapped (startingPanels, panel_map.hpp).
std::vector<PanelMap> adjointStartingPanels(const PeriodicSystem& system);

/// dλ_k/dp = (1/T) ∫₀ᵀ v_kᵀ (∂A/∂p) u_k dψ (Eq. 24) by the periodic trapezoid rule on nested
/// subsets of the analysis azimuths (16, 32, … up to N nodes, stopping when two levels agree
/// to kAdjointQuadratureTolerance), else on adaptive panels with Φ between the samples from
/// CVODES's step polynomials (docs/models.md N-5); a system that is not azimuthally smooth goes
/// to the panels directly. `analysis` must have modal matrices.
ExponentSensitivity adjointExponentSensitivity(const PeriodicSystem& system,
                                               const FloquetAnalysis& analysis,
                                               const ParameterSelection& parameters);

/// How the diagonal dη_kk is treated.
enum class EigenvectorDiagonal {
  Exact,      ///< dη_kk(ψ) = c + ∫₀^ψ (v_kᵀA′u_k − λ′_k) (ERRATA 10), c from Eq. 29
  PaperConstant,  ///< the paper's Tables 5/6 variant: dη_kk constant (drops the ψ-varying part)
};

/// dU/dp at the analysis azimuths (Eq. 31). Eq. 27a is solved on the DFT of the forcing at the N
/// samples (Eq. 27b) for an azimuthally smooth system whose forcing the samples resolve (its
/// harmonics with |q| ≥ N/4 below kAdjointEigenvectorTolerance of its largest), else by variation
/// of constants over the sample intervals with the forcing integrated on adaptive Gauss–Kronrod
/// panels to kAdjointEigenvectorTolerance (docs/models.md N-6). Pairs with λ_k − λ_j ∈ i(2π/T)ℤ (frequency
/// lock or repeated roots) make Eq. 27a singular: those modes are marked unavailable with the
/// reason. The mean of v_kᵀA′u_k is λ′_k (Eq. 24), so dη_kk needs no separate eigenvalue derivative.
EigenvectorSensitivity adjointEigenvectorSensitivity(
    const PeriodicSystem& system, const FloquetAnalysis& analysis,
    const ParameterSelection& parameters,
    EigenvectorDiagonal diagonal = EigenvectorDiagonal::Exact);

}  // namespace rotorsens
