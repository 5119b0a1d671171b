#pragma once
/// \file memoized_system.hpp
/// A read-only view of a PeriodicSystem that remembers A(ψ) and ∂A/∂p at every azimuth it has
/// evaluated them at, for one parameter selection. Eq. 24 and the eigenvector derivatives
/// evaluate ∂A/∂p at the same nodes (the same trapezoid samples, or adaptive panels that refine
/// at the same features: on the forward-flight blade most nodes of the eigenvector derivatives are
/// Eq. 24's, docs/models.md N-6), and on the trimmed blade each evaluation is a nested AD pass;
/// the second method then pays only for the nodes the first did not have. The memory is bounded: past `capacity_bytes` new nodes
/// are evaluated but not kept.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rotorsens/periodic_system.hpp"

namespace rotorsens {

class MemoizedSystem final : public PeriodicSystem {
 public:
  explicit MemoizedSystem(const PeriodicSystem& system, std::size_t capacity_bytes = std::size_t(256) << 20)
      : system_(system), capacity_bytes_(capacity_bytes) {}

  int dimension() const override { return system_.dimension(); }
  double period() const override { return system_.period(); }
  bool isTimeInvariant() const override { return system_.isTimeInvariant(); }
  bool azimuthallySmooth() const override { return system_.azimuthallySmooth(); }
  std::vector<IntegrandFeature> integrandFeatures() const override { return system_.integrandFeatures(); }
  std::vector<std::string> stateNames() const override { return system_.stateNames(); }
  std::vector<std::string> parameterNames() const override { return system_.parameterNames(); }
  double parameter(const std::string& name) const override { return system_.parameter(name); }
  /// Throws std::logic_error: the view is read-only (a changed parameter would void the memory).
  void setParameter(const std::string& name, double value) override;
  double parameterScale(const std::string& name) const override { return system_.parameterScale(name); }
  double definitionAccuracy() const override { return system_.definitionAccuracy(); }
  /// A copy of the underlying system (copies are perturbed, so they are not memoized).
  std::unique_ptr<PeriodicSystem> clone() const override { return system_.clone(); }
  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override { system_.systemMatrix(psi, A); }
  /// Remembered for the first selection it is called with, keyed by the exact azimuth.
  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override;
  bool participationCoordinates(double psi, Matrix& L) const override {
    return system_.participationCoordinates(psi, L);
  }
  std::string modeLabel(const Vector& participation) const override { return system_.modeLabel(participation); }
  std::vector<std::string> modeLabels(const std::vector<Vector>& participations,
                                      const std::vector<int>& partner) const override {
    return system_.modeLabels(participations, partner);
  }
  std::vector<int> labelStates(const std::string& label) const override { return system_.labelStates(label); }
  std::vector<std::string> possibleModeLabels() const override { return system_.possibleModeLabels(); }
  std::vector<std::string> modelNotes() const override { return system_.modelNotes(); }

  long evaluations() const { return evaluations_; }  ///< calls passed on to the underlying system
  long recalled() const { return recalled_; }        ///< calls answered from memory

 private:
  struct Node {
    Matrix A;
    std::vector<Matrix> dA;
  };
  const PeriodicSystem& system_;
  std::size_t capacity_bytes_;
  mutable std::vector<int> selection_;
  mutable bool has_selection_ = false;
  mutable std::map<double, Node> nodes_;
  mutable std::size_t bytes_ = 0;
  mutable long evaluations_ = 0, recalled_ = 0;
};

}  // namespace rotorsens
