// The optimized serial-vector kernels that CVODES integrates with (docs/models.md N-10) against
// SUNDIALS's own serial implementations of the same operations, including the in-place calls
// CVODES makes (z = x, z = X_0).

#include <functional>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "serial_vector_kernels.hpp"

namespace rotorsens {
namespace {

constexpr sunindextype kLength = 37;  // not a multiple of any SIMD width

class VectorKernels : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(SUNContext_Create(nullptr, &ctx_), 0); }
  void TearDown() override {
    for (N_Vector v : owned_) N_VDestroy(v);
    SUNContext_Free(&ctx_);
  }
  // A pair of vectors with the same random entries: `fast` with the optimized kernels, `reference`
  // with SUNDIALS's serial ones.
  struct Pair {
    N_Vector fast, reference;
  };
  Pair pair(double low = -2.0, double high = 2.0) {
    Pair p{N_VNew_Serial(kLength, ctx_), N_VNew_Serial(kLength, ctx_)};
    cvodes::useOptimizedKernels(p.fast);
    std::uniform_real_distribution<double> entry(low, high);
    for (sunindextype i = 0; i < kLength; ++i) NV_Ith_S(p.fast, i) = NV_Ith_S(p.reference, i) = entry(random_);
    owned_.push_back(p.fast);
    owned_.push_back(p.reference);
    return p;
  }
  static void expectEqual(const Pair& p) {
    for (sunindextype i = 0; i < kLength; ++i)
      EXPECT_NEAR(NV_Ith_S(p.fast, i), NV_Ith_S(p.reference, i), 1e-14 * (1.0 + std::abs(NV_Ith_S(p.reference, i))))
          << "entry " << i;
  }

  SUNContext ctx_ = nullptr;
  std::mt19937 random_{20261213};
  std::vector<N_Vector> owned_;
};

TEST_F(VectorKernels, ElementwiseOperationsEqualTheSerialOnesInAndOutOfPlace) {
  Pair x = pair(), y = pair(0.5, 3.0), z = pair();
  N_VLinearSum(0.7, x.fast, -1.3, y.fast, z.fast);
  N_VLinearSum_Serial(0.7, x.reference, -1.3, y.reference, z.reference);
  expectEqual(z);
  N_VLinearSum(1.0, z.fast, 2.5, y.fast, z.fast);  // in place, as CVODES's corrector updates
  N_VLinearSum_Serial(1.0, z.reference, 2.5, y.reference, z.reference);
  expectEqual(z);
  N_VProd(x.fast, y.fast, z.fast);
  N_VProd_Serial(x.reference, y.reference, z.reference);
  expectEqual(z);
  N_VDiv(x.fast, y.fast, z.fast);
  N_VDiv_Serial(x.reference, y.reference, z.reference);
  expectEqual(z);
  N_VScale(-0.25, z.fast, z.fast);
  N_VScale_Serial(-0.25, z.reference, z.reference);
  expectEqual(z);
  N_VAbs(x.fast, z.fast);
  N_VAbs_Serial(x.reference, z.reference);
  expectEqual(z);
  N_VInv(y.fast, z.fast);
  N_VInv_Serial(y.reference, z.reference);
  expectEqual(z);
  N_VAddConst(x.fast, 4.5, z.fast);
  N_VAddConst_Serial(x.reference, 4.5, z.reference);
  expectEqual(z);
  N_VCompare(1.0, x.fast, z.fast);
  N_VCompare_Serial(1.0, x.reference, z.reference);
  expectEqual(z);
  N_VConst(3.25, z.fast);
  N_VConst_Serial(3.25, z.reference);
  expectEqual(z);
}

TEST_F(VectorKernels, ReductionsEqualTheSerialOnes) {
  Pair x = pair(), w = pair(0.1, 1.0);
  const auto near = [](double a, double b) { EXPECT_NEAR(a, b, 1e-13 * std::abs(b)); };
  near(N_VDotProd(x.fast, w.fast), N_VDotProd_Serial(x.reference, w.reference));
  near(N_VMaxNorm(x.fast), N_VMaxNorm_Serial(x.reference));
  near(N_VWrmsNorm(x.fast, w.fast), N_VWrmsNorm_Serial(x.reference, w.reference));
  near(N_VWSqrSumLocal(x.fast, w.fast), N_VWSqrSumLocal_Serial(x.reference, w.reference));
  near(N_VMin(x.fast), N_VMin_Serial(x.reference));
  EXPECT_LT(N_VMin(x.fast), 0.0);  // the entries span both signs: a wrong reduction would show
}

TEST_F(VectorKernels, InverseTestReportsAZeroAndInvertsTheRest) {
  Pair x = pair(0.5, 2.0), z = pair();
  EXPECT_EQ(N_VInvTest(x.fast, z.fast), N_VInvTest_Serial(x.reference, z.reference));
  expectEqual(z);
  NV_Ith_S(x.fast, 5) = NV_Ith_S(x.reference, 5) = 0.0;
  const booleantype fast = N_VInvTest(x.fast, z.fast), reference = N_VInvTest_Serial(x.reference, z.reference);
  EXPECT_EQ(fast, SUNFALSE);
  EXPECT_EQ(fast, reference);
  expectEqual(z);
}

