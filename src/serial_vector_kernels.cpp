#include "serial_vector_kernels.hpp"

#include <cmath>

#include <Eigen/Core>

namespace rotorsens::cvodes {
namespace {

// The serial N_Vector's data as an Eigen array; every kernel below is an Eigen expression,
// compiled with the library's optimization (Debian 12's SUNDIALS is built without it: its serial
// loops keep every operand on the stack, about 20 instructions per entry, and were nearly half of
// a hover analysis's instructions, docs/models.md N-10).
using Array = Eigen::Map<Eigen::ArrayXd>;
Array data(N_Vector v) { return Array(NV_DATA_S(v), NV_LENGTH_S(v)); }

void linearSum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  data(z) = a * data(x) + b * data(y);
}
void constant(realtype c, N_Vector z) { data(z).setConstant(c); }
void product(N_Vector x, N_Vector y, N_Vector z) { data(z) = data(x) * data(y); }
void quotient(N_Vector x, N_Vector y, N_Vector z) { data(z) = data(x) / data(y); }
void scale(realtype c, N_Vector x, N_Vector z) { data(z) = c * data(x); }
void absolute(N_Vector x, N_Vector z) { data(z) = data(x).abs(); }
void inverse(N_Vector x, N_Vector z) { data(z) = data(x).inverse(); }
void addConstant(N_Vector x, realtype b, N_Vector z) { data(z) = data(x) + b; }
realtype dotProduct(N_Vector x, N_Vector y) { return (data(x) * data(y)).sum(); }
realtype maxNorm(N_Vector x) { return NV_LENGTH_S(x) > 0 ? data(x).abs().maxCoeff() : 0.0; }
realtype weightedSquareSum(N_Vector x, N_Vector w) { return (data(x) * data(w)).square().sum(); }
realtype weightedRmsNorm(N_Vector x, N_Vector w) {
  return std::sqrt(weightedSquareSum(x, w) / static_cast<realtype>(NV_LENGTH_S(x)));
}
realtype minimum(N_Vector x) { return data(x).minCoeff(); }
void compare(realtype c, N_Vector x, N_Vector z) { data(z) = (data(x).abs() >= c).cast<double>(); }
// z = 1/x where x ≠ 0; false if some x is 0 (those entries of z are left as they were).
booleantype inverseTest(N_Vector x, N_Vector z) {
  const Array in = data(x);
  Array out = data(z);
  bool no_zero = true;
  for (Eigen::Index k = 0; k < in.size(); ++k) {
    if (in[k] == 0.0) no_zero = false;
    else out[k] = 1.0 / in[k];
  }
  return no_zero ? SUNTRUE : SUNFALSE;
}

// z = Σ c_j X_j. X_0 may be z (SUNDIALS allows it), so X_0's term is formed first; the other X_j
// are distinct from z.
int linearCombination(int count, realtype* c, N_Vector* X, N_Vector z) {
  data(z) = c[0] * data(X[0]);
  for (int j = 1; j < count; ++j) data(z) += c[j] * data(X[j]);
  return 0;
}
// Z_j = a_j x + Y_j.
int scaleAddMulti(int count, realtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  for (int j = 0; j < count; ++j) data(Z[j]) = a[j] * data(x) + data(Y[j]);
  return 0;
}
int dotProductMulti(int count, N_Vector x, N_Vector* Y, realtype* d) {
  for (int j = 0; j < count; ++j) d[j] = dotProduct(x, Y[j]);
  return 0;
}
int linearSumArray(int count, realtype a, N_Vector* X, realtype b, N_Vector* Y, N_Vector* Z) {
  for (int j = 0; j < count; ++j) linearSum(a, X[j], b, Y[j], Z[j]);
  return 0;
}
int scaleArray(int count, realtype* c, N_Vector* X, N_Vector* Z) {
  for (int j = 0; j < count; ++j) scale(c[j], X[j], Z[j]);
  return 0;
}
int constantArray(int count, realtype c, N_Vector* Z) {
  for (int j = 0; j < count; ++j) constant(c, Z[j]);
  return 0;
}
int weightedRmsNormArray(int count, N_Vector* X, N_Vector* W, realtype* norms) {
  for (int j = 0; j < count; ++j) norms[j] = weightedRmsNorm(X[j], W[j]);
  return 0;
}
// Z_{j,i} = a_j X_i + Y_{j,i}.
int scaleAddMultiArray(int vectors, int sums, realtype* a, N_Vector* X, N_Vector** Y, N_Vector** Z) {
  for (int i = 0; i < vectors; ++i)
    for (int j = 0; j < sums; ++j) data(Z[j][i]) = a[j] * data(X[i]) + data(Y[j][i]);
  return 0;
}
// Z_i = Σ_j c_j X_{j,i}; X_{0,i} may be Z_i.
int linearCombinationArray(int vectors, int sums, realtype* c, N_Vector** X, N_Vector* Z) {
  for (int i = 0; i < vectors; ++i) {
    data(Z[i]) = c[0] * data(X[0][i]);
    for (int j = 1; j < sums; ++j) data(Z[i]) += c[j] * data(X[j][i]);
  }
  return 0;
}

}  // namespace

void useOptimizedKernels(N_Vector v) {
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = linearSum;
  ops->nvconst = constant;
  ops->nvprod = product;
  ops->nvdiv = quotient;
  ops->nvscale = scale;
  ops->nvabs = absolute;
  ops->nvinv = inverse;
  ops->nvaddconst = addConstant;
  ops->nvdotprod = dotProduct;
  ops->nvmaxnorm = maxNorm;
  ops->nvwrmsnorm = weightedRmsNorm;
  ops->nvmin = minimum;
  ops->nvcompare = compare;
  ops->nvinvtest = inverseTest;
  ops->nvlinearcombination = linearCombination;
  ops->nvscaleaddmulti = scaleAddMulti;
  ops->nvdotprodmulti = dotProductMulti;
  ops->nvlinearsumvectorarray = linearSumArray;
  ops->nvscalevectorarray = scaleArray;
  ops->nvconstvectorarray = constantArray;
  ops->nvwrmsnormvectorarray = weightedRmsNormArray;
  ops->nvscaleaddmultivectorarray = scaleAddMultiArray;
  ops->nvlinearcombinationvectorarray = linearCombinationArray;
  ops->nvdotprodlocal = dotProduct;
  ops->nvmaxnormlocal = maxNorm;
  ops->nvminlocal = minimum;
  ops->nvinvtestlocal = inverseTest;
  ops->nvwsqrsumlocal = weightedSquareSum;
}

}  // namespace rotorsens::cvodes
