#pragma once
/// \file periodic_system.hpp
/// The linear periodic system  dx/dψ = A(ψ; p) x  with period T (paper Eq. 1), the only view of a
/// model that the Floquet and sensitivity algorithms have.

#include <memory>
#include <string>
#include <vector>

#include "rotorsens/integrand_feature.hpp"
#include "rotorsens/types.hpp"

namespace rotorsens {

/// A linear periodic system with named real parameters.
///
/// Implementations supply A(ψ) in double and ∂A/∂p for any subset of their parameters; the
/// built-in models get the latter from automatic differentiation (see autodiff_system.hpp).
class PeriodicSystem {
 public:
  virtual ~PeriodicSystem() = default;

  /// Number of states n (A is n×n).
  virtual int dimension() const = 0;
  /// Period T of A(ψ) in the independent variable (2π for a rotor with ψ = Ωt, Ω = 1).
  virtual double period() const { return kTwoPi; }
  /// True when A does not depend on ψ (a constant-coefficient system).
  virtual bool isTimeInvariant() const = 0;
  /// False where A(ψ) has features far narrower than any practical azimuth sampling resolves (a
  /// blade section crossing into reverse flow, docs/models.md N-5). A hint for cost, not for
  /// correctness: Eq. 24 then goes to its adaptive panels without trying the trapezoid levels
  /// first, and modal Floquet analyses keep Φ between the samples for them.
  virtual bool azimuthallySmooth() const { return true; }
  /// Where A(ψ) (and so the integrands of Eqs. 24 and 27a) has near-singular features, for the
  /// adaptive panels to start at (integrand_feature.hpp); none by default. A wrong or missing
  /// feature costs quadrature nodes, never accuracy.
  virtual std::vector<IntegrandFeature> integrandFeatures() const { return {}; }

  /// Names of the states, e.g. "beta", "beta_dot" (dim n).
  virtual std::vector<std::string> stateNames() const = 0;
  /// Names of all parameters this system can be differentiated with respect to.
  virtual std::vector<std::string> parameterNames() const = 0;
  /// Value of a parameter; throws UnknownParameterError.
  virtual double parameter(const std::string& name) const = 0;
  /// Sets a parameter; throws UnknownParameterError.
  virtual void setParameter(const std::string& name, double value) = 0;
  /// A typical magnitude of the parameter (finite-difference steps scale with max(|p|, this)).
  virtual double parameterScale(const std::string& name) const;
  /// Why the system's dynamics do not depend on a parameter it lists (its derivatives are zero and
  /// a study over it is flat), or "" for a parameter that matters. runAnalysis adds it to every
  /// method's notes when the parameter is differentiated.
  virtual std::string parameterNote(const std::string& name) const {
    (void)name;
    return {};
  }
  /// How accurately A(ψ) is defined at the current parameters beyond the integration of Φ: a
  /// trimmed system's trim residual (max-norm), 0 for an explicit model. Finite differences count
  /// it in their noise.
  virtual double definitionAccuracy() const { return 0.0; }

  /// A deep copy (finite differences perturb copies, never the original).
  virtual std::unique_ptr<PeriodicSystem> clone() const = 0;

  /// A(ψ) into `A` (n×n, already sized).
  virtual void systemMatrix(double psi, Eigen::Ref<Matrix> A) const = 0;

  /// A(ψ) and ∂A/∂p_j for the parameters `selected` (indices into parameterNames()).
  /// `dA` is resized to selected.size() matrices of n×n.
  virtual void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                                       std::vector<Matrix>& dA) const = 0;

  /// The coordinates y = L(ψ) x in which a mode's participation (and so its label) is measured;
  /// false: the states themselves. A model written in rotating coordinates whose modes are
  /// constant in others (the rotor-body's multiblade coordinates) measures there, so that a mode's
  /// share of rotor and body does not depend on which form of the model is analysed.
  virtual bool participationCoordinates(double psi, Matrix& L) const;

  /// A short label ("flap", "lag", "body roll", …) for a mode whose mean periodic eigenvector
  /// magnitude per coordinate (participationCoordinates) is `participation` (non-negative, sums to 1).
  virtual std::string modeLabel(const Vector& participation) const;
  /// Labels of all modes at once (a model may assign them jointly); defaults to modeLabel each.
  /// `partner[k]` is the other member of mode k's pair (its complex conjugate, or for real
  /// multipliers the adjacent real mode of the same sign), −1 if none: a pair shares its label.
  virtual std::vector<std::string> modeLabels(const std::vector<Vector>& participations,
                                              const std::vector<int>& partner) const;
  /// Every label modeLabel(s) can return, known before any analysis, so that a spec naming a mode
  /// the model never has ("lag" of the flapping blade) is bad input, found before anything runs.
  /// Defaults to stateNames(), the default modeLabel's labels.
  virtual std::vector<std::string> possibleModeLabels() const;
  /// Caveats about the model at its present parameters that the analysis repeats in its notes
  /// (an advance ratio beyond the one the model's aerodynamics are adequate for); none by default.
  virtual std::vector<std::string> modelNotes() const { return {}; }
  /// The states a label names (the coordinates whose participation gives it), in which the dominant
  /// branch (BranchRule::Dominant) measures the frequency of a mode with that label, so that a
  /// strongly coupled mode is reported at the frequency of the motion it is labelled by. Empty
  /// (the default, and for a label the model does not map): every displacement of a periodic
  /// system, every state of a time-invariant one (docs/models.md, "Floquet").
  virtual std::vector<int> labelStates(const std::string& label) const;
};

/// A resolved set of parameters to differentiate with respect to.
struct ParameterSelection {
  std::vector<std::string> names;  ///< as the user gave them
  std::vector<int> indices;        ///< into PeriodicSystem::parameterNames()
  int size() const { return static_cast<int>(names.size()); }
};

/// Resolves names against the system; throws UnknownParameterError for the first unknown one.
ParameterSelection selectParameters(const PeriodicSystem& system, const std::vector<std::string>& names);

/// Index of `name` in `known`, or -1.
int indexOf(const std::vector<std::string>& known, const std::string& name);

}  // namespace rotorsens
