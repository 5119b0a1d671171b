#include "rotorsens/memoized_system.hpp"

#include <stdexcept>

namespace rotorsens {

void MemoizedSystem::setParameter(const std::string& name, double) {
  throw std::logic_error("MemoizedSystem is a read-only view: cannot set " + name);
}

void MemoizedSystem::systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                                             std::vector<Matrix>& dA) const {
  if (!has_selection_) selection_ = selected, has_selection_ = true;
  const bool memoized = selected == selection_;
  if (memoized) {
    const auto found = nodes_.find(psi);
    if (found != nodes_.end()) {
      A = found->second.A;
      dA = found->second.dA;
      ++recalled_;
      return;
    }
  }
  system_.systemMatrixDerivatives(psi, selected, A, dA);
  ++evaluations_;
  const std::size_t size = sizeof(double) * A.size() * (1 + dA.size());
  if (memoized && bytes_ + size <= capacity_bytes_) {
    nodes_.emplace(psi, Node{A, dA});
    bytes_ += size;
  }
}

}  // namespace rotorsens
