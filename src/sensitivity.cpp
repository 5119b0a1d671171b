#include "rotorsens/sensitivity.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rotorsens {

const char* methodName(SensitivityMethod method) {
  switch (method) {
    case SensitivityMethod::Adjoint: return "adjoint";
    case SensitivityMethod::ChainRule: return "chain_rule";
    case SensitivityMethod::FiniteDifference: return "finite_difference";
  }
  return "?";
}

bool parseMethod(const std::string& name, SensitivityMethod* method) {
  for (auto m : {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule,
                 SensitivityMethod::FiniteDifference})
    if (name == methodName(m)) {
      *method = m;
      return true;
    }
  return false;
}

std::vector<std::vector<int>> repeatedMultiplierClusters(const FloquetAnalysis& analysis) {
  const int n = static_cast<int>(analysis.modes.size());
  std::vector<int> group(n);
  for (int k = 0; k < n; ++k) group[k] = k;
  auto root = [&](int k) {
    while (group[k] != k) k = group[k] = group[group[k]];
    return k;
  };
  for (const auto& pair : analysis.locked_pairs) group[root(pair.first)] = root(pair.second);
  std::vector<std::vector<int>> clusters;
  for (int r = 0; r < n; ++r) {
    std::vector<int> members;
    for (int k = 0; k < n; ++k)
      if (root(k) == r) members.push_back(k);
    if (members.size() > 1) clusters.push_back(members);
  }
  return clusters;
}

void applyDegenerateBlock(const std::vector<int>& cluster, const ComplexMatrix& block,
                          ComplexMatrix& d_exponent, int parameter) {
  const int m = static_cast<int>(cluster.size());
  const Eigen::ComplexEigenSolver<ComplexMatrix> solver(block, false);
  if (solver.info() != Eigen::Success) {
    // Eigen leaves the eigenvalues uninitialised when its Schur iteration fails (a block with
    // non-finite or overflowing entries): no derivative, rather than whatever the memory held.
    for (int a = 0; a < m; ++a) d_exponent(cluster[a], parameter) = Complex(NAN, NAN);
    return;
  }
  const ComplexVector split = solver.eigenvalues();
  std::vector<bool> used(m, false);
  for (int a = 0; a < m; ++a) {
    const Complex guess = block(a, a);
    int best = -1;
    for (int b = 0; b < m; ++b)
      if (!used[b] && (best < 0 || std::abs(split(b) - guess) < std::abs(split(best) - guess))) best = b;
    used[best] = true;
    d_exponent(cluster[a], parameter) = split(best);
  }
}

std::string degenerateClusterNote(const std::vector<int>& cluster) {
  std::ostringstream note;
  note << "modes";
  for (int k : cluster) note << ' ' << k;
  note << " have a repeated multiplier: their derivatives are the eigenvalues of the perturbation "
          "restricted to that eigenspace (directional derivatives of the split roots)";
  return note.str();
}

}  // namespace rotorsens
