#pragma once
/// \file design_problem.hpp
/// A rotor design problem: design variables (named model parameters with bounds), flight
/// conditions, an objective (maximize a mode's damping) and constraints, with the model that is
/// re-trimmed and re-analysed at every design point.

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rotorsens/finite_difference.hpp"
#include "rotorsens/trim/trim.hpp"

namespace rotorsens::design {

struct DesignVariable {
  std::string name;  ///< a model parameter
  double lower = 0, upper = 0, initial = 0;
  double scale = 1;  ///< the optimizer sees (value − initial)/scale + initial/scale
  /// lower = upper (allowed): the variable cannot move, and no difference fits within its bounds.
  bool fixed() const { return lower == upper; }
};

/// Parameter values that define one flight condition (e.g. advance_ratio, thrust_coefficient).
struct FlightCondition {
  std::string name;
  std::vector<std::pair<std::string, double>> values;
};

enum class DampingMeasure {
  DecayRate,     ///< −Re λ (per rev)
  DampingRatio,  ///< −Re λ / |λ|
};

struct Objective {
  std::string mode = "lag";  ///< mode label to maximize the damping of
  DampingMeasure measure = DampingMeasure::DecayRate;
};

/// Keeps a mode's frequency (Im λ, per rev, dominant branch) above and/or below a value.
struct FrequencyConstraint {
  std::string mode;
  double at_least = -std::numeric_limits<double>::infinity();
  double at_most = std::numeric_limits<double>::infinity();
};

/// Limits on a trim control (0 collective, 1 cosine cyclic, 2 sine cyclic), rad.
struct ControlLimit {
  int control = 0;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

/// Builds the analysed system at a design point. For the trimmed rotor it re-trims, warm-started
/// from the last converged trim of the same condition.
class DesignModel {
 public:
  virtual ~DesignModel() = default;
  /// The system with `values` set, for condition `condition`; nullptr and `failure` if it cannot
  /// be built (a trim that does not converge).
  virtual std::unique_ptr<PeriodicSystem> build(const std::vector<std::pair<std::string, double>>& values,
                                                int condition, std::string* failure) = 0;
  virtual bool isTrimmed() const = 0;
  /// The trim of the last build() when it did not converge (its reason and iterations are data:
  /// a sweep records them); nullptr after a successful build and for untrimmed models.
  virtual const trim::TrimResult* failedTrim() const { return nullptr; }
  /// The trim unknowns the next build of `condition` starts from (empty: a cold start), and
  /// setting them (a resumed optimization restores them). No-ops for untrimmed models.
  virtual Vector warmStart(int /*condition*/) const { return {}; }
  virtual void setWarmStart(int /*condition*/, const Vector& /*unknowns*/) {}
  /// Builds from now on for finite differences of designs (check-gradients): the trim polished
  /// beyond its tolerance (trim::differencingTrimOptions). A no-op for untrimmed models.
  virtual void buildForDifferencing() {}
  virtual std::vector<std::string> parameterNames() const = 0;
  /// Every label its systems' modes can take (PeriodicSystem::possibleModeLabels).
  virtual std::vector<std::string> possibleModeLabels() const = 0;
  virtual double parameter(const std::string& name) const = 0;
  virtual std::unique_ptr<DesignModel> clone() const = 0;
};

/// A periodic model without trim (hover rotor-body, flapping blade, ...).
std::unique_ptr<DesignModel> makePeriodicDesignModel(std::unique_ptr<PeriodicSystem> base);
/// The trimmed forward-flight rotor.
std::unique_ptr<DesignModel> makeRotorDesignModel(const trim::RotorParameters& base, const trim::TrimOptions& trim);

struct DesignProblem {
  std::shared_ptr<DesignModel> model;
  std::vector<DesignVariable> variables;
  std::vector<FlightCondition> conditions;  ///< at least one (possibly with no values)
  Objective objective;
  std::optional<double> decay_margin;       ///< every mode: −Re λ ≥ margin at every condition
  std::vector<FrequencyConstraint> frequencies;
  std::vector<ControlLimit> control_limits; ///< trimmed models only
  SensitivityMethod gradient = SensitivityMethod::Adjoint;
  FloquetOptions floquet;
  FiniteDifferenceOptions finite_difference;
};

}  // namespace rotorsens::design
