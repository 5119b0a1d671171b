#pragma once
/// \file result_json.hpp
/// Results as JSON (docs/result_format.md): complex numbers as [re, im]; per mode `exponent`,
/// `multiplier`, `label`, `d_exponent` as {method: {parameter: [re, im]}}.

#include <string>

#include "rotorsens/analysis.hpp"
#include "rotorsens/io/json_reader.hpp"
#include "rotorsens/trim/trim.hpp"

namespace rotorsens::io {

/// {"version": the project's version, "command": command}: the "rotorsens" entry every result
/// file starts with, so a script can tell which program and command wrote it.
Json programJson(const std::string& command);

/// [re, im]; a non-finite part becomes null (never printed as a number).
Json complexJson(Complex z);

/// A trim: status and reason, iteration history, controls, inflow, loads, response harmonics.
Json trimResultJson(const trim::TrimResult& trim, const trim::TrimOptions& options);

/// The "model" block every analyze and trim result carries: {type, parameters {name: value},
/// states}, and for the forward-flight rotor its `hinge_sequence`.
Json modelJson(const std::string& model_type, const PeriodicSystem& system);
/// The forward-flight rotor's, from its parameters alone (a trim that failed has no system).
Json rotorModelJson(const trim::RotorParameters& parameters);

/// What `trim`, and `analyze` after a failed trim, write: {rotorsens, model, trim}.
Json trimRunJson(const std::string& command, const trim::RotorParameters& parameters, const trim::TrimResult& trim,
                 const trim::TrimOptions& options);

/// What `analyze` writes when the Floquet analysis itself fails: {rotorsens, model, floquet: {ok:
/// false, error}} (the caller adds the trim it ran before).
Json failedAnalysisJson(const std::string& model_type, const PeriodicSystem& system, const std::string& error);

/// The full result of `rotorsens analyze`.
Json analysisResultJson(const std::string& model_type, const PeriodicSystem& system,
                        const AnalysisReport& report, const AnalysisRequest& request,
                        bool include_eigenvectors);

/// The per-mode table of `rotorsens analyze -o RESULT.json`, written beside it (modesCsvPath):
/// one row per mode, index, label, exponent_re/_im, multiplier_re/_im, decay_rate,
/// frequency_per_rev, damping_ratio, then d_<method>_<parameter>_re/_im for the methods and
/// parameters in the request's order (empty cells where the JSON has null or the method failed).
/// The numbers are the JSON's, to 17 significant digits: read back, they are the same doubles.
std::string modesCsv(const AnalysisReport& report, const AnalysisRequest& request);
/// RESULT.json → RESULT.modes.csv (a name not ending in .json gets .modes.csv appended).
std::string modesCsvPath(const std::string& result_path);

}  // namespace rotorsens::io
