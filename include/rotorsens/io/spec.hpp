#pragma once
/// \file spec.hpp
/// The `analyze` spec (docs/spec_format.md): model, Floquet options, sensitivities. Everything is
/// validated before any work starts; all problems are reported at once (SpecError).

#include <map>
#include <optional>
#include <memory>
#include <string>

#include "rotorsens/analysis.hpp"
#include "rotorsens/io/json_reader.hpp"
#include "rotorsens/periodic_system.hpp"
#include "rotorsens/trim/trim.hpp"

namespace rotorsens::io {

/// The forward-flight rotor of a spec: its parameters and trim settings.
struct RotorSpec {
  trim::RotorParameters parameters;
  trim::TrimOptions trim;
};

/// The model type of the trimmed forward-flight rotor.
constexpr const char* kRotorModel = "flap_lag_torsion_rotor";

struct AnalyzeSpec {
  std::string model_type;
  /// The model with the spec's parameter values; null for the rotor, which must be trimmed first.
  std::unique_ptr<PeriodicSystem> system;
  std::optional<RotorSpec> rotor;           ///< set for kRotorModel
  AnalysisRequest request;
  bool include_eigenvectors = false;       ///< write U(ψ_j) (and dU/dp if requested) to the result
};

/// The physically meaningful values of a model parameter (e.g. tip loss in (0, 1]).
struct ParameterRange {
  double lower, upper;
  bool open_lower;  ///< lower bound excluded
  bool integer = false;  ///< a count (number_of_blades)
  bool open_upper = false;  ///< upper bound excluded
  bool contains(double value) const;
  std::string describe() const;  ///< "a number > 0 and <= 1"
};
/// For the trimmed rotor (`rotor`) or the periodic models.
ParameterRange parameterRange(bool rotor, const std::string& name);
/// Whether `value` of the parameter `name` is in its physical range; if not, an issue at `key`
/// naming the range (and the parameter, where the key is not its name).
bool checkParameterValue(JsonReader& where, const std::string& key, bool rotor, const std::string& name, double value);
/// `key` read as a value of the parameter `name`: a number in its physical range, else an issue
/// and `fallback`. Every place a spec gives a parameter's value reads it through here.
double readParameterValue(JsonReader& where, const std::string& key, bool rotor, const std::string& name,
                          double fallback, bool required = false);

/// Validates and converts; throws SpecError listing every problem.
AnalyzeSpec parseAnalyzeSpec(const Json& spec);

/// The same, recording problems in `issues` (not throwing for them) and accepting `more_keys` at
/// the top level: for specs that extend the analyze spec (optimize, check-gradients).
AnalyzeSpec readAnalyzeSpec(const Json& spec, SpecIssues& issues, const std::vector<std::string>& more_keys);

/// The rotor's span layout, hinge_offset <= root_cutout < tip_loss (the lifting blade starts
/// outboard of the hinge and ends at the tip-loss station): empty if `p` satisfies it, else the
/// relation that fails, in words.
std::string spanLayoutConflict(const trim::RotorParameters& p);
/// Its two relations on their own (a design space checks each at its own extremes): empty if
/// hinge_offset <= root_cutout (resp. root_cutout < tip_loss), else the relation that fails.
std::string hingeCutoutConflict(double hinge_offset, double root_cutout);
std::string cutoutTipConflict(double root_cutout, double tip_loss);
/// The parameters spanLayoutConflict reads: a design box or a sweep that varies one of them must
/// keep the layout valid at every point it will evaluate, not only at the spec's base values.
bool entersSpanLayout(const std::string& name);

/// Reads the rotor parameters and the trim options (shared by analyze and trim specs).
RotorSpec readRotorSpec(JsonReader parameters, JsonReader trim);

/// Reads the Floquet options object (shared by every spec kind).
FloquetOptions readFloquetOptions(JsonReader floquet);

/// The spec the README's first command runs when no file is given.
const char* defaultAnalyzeSpec();

}  // namespace rotorsens::io
