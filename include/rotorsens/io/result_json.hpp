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

/// The full result of `rotorsens analyze`.
Json analysisResultJson(const std::string& model_type, const PeriodicSystem& system,
                        const AnalysisReport& report, const AnalysisRequest& request,
                        bool include_eigenvectors);

}  // namespace rotorsens::io
