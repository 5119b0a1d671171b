#pragma once
/// \file floquet.hpp
/// Floquet analysis of a linear periodic system (paper Eqs. 3–17): multipliers Λ = eig Φ(T),
/// exponents λ = ln Λ / T on a chosen branch (Eq. 11), the periodic modal matrix
/// U(ψ) = Φ(ψ) S e^(−λψ) (Eq. 13) normalized by Eq. 28 (Hermitian where that is degenerate), and its
/// biorthogonal V(ψ) = U(ψ)^(−T) (Eq. 20).

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "rotorsens/periodic_system.hpp"
#include "rotorsens/transition_matrix.hpp"

namespace rotorsens {

/// Which integer multiple of 2πi/T is added to the principal exponent (Eq. 11).
enum class BranchRule {
  Principal,  ///< Im λ in (−π/T, π/T]
  /// The harmonic of largest magnitude in the principal eigenvector (Table 4 text), measured in the
  /// states the mode's label names (PeriodicSystem::labelStates), else in every displacement of a
  /// periodic system and every state of a time-invariant one.
  Dominant,
};

/// How a periodic eigenvector u_k is scaled. The base analysis records it per mode, and whatever
/// differentiates that analysis (the adjoint's constant part of dη_kk, finite differences'
/// perturbed eigenvectors) keeps the same record, so that dU/dp is the derivative of one function.
struct EigenvectorNormalization {
  enum class Kind {
    Transpose,  ///< Eq. 28 with the plain transpose (ERRATA 8): ∫₀ᵀ u_kᵀu_k dψ = 1
    /// ∫₀ᵀ u_kᴴu_k dψ = 1 and the phase reference, the Fourier coefficient
    /// (1/T)∫₀ᵀ u_k,phase_state(ψ) e^(−i·phase_harmonic·ωψ) dψ, real positive.
    Hermitian,
  };
  Kind kind = Kind::Transpose;
  /// The phase reference of the Hermitian kind: the state and harmonic of the largest Fourier
  /// coefficient of u_k over all states and harmonics (the harmonics of u_k on the mode's branch; of
  /// those within 1e-6 of the largest: the first state, then the smallest |harmonic|, then the
  /// non-negative one). Not the mean (harmonic 0) alone: on the principal branch a mode's content
  /// may be entirely at another harmonic, its mean round-off, and the phase that round-off's.
  int phase_state = 0;
  int phase_harmonic = 0;
};

/// e^(−i·h·2πj/N), h = normalization.phase_harmonic: the weight of sample j of N (equally spaced over
/// one period) in the trapezoid rule for the Hermitian normalization's phase reference.
Complex phaseWeight(const EigenvectorNormalization& normalization, int j, int N);

/// Which normalization the analysis uses per mode.
enum class NormalizationRule {
  /// Eq. 28 for every mode for which it is defined. A mode where it is degenerate (as for
  /// Automatic) cannot be scaled by it (its ∫uᵀu is round-off: the scale and so U and dU/dp
  /// would be round-off amplified ~1e6 and more): it is normalized Hermitian, as Automatic does,
  /// and FloquetAnalysis::notes names it and says why.
  Equation28,
  Hermitian,   ///< always the Hermitian one
  /// Eq. 28 unless it is degenerate for the mode (|∫uᵀu| < 1e-6 ∫uᴴu, e.g. the cyclic modes of
  /// a rotor in individual blade coordinates, where Σ_m e^{2iψ_m} = 0), then Hermitian.
  Automatic,
};

struct FloquetOptions {
  IntegratorOptions integrator;
  int azimuth_steps = 128;           ///< N samples of U, V over one period (quadrature nodes)
  BranchRule branch = BranchRule::Dominant;
  bool modal_matrices = true;        ///< compute U, V (needed for adjoint sensitivities)
  /// Form U, V even when they are not kept, for the periodic condition numbers (N-8). Off only for
  /// analyses that differentiate a base analysis which has them (finite differences' perturbed ones).
  bool periodic_conditioning = true;
  double lock_tolerance = 1e-7;      ///< |λ_k − λ_j − i m 2π/T| below this (× (1+|λ|)): locked pair
  NormalizationRule normalization = NormalizationRule::Automatic;
};

/// Above this eigenvector range (N-8) a mode's eigenvectors vary over the period by more
/// than the modal matrices can carry: the adjoint and chain-rule derivatives of every mode, which
/// are built from them, are refused (their errors grow like 1e-13 to 2e-12 of it), and finite
/// differences of that mode are not written.
constexpr double kPeriodicConditionLimit = 1e6;

/// Above this eigenvector range (and up to kPeriodicConditionLimit) the adjoint's derivatives are
/// still given, with a note on their accuracy (up to about 5e-12 of the range relative to each
/// parameter's largest derivative, beyond 1e-8 from here; docs/models.md N-8).
constexpr double kEigenvectorRangeNote = 1e4;

/// One Floquet mode.
struct FloquetMode {
  Complex multiplier;            ///< Λ_k, eigenvalue of Φ(T)
  Complex exponent;              ///< λ_k on the chosen branch
  Complex principal_exponent;    ///< λ_k with Im in (−π/T, π/T]
  int branch_shift = 0;          ///< m in λ_k = principal + i m 2π/T
  double condition_number = 1;   ///< ‖w_k‖‖s_k‖/|w_kᴴ s_k| of the multiplier
  /// max_ψ‖u_k(ψ)‖ · max_ψ‖v_k(ψ)‖ over the samples (v_kᵀu_k = 1; docs/models.md N-8): the
  /// dynamic range of the mode's periodic eigenvectors over the period. Round-off costs its
  /// exponent about this times 1e-16, and every mode's modal matrices V = U⁻ᵀ lose as much.
  double periodic_condition_number = 1;
  /// periodic_condition_number / max_ψ ‖u_k(ψ)‖‖v_k(ψ)‖: the part of it due to the variation over
  /// the period alone (a near-defective root is ill-conditioned at every ψ instead, ~1 here).
  double eigenvector_range = 1;
  double dominant_harmonic_fraction = 1;  ///< |u_m*| / Σ|u_m| of the principal eigenvector, in the states the branch is measured in
  bool real_multiplier = false;  ///< Λ real: exponent locked to a multiple of 1/2 per rev
  /// A time-invariant system (Φ(T) = e^{AT}): the eigenvalue of A that s_k is the eigenvector of,
  /// λ_k moved by a multiple of i·2π/T (a repeated multiplier's modes may have distinct ones, its
  /// eigenvalues of A congruent modulo i); NaN for a periodic system.
  Complex system_eigenvalue = Complex(NAN, NAN);
  EigenvectorNormalization normalization;  ///< how the columns of U were scaled
  std::string label;             ///< from PeriodicSystem::modeLabel
  Vector participation;          ///< mean |u_k(ψ)| per state, normalized to sum 1 (dim n)
};

/// Two modes whose exponents differ by an integer multiple of 2πi/T (repeated multipliers or a
/// frequency lock): their eigenvector derivatives are unavailable (Eq. 27a is singular).
struct LockedPair {
  int first = 0, second = 0;
  int harmonic = 0;              ///< m with λ_first − λ_second ≈ i m 2π/T
  double distance = 0;
};

struct FloquetDiagnostics {
  double periodicity_residual = 0;     ///< max‖U(T) − U(0)‖ / max‖U‖
  /// max over the modes of |Q_N − Q_{N/2}| / |Q_N|, Q the trapezoid rule on N and N/2 nodes for the
  /// integral the mode is normalized by: ∫u_kᵀu_k (Eq. 28), or ∫u_kᴴu_k and the phase reference's
  /// Fourier coefficient (Hermitian). NaN for an odd N (no N/2 rule) or when U is not formed.
  double normalization_quadrature = 0;
  double max_condition_number = 1;
  double max_periodic_condition_number = 1;  ///< over the modes (FloquetMode::periodic_condition_number)
  double max_eigenvector_range = 1;          ///< over the modes (FloquetMode::eigenvector_range)
  double modal_matrix_condition = 1;   ///< cond(S)
  long rhs_evaluations = 0;            ///< of every pass (a segmented analysis repeats the integration)
  long steps = 0;
  int segments = 1;                    ///< m: the period integrated in m segments (N-7)
  double wall_seconds = 0;
};

/// The result of analyzeFloquet. Modes are sorted by |Im λ| descending (pairs adjacent, +Im first).
struct FloquetAnalysis {
  int dimension = 0;
  double period = kTwoPi;
  std::vector<FloquetMode> modes;
  Matrix monodromy;                    ///< Φ(T) (segmented: the product of the segments', for output only)
  ComplexMatrix eigenvectors;          ///< S (columns s_k, mode order)
  std::vector<double> azimuths;        ///< ψ_j = jT/N, j = 0..N−1
  /// Φ(ψ_j, σ_s), j = 0..N, from the start σ_s of the sample's segment s = sample_segment[j]: with
  /// one segment Φ(ψ_j) (last Φ(T)). A mode damped far more than the others is resolved only by
  /// segments (N-7): the Floquet form of the modal matrix is Φ(ψ_j, σ_s) segment_floquet_forms[s].
  std::vector<Matrix> phi;
  std::vector<int> sample_segment;     ///< s of sample j (dim N+1)
  std::vector<double> segment_starts;  ///< σ_s = sT/m, s = 0..m (σ_m = T)
  std::vector<ComplexMatrix> segment_floquet_forms;  ///< Φ(σ_s)S, s = 0..m−1 (mode order; s = 0: S)
  /// m > 1: the kept eigenvectors of the segments' cyclic matrix (nm × n, block s = u_k(σ_s) on
  /// the root's branch) and the matching rows of its inverse (n × nm): the chain rule's dz/dp.
  ComplexMatrix cyclic_right, cyclic_left;
  std::vector<ComplexMatrix> U;        ///< U(ψ_j), j = 0..N−1, columns normalized per FloquetMode::normalization
  std::vector<ComplexMatrix> V;        ///< V(ψ_j) = U(ψ_j)^(−T)
  std::vector<LockedPair> locked_pairs;
  IntegratorOptions integrator;        ///< how Φ was integrated (the adjoint's panels may repeat it)
  /// Φ(ψ) anywhere in [0, T], CVODES's polynomial per step: kept by modal analyses of systems
  /// that are not azimuthally smooth (their adjoint goes to panels); otherwise null, and the
  /// panels, if an odd N sends a smooth system there, repeat the integration to get it.
  std::shared_ptr<const TransitionInterpolant> transition;
  FloquetDiagnostics diagnostics;
  /// What the analysis did other than asked, in words: e.g. a mode the Equation28 rule could not
  /// normalize by Eq. 28 (normalized Hermitian instead); and the model's caveats at its parameters
  /// (PeriodicSystem::modelNotes: the forward-flight blade above its adequate advance ratio).
  std::vector<std::string> notes;

