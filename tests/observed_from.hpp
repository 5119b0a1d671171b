#pragma once
// For tests only: a periodic system seen from another azimuth, and with its smoothness hint
// overridden. A_s(ψ) = A(ψ + shift), so the Floquet eigenvectors of the observed system at ψ = 0
// are the original's at `shift` (up to scale); the hint selects how the adjoint integrates
// (docs/models.md N-5, N-6), never what it should get.

#include <cmath>
#include <memory>
#include <stdexcept>

#include "rotorsens/periodic_system.hpp"

namespace rotorsens::testing {

class ObservedFrom final : public PeriodicSystem {
 public:
  ObservedFrom(const PeriodicSystem& system, double shift, bool smooth)
      : system_(system), shift_(shift), smooth_(smooth) {}
  int dimension() const override { return system_.dimension(); }
  double period() const override { return system_.period(); }
  bool isTimeInvariant() const override { return false; }
  bool azimuthallySmooth() const override { return smooth_; }
  std::vector<std::string> stateNames() const override { return system_.stateNames(); }
  std::vector<std::string> parameterNames() const override { return system_.parameterNames(); }
  double parameter(const std::string& name) const override { return system_.parameter(name); }
  void setParameter(const std::string&, double) override { throw std::logic_error("not used"); }
  std::unique_ptr<PeriodicSystem> clone() const override {
    return std::make_unique<ObservedFrom>(system_, shift_, smooth_);
  }
  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override {
    system_.systemMatrix(std::fmod(psi + shift_, system_.period()), A);
  }
  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override {
    system_.systemMatrixDerivatives(std::fmod(psi + shift_, system_.period()), selected, A, dA);
  }

 private:
  const PeriodicSystem& system_;
  double shift_;
  bool smooth_;
};

}  // namespace rotorsens::testing
