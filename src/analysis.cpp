#include "rotorsens/analysis.hpp"

#include <algorithm>
#include <string>

#include "rotorsens/chain_rule.hpp"
#include "rotorsens/memoized_system.hpp"

namespace rotorsens {

AnalysisReport runAnalysis(const PeriodicSystem& system, const AnalysisRequest& request) {
  AnalysisReport report;
  FloquetOptions options = request.floquet;
  const bool adjoint_requested =
      std::find(request.methods.begin(), request.methods.end(), SensitivityMethod::Adjoint) !=
      request.methods.end();
  options.modal_matrices = options.modal_matrices || adjoint_requested || request.eigenvector_derivatives;
  report.floquet = analyzeFloquet(system, options);
  if (request.parameters.empty()) return report;
  const ParameterSelection selection = selectParameters(system, request.parameters);

  for (SensitivityMethod method : request.methods) {
    MethodOutcome outcome;
    outcome.method = method;
    try {
      switch (method) {
        case SensitivityMethod::Adjoint:
          if (request.eigenvector_derivatives) {
            // Both evaluate ∂A/∂p at the same nodes: the second recalls them.
            const MemoizedSystem memoized(system);
            outcome.exponents = adjointExponentSensitivity(memoized, report.floquet, selection);
            outcome.eigenvectors = adjointEigenvectorSensitivity(memoized, report.floquet, selection,
                                                                 request.eigenvector_diagonal);
            outcome.has_eigenvectors = true;
          } else {
            outcome.exponents = adjointExponentSensitivity(system, report.floquet, selection);
          }
          break;
        case SensitivityMethod::ChainRule:
          outcome.exponents =
              chainRuleExponentSensitivity(system, report.floquet, selection, options.integrator);
          break;
        case SensitivityMethod::FiniteDifference:
          outcome.exponents = finiteDifferenceExponentSensitivity(
              system, report.floquet, selection, options, request.finite_difference,
              request.eigenvector_derivatives ? &outcome.eigenvectors : nullptr);
          outcome.has_eigenvectors = request.eigenvector_derivatives;
          break;
      }
      outcome.ok = true;
      // A method's numbers are whole or the method failed: a NaN is never passed on as a result,
      // except for a defective root, which has no derivative (a note says so).
      const std::vector<int>& undefined = outcome.exponents.undefined_modes;
      for (Eigen::Index k = 0; k < outcome.exponents.d_exponent.rows() && outcome.ok; ++k)
        if (!outcome.exponents.d_exponent.row(k).allFinite() &&
            std::find(undefined.begin(), undefined.end(), k) == undefined.end()) {
          outcome.ok = false;
          outcome.error = "non-finite derivative of the exponent of mode " + std::to_string(k) +
                          " (" + report.floquet.modes[k].label + ")";
        }
    } catch (const std::exception& failure) {
      outcome.ok = false;
      outcome.error = failure.what();
    }
    // A parameter the model does not depend on (e.g. the trimmed blade's number_of_blades): its
    // derivatives are zero by every method, and a study over it flat; the note says why.
    if (outcome.ok)
      for (const auto& name : request.parameters)
        if (const std::string note = system.parameterNote(name); !note.empty()) outcome.exponents.notes.push_back(note);
    report.methods.push_back(std::move(outcome));
  }
  return report;
}

}  // namespace rotorsens