  ComplexVector exponents() const;
  ComplexVector multipliers() const;
};

/// Runs the Floquet analysis. Throws IntegrationError if CVODES fails.
FloquetAnalysis analyzeFloquet(const PeriodicSystem& system, const FloquetOptions& options = {});

/// The periodic eigenvector of `mode` of `analysis`, u(ψ_j) = Φ(ψ_j) s e^(−λψ_j) with λ =
/// `exponent`, at the first `count` samples, scaled by `normalization` with the quadrature over
/// the first `period_nodes` of them (equally spaced over one period). Used by finite differences of U.
std::vector<ComplexVector> normalizedPeriodicEigenvector(const FloquetAnalysis& analysis, int mode, Complex exponent,
                                                         int count, int period_nodes,
                                                         const EigenvectorNormalization& normalization);

/// For each mode of `reference`, the index of the mode of `other` whose exponent is nearest
/// modulo i·2π/T, the distance divided by the overlap |ŝ_aᴴ ŝ_b| of the unit eigenvectors of
/// Φ(T) (one-to-one, greedy): a repeated root's modes are told apart by their eigenvectors. For
/// small parameter changes.
std::vector<int> matchModes(const FloquetAnalysis& reference, const FloquetAnalysis& other);

/// Distance of λ_a − λ_b from the nearest i m 2π/T; `harmonic` receives m.
double distanceModuloHarmonics(Complex a, Complex b, double period, int* harmonic = nullptr);

}  // namespace rotorsens
