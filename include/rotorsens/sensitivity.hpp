#pragma once
/// \file sensitivity.hpp
/// What every sensitivity method returns, so the three methods (adjoint, chain_rule,
/// finite_difference) sit behind one interface and can be compared entry by entry.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "rotorsens/floquet.hpp"

namespace rotorsens {

enum class SensitivityMethod { Adjoint, ChainRule, FiniteDifference };

/// "adjoint", "chain_rule", "finite_difference" (the names used in specs and results).
const char* methodName(SensitivityMethod method);
/// Inverse of methodName; returns false for an unknown name.
bool parseMethod(const std::string& name, SensitivityMethod* method);

/// dλ_k/dp_i for every mode k (in FloquetAnalysis order) and selected parameter i.
struct ExponentSensitivity {
  SensitivityMethod method = SensitivityMethod::Adjoint;
  std::vector<std::string> parameters;
  ComplexMatrix d_exponent;         ///< (modes × parameters)
  double wall_seconds = 0;          ///< this method's own cost (excluding the base analysis)
  /// Right-hand-side / model evaluations it used. Adjoint: one AD evaluation of A and ∂A/∂p per
  /// quadrature node, plus, with panels, the CVODES right-hand sides (A alone) of the repeated
  /// integration that keeps Φ between the samples.
  long rhs_evaluations = 0;
  /// adjoint: the estimated error of Eq. 24's quadrature relative to each parameter's size (its
  /// largest derivative or the integrand's mean magnitude), the largest over the parameters:
  /// |Q_M − Q_{M/2}| of the trapezoid levels, or (1/T)Σ|Kronrod − Gauss| over the adaptive
  /// panels (the Gauss rule's error: the Kronrod sums kept are far more accurate).
  double quadrature_error = 0;
  /// finite differences, Richardson scheme: the truncation error of the central difference at
  /// h/2, |D(h/2) − D(h)|/3, relative to each parameter's largest derivative (at least one that
  /// moves the largest |λ| by 0.1% over max(|p|, its scale)), the largest over the parameters (the
  /// extrapolated value's own error is of higher order). NaN where not estimated
  /// (the one-step central and forward schemes, and the analytic methods).
  double truncation_error = NAN;
  int quadrature_nodes = 0;         ///< adjoint: nodes of Eq. 24's quadrature (trapezoid, plus panels')
  int quadrature_panels = 0;        ///< adjoint: adaptive Gauss–Kronrod panels (0: the trapezoid rule sufficed)
  std::vector<std::string> notes;   ///< caveats (repeated roots, …)
  std::vector<int> undefined_modes; ///< modes of a defective root: dλ/dp does not exist, NaN by design
};

/// dU(ψ_j)/dp_i (Eq. 31) at the analysis azimuths, with per-mode availability.
struct EigenvectorSensitivity {
  SensitivityMethod method = SensitivityMethod::Adjoint;
  std::vector<std::string> parameters;
  /// dU[i][j]: n×n derivative of U(ψ_j) with respect to parameter i; column k = du_k/dp_i.
  std::vector<std::vector<ComplexMatrix>> dU;
  std::vector<bool> available;          ///< per mode
  std::vector<std::string> unavailable_reason;  ///< per mode ("" when available)
  double wall_seconds = 0;
  /// adjoint: N evaluations of A and ∂A/∂p at the samples (the DFT of Eq. 27b), and, where the
  /// panels are used, their nodes plus the repeated integration's right-hand sides.
  long rhs_evaluations = 0;
  /// adjoint, an estimate for the forcing, not a bound on du/dp (which divides it by the modes'
  /// spacing, 1/|1 − e^{−(λ_k−λ_r)T}|: up to about 100× on the forward-flight blade). On the DFT:
  /// its largest harmonic with |q| ≥ N/4 relative to its largest, the largest over the parameters
  /// (above kAdjointEigenvectorTolerance the samples do not resolve it and the panels take over).
  /// On panels (a system that is not azimuthally smooth, or an unresolved DFT; docs/models.md
  /// N-6): the estimated error of the sample-interval integrals, (1/T)Σ|Kronrod − Gauss| relative
  /// to each parameter's mean forcing magnitude. Nodes and panels: 0 on the DFT.
  double quadrature_error = 0;
  int quadrature_nodes = 0;
  int quadrature_panels = 0;
};

/// Groups of modes whose multipliers are (numerically) repeated — exponents equal modulo
/// i·2π/T — from analysis.locked_pairs. Each group has two or more modes.
std::vector<std::vector<int>> repeatedMultiplierClusters(const FloquetAnalysis& analysis);

/// Degenerate perturbation theory for a repeated multiplier: the roots of a cluster split along
/// the eigenvalues of the perturbation restricted to it, `block` (cluster × cluster, in the
/// basis of the analysis). Writes them into column `parameter` of `d_exponent`, each to the mode
/// its split root continues: the one with the largest component in the block's eigenvector
/// (one-to-one, largest first); NaN (written null) for the whole cluster when the block's
/// eigenvalues cannot be computed.
void applyDegenerateBlock(const std::vector<int>& cluster, const ComplexMatrix& block,
                          ComplexMatrix& d_exponent, int parameter);

/// Which split root continues each member of a repeated-multiplier cluster: `share(i, j)` is
/// member i's component in split root j's eigenvector relative to the whole cluster's, `split(j)`
/// root j's motion (its derivative, or its offset from the base root). Returns j for each i,
/// largest share first, one-to-one; shares equal to 1% (a symmetric rotor's single-blade basis,
/// 1/√m of every split root) go in the order of the split values, |Im| descending, then +Im
/// first, then Re descending, the i-th member taking the i-th. applyDegenerateBlock and finite
/// differences both assign by it, so the three methods put a split root on the same mode.
/// `tie`: split values closer than this relative to the largest are equal in that order (their
/// accuracy: 1e-6 for block eigenvalues and central differences; a forward difference carries
/// the root's curvature h·λ''/2, and is compared to 1e-3).
std::vector<int> assignSplitRoots(const Matrix& share, const ComplexVector& split, double tie = 1e-6);

/// The note both analytic methods attach for each cluster.
std::string degenerateClusterNote(const std::vector<int>& cluster);

/// The groups of modes whose eigenvectors coincide to the integration's accuracy (a defective
/// repeated root: a critically damped pair, or one at the edge of a frequency lock, whether or not
/// the integration's error split it by more than lock_tolerance): there λ(p) has a square-root
/// branch point and dλ/dp does not exist, unless the coupling of its Jordan chains' tops to their
/// starts vanishes; the roots then move linearly, and finite differences, or the adjoint and the
/// chain rule where the chains' starts persist, give the rates (defective_root.hpp, docs/models.md D-1 to D-10).
std::vector<std::vector<int>> defectiveClusters(const FloquetAnalysis& analysis);

/// Every method: the derivatives of the modes of a defective cluster become NaN (written null),
/// with a note saying why, and the modes are listed in `undefined_modes` (each method then writes
/// back the ones that exist: finiteDifferenceExponentSensitivity, resolveDefectiveRoots).
void markDefectiveRoots(const FloquetAnalysis& analysis, ExponentSensitivity& sensitivity);

/// The modes whose eigenvector range exceeds kPeriodicConditionLimit (docs/models.md N-8),
/// defective clusters excepted (markDefectiveRoots handles those).
std::vector<int> illConditionedModes(const FloquetAnalysis& analysis);

/// The analytic methods (adjoint, chain rule) build every mode's derivative from modal matrices or
/// segment eigenvectors that a mode with a periodic condition number above kPeriodicConditionLimit
/// spoils (docs/models.md N-8): they throw IllConditionedModesError naming the mode and the number.
struct IllConditionedModesError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
void requireWellConditionedModes(const FloquetAnalysis& analysis, const char* method);

/// The adjoint's left vectors V = U⁻ᵀ carry the round-off of every mode's U: a mode whose
/// eigenvector range R is above kEigenvectorRangeNote (not refused) costs every mode's adjoint
/// derivative up to about 5e-12·R of its parameter's largest derivative. Adds a note naming the mode,
/// R and that accuracy (docs/models.md N-8); the chain rule, from Φ(T)'s eigenvectors, does not
/// lose it.
void noteEigenvectorRangeAccuracy(const FloquetAnalysis& analysis, std::vector<std::string>& notes);

/// Eigenvector derivatives (every method) of the modes whose periodic eigenvector is not unique:
/// a frequency-locked or repeated pair (one multiplier, a plane of eigenvectors: Eq. 27a has no
/// unique periodic solution, and a finite difference of the eigenvectors the solver happens to pick
/// on either side is of order 1/h) and a defective root (its eigenvectors coalesce). They become
/// unavailable with the reason, their columns of dU NaN.
/// A time-invariant system's pair congruent modulo i (distinctSystemEigenvalues) is no such pair
/// for the adjoint: its eigenvectors are A's, unique, and Eq. 27a's forcing between them has
/// nothing at the resonant harmonic (docs/models.md N-9). Finite differences still cannot
/// difference them (eigenvectors of a multiplier the step splits by O(h)).
void markUnavailableEigenvectors(const FloquetAnalysis& analysis, EigenvectorSensitivity& eigenvectors);

/// Whether modes a and b of a time-invariant system are eigenvectors of distinct eigenvalues of A
/// (FloquetMode::system_eigenvalue) although their exponents are congruent modulo i·2π/T.
bool distinctSystemEigenvalues(const FloquetAnalysis& analysis, int a, int b);

/// Finite differences: the derivatives of such a mode (its exponent itself is that inaccurate)
/// become NaN with a note, and the mode is listed in `undefined_modes`; the others are kept.
void markIllConditionedModes(const FloquetAnalysis& analysis, ExponentSensitivity& sensitivity);

}  // namespace rotorsens
