#pragma once
/// \file autodiff_system.hpp
/// Turns a model written once, templated on the scalar, into a PeriodicSystem whose ∂A/∂p comes
/// from automatic differentiation (Eigen's AutoDiffScalar), never from hand derivation.
///
/// A model is a struct with
///   template <class S> struct Parameters { S ...; };            plain data, default values
///   template <class P, class F> static void visit(P& p, F&& f); calls f("name", p.field) per field
///   static constexpr int kDimension; static constexpr bool kTimeInvariant;
///   static std::vector<std::string> stateNames();
///   template <class S> static void systemMatrix(const S& psi, const Parameters<S>& p, MatrixX<S>& A);
///   static std::string modeLabel(const Vector& participation);     (optional via default)
///   static void participationCoordinates(double psi, Matrix& L);   (optional: labels measured in y = L(ψ)x)

#include <algorithm>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "rotorsens/periodic_system.hpp"

namespace rotorsens {

namespace detail {
template <class Model, class = void>
struct HasParticipationCoordinates : std::false_type {};
template <class Model>
struct HasParticipationCoordinates<
    Model, std::void_t<decltype(Model::participationCoordinates(0.0, std::declval<Matrix&>()))>> : std::true_type {};

template <class Model, class = void>
struct HasModeLabelNames : std::false_type {};
template <class Model>
struct HasModeLabelNames<Model, std::void_t<decltype(Model::modeLabelNames())>> : std::true_type {};
}  // namespace detail

template <class Model>
class AutoDiffSystem final : public PeriodicSystem {
 public:
  using Parameters = typename Model::template Parameters<double>;

  explicit AutoDiffSystem(Parameters parameters = Parameters{}) : parameters_(parameters) {}

  int dimension() const override { return Model::kDimension; }
  bool isTimeInvariant() const override { return Model::kTimeInvariant; }
  std::vector<std::string> stateNames() const override { return Model::stateNames(); }

  std::vector<std::string> parameterNames() const override {
    std::vector<std::string> names;
    Model::visit(parameters_, [&](const char* name, const double&) { names.emplace_back(name); });
    return names;
  }

  double parameter(const std::string& name) const override { return *fieldPointer(name); }
  void setParameter(const std::string& name, double value) override {
    *const_cast<double*>(fieldPointer(name)) = value;
  }

  std::unique_ptr<PeriodicSystem> clone() const override {
    return std::make_unique<AutoDiffSystem>(*this);
  }

  const Parameters& parameters() const { return parameters_; }
  Parameters& parameters() { return parameters_; }

  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override {
    MatrixX<double> a(Model::kDimension, Model::kDimension);
    Model::systemMatrix(psi, parameters_, a);
    A = a;
  }

  void systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                               std::vector<Matrix>& dA) const override {
    const int count = static_cast<int>(selected.size());
    requireDerivativeCapacity(count, "systemMatrixDerivatives");
    withFixedAutoDiff(count, [&](auto scalar) { derivativesWith<decltype(scalar)>(psi, selected, A, dA); });
  }

  bool participationCoordinates(double psi, Matrix& L) const override {
    if constexpr (detail::HasParticipationCoordinates<Model>::value) {
      Model::participationCoordinates(psi, L);
      return true;
    } else {
      return false;
    }
  }

  std::string modeLabel(const Vector& participation) const override {
    return Model::modeLabel(participation);
  }

  /// Model::modeLabelNames() where the model labels its modes itself, else the state names.
  std::vector<std::string> possibleModeLabels() const override {
    if constexpr (detail::HasModeLabelNames<Model>::value) return Model::modeLabelNames();
    else return PeriodicSystem::possibleModeLabels();
  }

 private:
  template <class Scalar>
  void derivativesWith(double psi, const std::vector<int>& selected, Matrix& A, std::vector<Matrix>& dA) const {
    const int n = Model::kDimension;
    const int count = static_cast<int>(selected.size());
    // Seed: every parameter carries a gradient of length `count`; the selected ones a unit vector.
    typename Model::template Parameters<Scalar> seeded;
    std::vector<Scalar*> targets;
    Model::visit(seeded, [&](const char*, Scalar& field) { targets.push_back(&field); });
    int index = 0;
    Model::visit(parameters_, [&](const char*, const double& value) {
      *targets[index] = Scalar(value, zeroGradient<Scalar>(count));
      ++index;
    });
    for (int j = 0; j < count; ++j) targets[selected[j]]->derivatives()(j) = 1.0;

    MatrixX<Scalar> a(n, n);
    Model::systemMatrix(Scalar(psi, zeroGradient<Scalar>(count)), seeded, a);

    A.resize(n, n);
    dA.assign(count, Matrix::Zero(n, n));
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) {
        A(r, c) = a(r, c).value();
        const auto& g = a(r, c).derivatives();
        // A constant entry carries an empty gradient.
        for (int j = 0; j < count && j < g.size(); ++j) dA[j](r, c) = g(j);
      }
  }

  const double* fieldPointer(const std::string& name) const {
    const double* found = nullptr;
    Model::visit(parameters_, [&](const char* field, const double& value) {
      if (name == field) found = &value;
    });
    if (!found) throw UnknownParameterError(name, parameterNames());
    return found;
  }

  Parameters parameters_;
};

