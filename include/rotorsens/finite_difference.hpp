#pragma once
/// \file finite_difference.hpp
/// Finite differences of the whole Floquet analysis: the reference every analytic method is
/// checked against.
///
/// Step rule: h_i = δ · max(|p_i|, s_i), s_i the system's parameterScale (1 unless a model says
/// otherwise, e.g. 0.01 for a blade's chordwise offsets), with δ = ∛ε_int (central, Richardson) or √ε_int (forward),
/// where ε_int = max(relative_tolerance, 1e-15) of the integrator: the step that balances
/// truncation (O(h²) or O(h)) against integration noise (O(ε_int/h)). `relative_step` overrides δ.
/// Richardson combines central differences at h and h/2, (4D(h/2) − D(h))/3, error O(h⁴): for
/// roots near a frequency lock, where λ(p) has a square-root branch point close by.
///
/// Smoothness check (central and Richardson schemes, no extra analysis): the one-sided differences
/// D+ = (λ(p+h) − λ(p))/h and D− = (λ(p) − λ(p−h))/h of a smooth root differ by h|λ''|. Where they
/// differ by more than kFiniteDifferenceSmoothness · max(|D_k|, the parameter's largest |D|) plus
/// the noise of λ(p+h) + λ(p−h) − 2λ(p) over h, the step crossed a point where the root is not
/// smooth (a lock, a branch point, roots crossing). Likewise where another root (not its conjugate
/// or cluster) lies, modulo i, nearer than twice what the step moves either, so that matching to
/// the base is a guess. Such a mode is differenced again at h/8: reported from there with a note
/// if that resolves it; written null (listed in undefined_modes) with a note if its sides still
/// disagree; the h/8 value with a note that it may be the other root's if that root is still as
/// near. The forward scheme has no λ(p−h): it is not checked.

#include "rotorsens/sensitivity.hpp"

namespace rotorsens {

/// The smoothness check's relative threshold: a tenth of the derivative, i.e. a root that bends on
/// 1/(10δ) of the parameter's scale (branch point within about 5h, where the central difference is
/// off by 0.5% or more), or a step across a jump of the derivative by a tenth.
constexpr double kFiniteDifferenceSmoothness = 0.1;
/// A mode whose one-sided differences disagree at h is smooth, though it bends within ±h, when
/// their disagreement at h/8 is 1/8 of it to within this fraction (h|λ''| scales with h; the jump
/// of the derivative at a lock or crossing does not).
constexpr double kBendingShrink = 0.25;
/// An exponent's integration error, in units of the integrator's relative tolerance times
/// max(|λ|, 1 per rev).
constexpr double kFiniteDifferenceIntegrationNoise = 100.0;
/// An exponent's error per unit of the system's definitionAccuracy (a trim's residual max-norm).
constexpr double kFiniteDifferenceDefinitionNoise = 10.0;

struct FiniteDifferenceOptions {
  enum class Scheme { Central, Forward, Richardson };
  Scheme scheme = Scheme::Central;
  double relative_step = 0;  ///< δ; 0 selects the rule above
};

/// The step h used for a parameter of value `value` and typical magnitude `scale`.
double finiteDifferenceStep(double value, double scale, const FiniteDifferenceOptions& fd,
                            const IntegratorOptions& integrator);

/// dλ_k/dp by re-running the Floquet analysis at p ± h (or p + h), modes matched to `base`
/// modulo i·2π/T. With `eigenvectors` non-null, also differences U(ψ_j) normalized by the base's
/// record (FloquetMode::normalization: Eq. 28 or Hermitian with its phase reference), on the base's
/// branches (sign of the normalization aligned with the base).
ExponentSensitivity finiteDifferenceExponentSensitivity(const PeriodicSystem& system,
                                                        const FloquetAnalysis& base,
                                                        const ParameterSelection& parameters,
                                                        const FloquetOptions& options,
                                                        const FiniteDifferenceOptions& fd = {},
                                                        EigenvectorSensitivity* eigenvectors = nullptr);

}  // namespace rotorsens
