#pragma once
/// \file defective_root.hpp
/// Exponent derivatives at a defective repeated multiplier (a Jordan block of Φ(T)), for the
/// analytic methods (docs/models.md, "Defective repeated roots", Eqs. D-1 to D-10). A Jordan
/// chain perturbed by ε splits like √ε unless the coupling of its top's left vector to its start
/// vanishes (Eq. D-4); even then first-order data fix the linear rate only when the chain's
/// starts stay eigenvectors of the perturbed system to second order (Eq. D-6). This header finds
/// such clusters, per parameter, and writes their derivatives: the starts' roots stay (0), the
/// others move at the eigenvalues of the tops' block (Eq. D-7); elsewhere the derivatives stay
/// null (markDefectiveRoots) with a note saying which of the two reasons holds.

#include <functional>
#include <string>
#include <vector>

#include "rotorsens/sensitivity.hpp"

namespace rotorsens {

/// The invariant subspace of Φ(T) for one defective cluster in a Jordan-adapted basis [X T]:
/// X spans ker(Φ(T) − Λ₀) (the chains' starts, the eigenvectors), T completes it to
/// ker(Φ(T) − Λ₀)² (the chains' tops), and `dual` holds the rows W_c with W_c [X T] = I that
/// vanish on every other invariant subspace (its T rows are the left eigenvectors).
struct DefectiveJordanBasis {
  bool usable = false;
  std::string why;             ///< why not usable (chains longer than two, segmented analysis, …)
  Complex multiplier;          ///< Λ₀: the mean of the cluster's computed multipliers (their split is O(√ε), the mean O(ε))
  ComplexMatrix starts;        ///< X, n × r, orthonormal columns
  ComplexMatrix tops;          ///< T, n × (m − r), orthonormal columns, orthogonal to X
  ComplexMatrix dual;          ///< W_c, m × n: rows 0..r−1 dual to X, r..m−1 dual to T
  int rank() const { return static_cast<int>(starts.cols()); }
  ComplexMatrix basis() const;  ///< [X T]
};

/// Builds the basis from singular value decompositions of Φ(T) − Λ₀ and its square (whose
/// null spaces are accurate to the integration's O(ε), unlike the eigensolver's coalescing
/// eigenvectors, O(√ε)). Usable only for one integration segment (Φ(T) is then the analysis's
/// own) and when every chain has length two or less (Eq. D-2).
DefectiveJordanBasis defectiveJordanBasis(const FloquetAnalysis& analysis, const std::vector<int>& cluster);

/// The largest relative residual, over the analysis's azimuths, of the chain starts' solutions
/// x(ψ) = Φ(ψ)X under the perturbation: ‖(∂A/∂p)x‖/(‖∂A/∂p‖‖x‖) (AD) and
/// ‖(A(p ± h) − A(p))x‖/(‖A(p ± h) − A(p)‖‖x‖) (the model at h = 1e-3·max(|p|, scale), which also
/// sees the second order, Eq. D-6). Zero where the parameter does not enter A at all.
double chainStartResidual(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                          const DefectiveJordanBasis& basis, const ParameterSelection& parameters, int parameter);

/// The starts persist (Eq. D-6) when chainStartResidual is at most this: a residual δ leaves an
/// unknown second-order coupling of δ, which moves the rates by O(√δ) (1e-5 here).
constexpr double kDefectivePersistenceTolerance = 1e-10;

/// One method's first-order block of a defective group for one parameter.
struct DefectiveBlock {
  ComplexMatrix G;           ///< m × m in the basis [X T], exponent units (dλ = dΛ/(TΛ₀))
  double scale = 0;          ///< the size its round-off is relative to (the product of its factors' norms)
  /// Adjoint: the trapezoid rule's change from every other azimuth, relative to max(scale, largest
  /// entry), in the T×X block (periodic for every parameter) and in the X×X and T×T blocks
  /// (periodic only where the starts persist, Eq. D-8); 0 for the chain rule.
  double coupling_error = 0, rest_error = 0;
  long evaluations = 0;      ///< model evaluations it took
  std::string unavailable;   ///< non-empty: no block, and why
};

/// The adjoint's (Eq. D-8): (1/T)∫₀ᵀ W_c Φ(ψ)⁻¹ (∂A/∂p) Φ(ψ) [X T] dψ by the periodic trapezoid rule
/// on the analysis's N azimuths (an azimuthally smooth system only), with its `scale` the mean over
/// the nodes of ‖W_cΦ⁻¹‖‖∂A/∂p‖‖Φ[X T]‖.
DefectiveBlock adjointDefectiveBlock(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                                     const DefectiveJordanBasis& basis, const ParameterSelection& parameters,
                                     int parameter);

/// The adjoint's block is used where the rule on the N and on every other azimuth agree to this.
constexpr double kDefectiveQuadratureTolerance = 1e-8;

/// The chain rule's (Eq. D-9): W_c (∂Φ(T)/∂p) [X T] / (TΛ₀); `scale`: ‖W_c‖‖∂Φ(T)/∂p‖‖[X T]‖/(T|Λ₀|).
DefectiveBlock chainRuleDefectiveBlock(const FloquetAnalysis& analysis, const DefectiveJordanBasis& basis,
                                       const Matrix& dphi_dp_end);

/// Distinct roots that the eigenvector test (defectiveClusters) took for one defective root
/// (docs/models.md D-11). A Jordan block of chains ≤ 2 has (Φ(T) − Λ₀)² = 0 on its invariant
/// subspace, up to what the integration's error leaves there (about rtol·‖Φ(T)‖², far less at the
/// hover rotor's exact Jordan point); roots that are really distinct keep a singular value of
/// about |Λ_a − Λ_b|·‖N‖ there. The hover rotor at ν_β = 1 ± 1e-6 (both forms): four roots, two at
/// 0 and two at (ν_β − 1)(−2.8 ± 0.768i), 1.5e-6 and 2.9e-6 apart, condition numbers 3.9e5,
/// singular values 8.7e-6 to 1.5e-5 where ν_β = 1 leaves 1e-15.
struct CloseDistinctRoots {
  bool distinct = false;  ///< the m smallest singular values of (Φ(T) − Λ₀)² are separated from the rest, and not all null
  double sigma = 0;       ///< the m-th smallest singular value of (Φ(T) − Λ₀)² (the subspace's largest)
  double floor = 0;       ///< kDistinctRootMargin · rtol · max(1, ‖Φ(T)‖)²: above it the split is the model's
  double spread = 0;      ///< the largest distance between two of the group's exponents (per rev)
  double closest = NAN;   ///< the smallest, over pairs that are not one repeated multiplier (NaN: none)
  double condition = 1;   ///< the largest multiplier condition number (FloquetMode::condition_number) of its simple roots (all, if none)
  double relative_tolerance = 0;  ///< the analysis's
  /// κ²·rtol: Eq. 24 for distinct roots moves by κ² times a relative error of Φ(T), which the
  /// integration bounds only by about its tolerance (the eigenvectors move by κ times it, and
  /// w_kᵀs_k = 1/κ of their norms divides).
  double sensitivity() const { return condition * condition * relative_tolerance; }
};
constexpr double kDistinctRootMargin = 100;
CloseDistinctRoots closeDistinctRoots(const FloquetAnalysis& analysis, const std::vector<int>& group);

/// The defective clusters grouped by multiplier (the eigensolver may give two chains at one
/// multiplier as two coinciding pairs), with any other mode at that multiplier.
std::vector<std::vector<int>> defectiveMultiplierGroups(const FloquetAnalysis& analysis);

/// The order in which every method writes one parameter's rates into a defective group's modes
/// (increasing mode index). Which computed mode of a coalesced root "is" the one that leaves is
/// the integration's accident (their split at the base is O(√ε)), and finite differences pair the
/// perturbed roots with the base modes by eigenvectors that coincide; so the rates go in one
/// canonical order, the same for every method: decreasing modulus (the roots that leave first,
/// those that stay last), then decreasing imaginary part, then decreasing real part. Values within
/// kDefectiveRateTie of the group's largest modulus compare equal at each step, so that finite
/// differences' truncation error (about 1e-6 here) does not reorder a conjugate pair or two
/// roots that stay.
constexpr double kDefectiveRateTie = 1e-3;
void orderDefectiveRates(std::vector<Complex>& rates);

/// After markDefectiveRoots: for each such group and parameter, from the method's `block`: where
/// the T×X block (Eq. D-4, the √ε term's coefficient) vanishes, the chain starts persist
/// (chainStartResidual ≤ kDefectivePersistenceTolerance) and the X columns vanish, writes r zeros
/// and the eigenvalues of the T×T block (Eq. D-7) into the group's modes, in the order of
/// orderDefectiveRates. Elsewhere the
/// derivatives stay null and the group's note says why, per parameter: a coupling that does not
/// vanish is a square-root branch point; one that vanishes leaves a rate the second order decides,
/// which first-order methods do not compute (finite differences do). A group defined for every
/// parameter leaves `undefined_modes`. Returns the model evaluations made (blocks and checks).
using DefectiveBlockFunction = std::function<DefectiveBlock(const DefectiveJordanBasis& basis, int parameter)>;
long resolveDefectiveRoots(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                           const ParameterSelection& parameters, const DefectiveBlockFunction& block,
                           ExponentSensitivity& sensitivity);

/// The left eigenvectors the analytic methods build the other modes' derivatives from, when a
/// defective cluster makes S nearly singular (docs/models.md D-10): the rows of the inverse of S
/// with each defective group's columns replaced by its Jordan basis [X T] (which spans the same
/// invariant subspace to Φ(T)'s accuracy, where the eigensolver's coalescing columns span it only
/// to O(√ε)), so that w_k, dual to s_k and vanishing on every other invariant subspace, is
/// accurate for every mode outside the groups. Without a defective cluster (or a usable basis)
/// they are S⁻¹'s rows.
struct AdaptedLeftEigenvectors {
  /// n × n, row k = w_k with w_k s_k = 1. The rows of the replaced groups' own modes stay those
  /// of S⁻¹: their derivatives come from the Jordan basis (resolveDefectiveRoots), not from these.
  ComplexMatrix rows;
  std::vector<int> replaced;  ///< the modes of the groups whose columns were replaced (increasing)
  double condition = 1;       ///< of the matrix inverted: the other modes' rows lose about this times 1e-16
};
AdaptedLeftEigenvectors adaptedLeftEigenvectors(const FloquetAnalysis& analysis);

/// The analysis with the columns of V(ψ_j) of every mode outside `left.replaced` formed from
/// `left.rows` (v_k(ψ_j) = Φ(ψ_j)⁻ᵀw_kᵀ scaled to v_kᵀu_k = 1, Eq. 20), the replaced groups' left as
/// they are: Eq. 24's left vectors (the adjoint's eigenvector derivatives, Eq. 27a, which also need
/// the groups' own, still take the analysis's). A copy of `analysis` when nothing was replaced.
FloquetAnalysis withAdaptedLeftEigenvectors(const FloquetAnalysis& analysis, const AdaptedLeftEigenvectors& left);

/// The analytic methods' note where a defective cluster leaves the left eigenvectors formed from a
/// matrix of condition above 1e8 (no usable Jordan basis: a segmented analysis, chains longer than
/// two): the other modes' derivatives may be off by up to that times 1e-16 relative.
void noteLeftEigenvectorAccuracy(const FloquetAnalysis& analysis, const AdaptedLeftEigenvectors& left,
                                 ExponentSensitivity& sensitivity);

}  // namespace rotorsens
