#include "rotorsens/chain_rule.hpp"

#include "rotorsens/defective_root.hpp"

#include <chrono>

namespace rotorsens {

ExponentSensitivity chainRuleExponentSensitivity(const PeriodicSystem& system,
                                                 const FloquetAnalysis& analysis,
                                                 const ParameterSelection& parameters,
                                                 const IntegratorOptions& integrator) {
  requireWellConditionedModes(analysis, "chain_rule");
  const auto start = std::chrono::steady_clock::now();
  const int n = analysis.dimension;
  const int segments = analysis.diagnostics.segments;
  // One output interval: the chain rule needs only Φ(T) and dΦ(T)/dp (segmented as the analysis
  // was: every segment's G_s and dG_s/dp, N-7).
  const TransitionMatrixHistory history = integrateTransitionMatrix(system, integrator, 1, &parameters, nullptr, segments);

  ExponentSensitivity out;
  out.method = SensitivityMethod::ChainRule;
  out.parameters = parameters.names;
  out.d_exponent.resize(n, parameters.size());
  const ComplexMatrix& S = analysis.eigenvectors;
  // Rows: left eigenvectors, w_kᵀ s_k = 1, formed around a defective cluster's Jordan basis
  // (docs/models.md D-10): S⁻¹ itself is as inaccurate there as S is ill-conditioned.
  const AdaptedLeftEigenvectors left = adaptedLeftEigenvectors(analysis);
  const ComplexMatrix W = segments == 1 ? left.rows : ComplexMatrix();
  const auto clusters = repeatedMultiplierClusters(analysis);
  // Segmented: the roots z_k of the cyclic matrix C (blocks G_s) with eigenvectors X_k and dual
  // rows Y_k; dz = Y dC X, and dλ = (m/T) dz/z.
  const ComplexMatrix& X = analysis.cyclic_right;
  const ComplexMatrix& Y = analysis.cyclic_left;
  auto cyclicProduct = [&](const std::vector<Matrix>& blocks) {  // (block-cyclic matrix) · X
    ComplexMatrix product(n * segments, n);
    for (int s = 0; s < segments; ++s)
      product.middleRows(((s + 1) % segments) * n, n) = blocks[s].cast<Complex>() * X.middleRows(s * n, n);
    return product;
  };
  ComplexVector roots;
  if (segments > 1) roots = (Y * cyclicProduct(history.segment_transitions)).diagonal();
  for (int i = 0; i < parameters.size(); ++i) {
    ComplexMatrix projected;
    if (segments == 1) {
      // dλ = W dΦ(T) S / (TΛ), row k scaled by its own multiplier.
      projected = W * history.dphi_dp_end[i].cast<Complex>() * S;
      for (int k = 0; k < n; ++k) projected.row(k) /= analysis.period * analysis.modes[k].multiplier;
    } else {
      std::vector<Matrix> dG(segments);
      for (int s = 0; s < segments; ++s) dG[s] = history.segment_dphi_dp[s][i];
      projected = Y * cyclicProduct(dG);
      for (int k = 0; k < n; ++k) projected.row(k) *= double(segments) / (analysis.period * roots(k));
    }
    out.d_exponent.col(i) = projected.diagonal();
    for (const auto& cluster : clusters) {
      const int m = static_cast<int>(cluster.size());
      ComplexMatrix block(m, m);
      for (int a = 0; a < m; ++a)
        for (int b = 0; b < m; ++b) block(a, b) = projected(cluster[a], cluster[b]);
      applyDegenerateBlock(cluster, block, out.d_exponent, i);
    }
  }
  for (const auto& cluster : clusters) out.notes.push_back(degenerateClusterNote(cluster));
  markDefectiveRoots(analysis, out);
  noteLeftEigenvectorAccuracy(analysis, left, out);
  // A defective root whose chains' starts stay eigenvectors moves linearly: W_c dΦ(T)/dp [X T] on
  // the cluster's Jordan basis (docs/models.md D-9; the basis exists only unsegmented).
  out.rhs_evaluations += resolveDefectiveRoots(
      system, analysis, parameters,
      [&](const DefectiveJordanBasis& basis, int i) { return chainRuleDefectiveBlock(analysis, basis, history.dphi_dp_end[i]); },
      out);
  out.rhs_evaluations = history.rhs_evaluations + history.sensitivity_rhs_evaluations;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace rotorsens