/// First-order form of  M ẍ + C ẋ + K x = 0  with state (x, ẋ) (paper Eq. 34; ERRATA 7):
/// A = [[0, I], [−M⁻¹K, −M⁻¹C]]. Written for any scalar so AD flows through M⁻¹.
template <class S>
void secondOrderToFirstOrder(const MatrixX<S>& M, const MatrixX<S>& C, const MatrixX<S>& K,
                             MatrixX<S>& A) {
  const int dofs = static_cast<int>(M.rows());
  A.setZero(2 * dofs, 2 * dofs);
  const auto lu = M.partialPivLu();
  A.topRightCorner(dofs, dofs).setIdentity();
  A.bottomLeftCorner(dofs, dofs) = -lu.solve(K);
  A.bottomRightCorner(dofs, dofs) = -lu.solve(C);
}

/// The same for automatic-differentiation scalars, differentiating the solve by its rule instead
/// of taping it: with X = M⁻¹K, dX = M⁻¹(dK − dM X) per direction (likewise for C), one real LU
/// of M shared by the value and every direction. M, C and K themselves still come from the
/// model by AD; only the linear algebra's derivative is applied in closed form, which makes each
/// extra direction cost two small real solves instead of an AD-scalar LU.
template <class Derivatives>
void secondOrderToFirstOrder(const MatrixX<Eigen::AutoDiffScalar<Derivatives>>& M,
                             const MatrixX<Eigen::AutoDiffScalar<Derivatives>>& C,
                             const MatrixX<Eigen::AutoDiffScalar<Derivatives>>& K,
                             MatrixX<Eigen::AutoDiffScalar<Derivatives>>& A) {
  using Scalar = Eigen::AutoDiffScalar<Derivatives>;
  const int dofs = static_cast<int>(M.rows());
  Eigen::Index directions = 0;
  for (const auto* X : {&M, &C, &K})
    for (Eigen::Index i = 0; i < X->size(); ++i) directions = std::max(directions, (*X)(i).derivatives().size());
  auto value = [&](const MatrixX<Scalar>& X) {
    Matrix v(X.rows(), X.cols());
    for (Eigen::Index i = 0; i < X.size(); ++i) v(i) = X(i).value();
    return v;
  };
  auto derivative = [&](const MatrixX<Scalar>& X, Eigen::Index d) {
    Matrix v(X.rows(), X.cols());
    for (Eigen::Index i = 0; i < X.size(); ++i) v(i) = d < X(i).derivatives().size() ? X(i).derivatives()(d) : 0.0;
    return v;
  };
  const Matrix M0 = value(M);
  const Eigen::PartialPivLU<Matrix> lu(M0);
  const Matrix XK = lu.solve(value(K)), XC = lu.solve(value(C));
  std::vector<Matrix> dXK(directions), dXC(directions);
  for (Eigen::Index d = 0; d < directions; ++d) {
    const Matrix dM = derivative(M, d);
    dXK[d] = lu.solve(derivative(K, d) - dM * XK);
    dXC[d] = lu.solve(derivative(C, d) - dM * XC);
  }
  A.setZero(2 * dofs, 2 * dofs);
  A.topRightCorner(dofs, dofs).setIdentity();
  for (int c = 0; c < dofs; ++c)
    for (int r = 0; r < dofs; ++r) {
      Derivatives gK = zeroGradient<Scalar>(int(directions)), gC = zeroGradient<Scalar>(int(directions));
      for (Eigen::Index d = 0; d < directions; ++d) gK(d) = -dXK[d](r, c), gC(d) = -dXC[d](r, c);
      A(dofs + r, c) = Scalar(-XK(r, c), gK);
      A(dofs + r, dofs + c) = Scalar(-XC(r, c), gC);
    }
}

}  // namespace rotorsens