// The fused and vector-array operations, which the serial vector leaves to SUNDIALS's fallbacks
// (loops of LinearSum and Scale) unless enabled; the reference enables SUNDIALS's own.
TEST_F(VectorKernels, FusedAndArrayOperationsEqualTheSerialOnes) {
  constexpr int count = 4;
  std::vector<Pair> X, Y, Z;
  for (int j = 0; j < count; ++j) X.push_back(pair()), Y.push_back(pair()), Z.push_back(pair());
  for (const auto* set : {&X, &Y, &Z})
    for (const Pair& p : *set) ASSERT_EQ(N_VEnableFusedOps_Serial(p.reference, SUNTRUE), 0);
  auto fast = [](const std::vector<Pair>& v) {
    std::vector<N_Vector> out;
    for (const Pair& p : v) out.push_back(p.fast);
    return out;
  };
  auto reference = [](const std::vector<Pair>& v) {
    std::vector<N_Vector> out;
    for (const Pair& p : v) out.push_back(p.reference);
    return out;
  };
  std::vector<realtype> c = {0.5, -1.25, 2.0, 0.125};
  auto Xf = fast(X), Xr = reference(X), Yf = fast(Y), Yr = reference(Y), Zf = fast(Z), Zr = reference(Z);

  // z = Σ c_j X_j, into a distinct z and in place (z = X_0).
  ASSERT_EQ(N_VLinearCombination(count, c.data(), Xf.data(), Zf[0]), 0);
  ASSERT_EQ(N_VLinearCombination_Serial(count, c.data(), Xr.data(), Zr[0]), 0);
  expectEqual(Z[0]);
  ASSERT_EQ(N_VLinearCombination(count, c.data(), Xf.data(), Xf[0]), 0);
  ASSERT_EQ(N_VLinearCombination_Serial(count, c.data(), Xr.data(), Xr[0]), 0);
  expectEqual(X[0]);
  // Z_j = c_j x + Y_j, and in place (Z = Y).
  ASSERT_EQ(N_VScaleAddMulti(count, c.data(), X[1].fast, Yf.data(), Zf.data()), 0);
  ASSERT_EQ(N_VScaleAddMulti_Serial(count, c.data(), X[1].reference, Yr.data(), Zr.data()), 0);
  for (const Pair& p : Z) expectEqual(p);
  ASSERT_EQ(N_VScaleAddMulti(count, c.data(), X[1].fast, Yf.data(), Yf.data()), 0);
  ASSERT_EQ(N_VScaleAddMulti_Serial(count, c.data(), X[1].reference, Yr.data(), Yr.data()), 0);
  for (const Pair& p : Y) expectEqual(p);
  std::vector<realtype> dots_fast(count), dots_reference(count);
  ASSERT_EQ(N_VDotProdMulti(count, X[2].fast, Yf.data(), dots_fast.data()), 0);
  ASSERT_EQ(N_VDotProdMulti_Serial(count, X[2].reference, Yr.data(), dots_reference.data()), 0);
  for (int j = 0; j < count; ++j) EXPECT_NEAR(dots_fast[j], dots_reference[j], 1e-13 * std::abs(dots_reference[j]));

  ASSERT_EQ(N_VLinearSumVectorArray(count, 0.3, Xf.data(), -0.7, Yf.data(), Zf.data()), 0);
  ASSERT_EQ(N_VLinearSumVectorArray_Serial(count, 0.3, Xr.data(), -0.7, Yr.data(), Zr.data()), 0);
  for (const Pair& p : Z) expectEqual(p);
  ASSERT_EQ(N_VScaleVectorArray(count, c.data(), Zf.data(), Zf.data()), 0);
  ASSERT_EQ(N_VScaleVectorArray_Serial(count, c.data(), Zr.data(), Zr.data()), 0);
  for (const Pair& p : Z) expectEqual(p);
  std::vector<realtype> norms_fast(count), norms_reference(count);
  ASSERT_EQ(N_VWrmsNormVectorArray(count, Xf.data(), Yf.data(), norms_fast.data()), 0);
  ASSERT_EQ(N_VWrmsNormVectorArray_Serial(count, Xr.data(), Yr.data(), norms_reference.data()), 0);
  for (int j = 0; j < count; ++j) EXPECT_NEAR(norms_fast[j], norms_reference[j], 1e-13 * norms_reference[j]);

  // Z_{j,i} = a_j X_i + Y_{j,i} (two sums over two vectors), and Z_i = Σ_j c_j X_{j,i} in place.
  N_Vector* Yf2[2] = {&Yf[0], &Yf[2]};
  N_Vector* Yr2[2] = {&Yr[0], &Yr[2]};
  N_Vector* Zf2[2] = {&Zf[0], &Zf[2]};
  N_Vector* Zr2[2] = {&Zr[0], &Zr[2]};
  ASSERT_EQ(N_VScaleAddMultiVectorArray(2, 2, c.data(), Xf.data(), Yf2, Zf2), 0);
  ASSERT_EQ(N_VScaleAddMultiVectorArray_Serial(2, 2, c.data(), Xr.data(), Yr2, Zr2), 0);
  for (const Pair& p : Z) expectEqual(p);
  N_Vector* Xf2[2] = {&Zf[0], &Xf[2]};
  N_Vector* Xr2[2] = {&Zr[0], &Xr[2]};
  ASSERT_EQ(N_VLinearCombinationVectorArray(2, 2, c.data(), Xf2, Zf.data()), 0);
  ASSERT_EQ(N_VLinearCombinationVectorArray_Serial(2, 2, c.data(), Xr2, Zr.data()), 0);
  for (const Pair& p : Z) expectEqual(p);
}

TEST_F(VectorKernels, ClonesKeepTheOptimizedKernels) {
  Pair x = pair();
  N_Vector clone = N_VClone(x.fast);
  owned_.push_back(clone);
  EXPECT_EQ(clone->ops->nvlinearsum, x.fast->ops->nvlinearsum);
  EXPECT_NE(clone->ops->nvlinearsum, x.reference->ops->nvlinearsum);
  EXPECT_NE(clone->ops->nvlinearcombination, nullptr);
}

}  // namespace
}  // namespace rotorsens
