#pragma once
/// \file types.hpp
/// Linear-algebra vocabulary shared by every rotorsens header.

#include <complex>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace rotorsens {

using Complex = std::complex<double>;
using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using ComplexVector = Eigen::VectorXcd;
using ComplexMatrix = Eigen::MatrixXcd;

template <class Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

/// Most derivative directions one AD evaluation carries (selected parameters; for the trim's
/// shooting, 9 trim unknowns plus the parameters). A fixed capacity keeps every intermediate's
/// gradient off the heap: 2.5–4.6× faster than a heap-allocated VectorXd gradient.
constexpr int kMaxDerivativeDirections = 64;

/// The automatic-differentiation scalar with room for `Capacity` directions: value plus a dense
/// gradient over the selected parameters, stored inline. Each scalar occupies 8·(Capacity + 2)
/// bytes whatever the directions in use. The library evaluates with FixedAutoDiff where the
/// directions fit one of its sizes and with AutoDiff (capacity 64) beyond them.
template <int Capacity>
using AutoDiffWith = Eigen::AutoDiffScalar<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, Capacity, 1>>;
using Gradient = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDerivativeDirections, 1>;
using AutoDiff = AutoDiffWith<kMaxDerivativeDirections>;

/// The automatic-differentiation scalar with exactly `Size` directions, fixed at compile time.
/// Its operations are unrolled and vectorized and copy no size field, with no per-operation
/// reconciliation of empty and non-empty gradients: 5–7× faster than AutoDiffWith<Size> on the
/// forward-flight blade equations. The price is that every constant carries `Size` zeros, so the
/// parameter-only part of a model is best computed once (models::BladeProperties) and the
/// size is chosen per call as the smallest of a few that holds the directions in use
/// (withFixedAutoDiff).
template <int Size>
using FixedAutoDiff = Eigen::AutoDiffScalar<Eigen::Matrix<double, Size, 1>>;

/// Calls body(FixedAutoDiff<N>{}) with the smallest N of `Sizes` (ascending) that holds
/// `directions`, or body(AutoDiff{}) beyond the largest.
template <class Body>
decltype(auto) withFixedAutoDiff(std::integer_sequence<int>, int, Body&& body) {
  return body(AutoDiff());
}
template <int First, int... Rest, class Body>
decltype(auto) withFixedAutoDiff(std::integer_sequence<int, First, Rest...>, int directions, Body&& body) {
  if (directions <= First) return body(FixedAutoDiff<First>());
  return withFixedAutoDiff(std::integer_sequence<int, Rest...>{}, directions, std::forward<Body>(body));
}
/// The default sizes 2, 4, 8, 16, 32.
template <class Body>
decltype(auto) withFixedAutoDiff(int directions, Body&& body) {
  return withFixedAutoDiff(std::integer_sequence<int, 2, 4, 8, 16, 32>{}, directions, std::forward<Body>(body));
}

/// The gradient of `Scalar` for `directions` directions in use: those directions first, zeros in
/// the rest of a fixed-size gradient.
template <class Scalar>
typename Scalar::DerType zeroGradient(int directions) {
  using Derivatives = typename Scalar::DerType;
  if constexpr (Derivatives::RowsAtCompileTime == Eigen::Dynamic) return Derivatives::Zero(directions);
  else return Derivatives::Zero();
}

/// Throws std::invalid_argument if `count` directions exceed kMaxDerivativeDirections.
void requireDerivativeCapacity(int count, const char* what);

constexpr double kPi = 3.141592653589793238462643383279502884;
constexpr double kTwoPi = 2.0 * kPi;

/// A parameter name that the model does not have.
class UnknownParameterError : public std::invalid_argument {
 public:
  UnknownParameterError(const std::string& name, const std::vector<std::string>& known);
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

/// An integrator (CVODES) failure: the flag name and where it happened.
class IntegrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  IntegrationError(const std::string& what, long evaluations) : std::runtime_error(what), rhs_evaluations(evaluations) {}
  long rhs_evaluations = 0;  ///< spent before the failure, where the thrower counted them
};

}  // namespace rotorsens
