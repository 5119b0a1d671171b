#pragma once
/// \file types.hpp
/// Linear-algebra vocabulary shared by every rotorsens header.

#include <complex>
#include <stdexcept>
#include <string>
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
/// bytes whatever the directions in use, so evaluations with few directions use a small capacity
/// (AutoDiffSystem picks 8, 16 or 64): a 10×10 matrix of 64-capacity scalars is 52 kB, and the
/// allocator churn of such temporaries dominated the hover model's ∂A/∂p.
template <int Capacity>
using AutoDiffWith = Eigen::AutoDiffScalar<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, Capacity, 1>>;
using Gradient = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDerivativeDirections, 1>;
using AutoDiff = AutoDiffWith<kMaxDerivativeDirections>;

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
};

}  // namespace rotorsens
