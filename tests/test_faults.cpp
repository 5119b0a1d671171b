// Numerical faults are detected and reported with a reason, never passed on as numbers.

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include <sys/resource.h>

#include "rotorsens/allocator_tuning.hpp"

#include "rotorsens/model_registry.hpp"

#include "rotorsens/analysis.hpp"
#include "rotorsens/io/result_json.hpp"

namespace rotorsens {
namespace {

// A 2-state system whose A(ψ) turns NaN after ψ = 1, or a defective (Jordan) constant block, or a
// constant system with distinct roots whose ∂A/∂p is NaN.
class FaultySystem final : public PeriodicSystem {
 public:
  enum class Fault { NotANumber, Defective, DerivativeNotANumber };
  explicit FaultySystem(Fault fault) : fault_(fault) {}
  int dimension() const override { return 2; }
  bool isTimeInvariant() const override { return fault_ != Fault::NotANumber; }
  std::vector<std::string> stateNames() const override { return {"x", "x_dot"}; }
  std::vector<std::string> parameterNames() const override { return {"p"}; }
  double parameter(const std::string&) const override { return p_; }
  void setParameter(const std::string&, double v) override { p_ = v; }
  std::unique_ptr<PeriodicSystem> clone() const override { return std::make_unique<FaultySystem>(*this); }
  void systemMatrix(double psi, Eigen::Ref<Matrix> A) const override {
    A << -0.1 * p_, 1.0, 0.0, -0.1 * p_;  // a Jordan block: repeated, defective root −0.1p
    if (fault_ == Fault::NotANumber && psi > 1.0) A(1, 0) = std::nan("");
    if (fault_ == Fault::DerivativeNotANumber) A(1, 1) = -0.2 * p_;
  }
  void systemMatrixDerivatives(double psi, const std::vector<int>&, Matrix& A, std::vector<Matrix>& dA) const override {
    A.resize(2, 2);
    systemMatrix(psi, A);
    dA.assign(1, (Matrix(2, 2) << -0.1, 0, 0, -0.1).finished());
    if (fault_ == Fault::DerivativeNotANumber) dA[0](1, 1) = std::nan("");
  }

 private:
  Fault fault_;
  double p_ = 1.0;
};

TEST(Faults, NaNInTheRightHandSideIsAnIntegrationErrorWithItsReason) {
  const FaultySystem system(FaultySystem::Fault::NotANumber);
  try {
    analyzeFloquet(system);
    FAIL() << "no error";
  } catch (const IntegrationError& error) {
    EXPECT_NE(std::string(error.what()).find("CV_"), std::string::npos) << error.what();
  }
}

TEST(Faults, DefectiveMonodromyIsReportedAsIllConditionedAndRepeated) {
  const FaultySystem system(FaultySystem::Fault::Defective);
  const FloquetAnalysis analysis = analyzeFloquet(system);
  EXPECT_GT(analysis.diagnostics.max_condition_number, 1e5);  // a Jordan block: eigenvectors nearly parallel
  ASSERT_FALSE(analysis.locked_pairs.empty());                // the repeated root is flagged
  AnalysisRequest request;
  request.parameters = {"p"};
  request.methods = {SensitivityMethod::Adjoint};
  request.eigenvector_derivatives = true;
  const AnalysisReport report = runAnalysis(system, request);
  ASSERT_TRUE(report.methods[0].ok);
  for (size_t k = 0; k < 2; ++k) EXPECT_FALSE(report.methods[0].eigenvectors.available[k]);
  // Nothing non-finite reaches the result as a number: every number in it is finite.
  const io::Json json = io::analysisResultJson("faulty", system, report, request, true);
  std::function<void(const io::Json&)> check = [&](const io::Json& node) {
    if (node.is_number()) EXPECT_TRUE(std::isfinite(node.get<double>()));
    if (node.is_structured())
      for (const auto& child : node) check(child);
  };
  check(json);
  EXPECT_TRUE(json["floquet"]["diagnostics"]["max_condition_number"].is_number());
}

TEST(Faults, AMethodThatFailsIsReportedWhileTheOthersAreKept) {
  // The chain rule integrates with a step limit that its augmented system exceeds; the adjoint,
  // which needs no extra integration, still delivers.
  FaultySystem system(FaultySystem::Fault::Defective);
  AnalysisRequest request;
  request.parameters = {"p"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule};
  request.floquet.integrator.max_steps = 40;
  request.floquet.azimuth_steps = 1024;  // short output intervals: the base analysis fits the limit
  const AnalysisReport report = runAnalysis(system, request);
  ASSERT_EQ(report.methods.size(), 2u);
  EXPECT_TRUE(report.methods[0].ok);
  EXPECT_FALSE(report.methods[1].ok);
  EXPECT_NE(report.methods[1].error.find("CV_TOO_MUCH_WORK"), std::string::npos) << report.methods[1].error;
}

// A NaN derivative of a root that has one (not a defective root) fails its method: it is never
// written as a successful result with nulls.
TEST(Faults, ANonFiniteDerivativeFailsItsMethod) {
  const FaultySystem system(FaultySystem::Fault::DerivativeNotANumber);
  AnalysisRequest request;
  request.parameters = {"p"};
  request.methods = {SensitivityMethod::Adjoint};
  const AnalysisReport report = runAnalysis(system, request);
  ASSERT_EQ(report.methods.size(), 1u);
  EXPECT_FALSE(report.methods[0].ok);
  EXPECT_NE(report.methods[0].error.find("non-finite derivative"), std::string::npos) << report.methods[0].error;
}

TEST(Faults, NearlyRepeatedMultiplierIsFlaggedAndItsDerivativesStayExact) {
  // Two uncoupled oscillators whose roots differ by ~1e-10: the multiplier is repeated to within
  // the lock tolerance. Eq. 27a would divide by λ₁ − λ₂; the pair is flagged, the eigenvector
  // derivatives are reported unavailable with the reason, and the exponent derivatives (degenerate
  // perturbation theory) equal the closed form d/dω(−ζω + iω√(1−ζ²)) = −ζ + i√(1−ζ²).
  auto system = makePeriodicModel("constant_oscillators");
  const double zeta = 0.05;
  for (auto [name, value] : {std::pair{"frequency_1", 1.0}, {"frequency_2", 1.0 + 1e-10}, {"damping_1", zeta},
                             {"damping_2", zeta}, {"coupling", 0.0}})
    system->setParameter(name, value);
  AnalysisRequest request;
  request.floquet.azimuth_steps = 32;
  request.parameters = {"frequency_1", "frequency_2"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::ChainRule};
  request.eigenvector_derivatives = true;
  const AnalysisReport report = runAnalysis(*system, request);
  ASSERT_FALSE(report.floquet.locked_pairs.empty());
  const Complex closed_form(-zeta, std::sqrt(1 - zeta * zeta));
  for (const auto& method : report.methods) {
    ASSERT_TRUE(method.ok) << methodName(method.method) << ": " << method.error;
    for (size_t k = 0; k < report.floquet.modes.size(); ++k) {
      const auto& mode = report.floquet.modes[k];
      const int own = mode.label == "oscillator 1" ? 0 : 1;
      const Complex expected = mode.exponent.imag() > 0 ? closed_form : std::conj(closed_form);
      EXPECT_LE(std::abs(method.exponents.d_exponent(k, own) - expected), 1e-6) << methodName(method.method) << " mode " << k;
      EXPECT_LE(std::abs(method.exponents.d_exponent(k, 1 - own)), 1e-6) << methodName(method.method) << " mode " << k;
    }
  }
  const auto& eigenvectors = report.methods[0].eigenvectors;
  for (size_t k = 0; k < report.floquet.modes.size(); ++k) {
    EXPECT_FALSE(eigenvectors.available[k]);
    EXPECT_NE(eigenvectors.unavailable_reason[k].find("repeated root"), std::string::npos) << eigenvectors.unavailable_reason[k];
  }
}

TEST(Faults, FiniteDifferencesOfARepeatedRootsEigenvectorsAreUnavailableAsTheAdjointSays) {
  // The rotating hover rotor at ν_β = 1: the blades' flap roots are a triple multiplier each side,
  // the body roots a defective repeated zero. Their eigenvectors are a basis of an eigenspace that
  // the eigensolver chooses afresh at p ± h, and finite differences wrote (u(p+h) − u(p−h))/2h as
  // dU/dp: up to 3e8 for ν_β, where the adjoint reports them unavailable. The two methods must
  // agree mode by mode on which eigenvectors have a derivative, and the others stay numbers.
  auto system = makePeriodicModel("rotor_body_hover");
  system->setParameter("nu_beta", 1.0);
  AnalysisRequest request;
  request.floquet.azimuth_steps = 64;
  request.parameters = {"lock_number", "nu_beta"};
  request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::FiniteDifference};
  request.eigenvector_derivatives = true;
  const AnalysisReport report = runAnalysis(*system, request);
  ASSERT_EQ(report.methods.size(), 2u);
  ASSERT_TRUE(report.methods[0].ok) << report.methods[0].error;
  ASSERT_TRUE(report.methods[1].ok) << report.methods[1].error;
  const auto& adjoint = report.methods[0].eigenvectors;
  const auto& fd = report.methods[1].eigenvectors;
  const int n = static_cast<int>(report.floquet.modes.size());
  ASSERT_FALSE(report.floquet.locked_pairs.empty());
  int unavailable = 0;
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(fd.available[k], adjoint.available[k]) << "mode " << k << ": " << fd.unavailable_reason[k];
    if (fd.available[k]) continue;
    ++unavailable;
    EXPECT_FALSE(fd.unavailable_reason[k].empty()) << "mode " << k;
    for (size_t i = 0; i < fd.dU.size(); ++i)
      EXPECT_FALSE(fd.dU[i][0].col(k).allFinite()) << "mode " << k << " is no number";
  }
  EXPECT_EQ(unavailable, n);  // every root of this rotor is repeated at ν_β = 1
  // Away from the repeated roots (ν_β = 1.1) every eigenvector has its derivative by both methods.
  system->setParameter("nu_beta", 1.1);
  const AnalysisReport regular = runAnalysis(*system, request);
  ASSERT_TRUE(regular.methods[1].ok) << regular.methods[1].error;
  for (int k = 0; k < n; ++k)
    EXPECT_EQ(regular.methods[1].eigenvectors.available[k], regular.methods[0].eigenvectors.available[k]) << "mode " << k;
}

TEST(AllocatorTuning, FreedMemoryIsKeptAndReusedWithoutPageFaults) {
  // What the programs set at start-up (allocator_tuning.hpp): a block freed and allocated again,
  // as every Floquet analysis does with its modal matrices, must not be faulted in again.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "a sanitizer replaces the C library's allocator";
#endif
  retainFreedMemory();
  auto churn = [] {
    // Like U(ψ_j), V(ψ_j): many small matrices (below any mmap threshold), 0.8 MB in all.
    for (int round = 0; round < 40; ++round) {
      std::vector<std::vector<double>> blocks(400, std::vector<double>(256, 1.0));
      volatile double sink = blocks[123][45];
      (void)sink;
    }
  };
  churn();  // the first round may grow the heap
  rusage before{}, after{};
  getrusage(RUSAGE_SELF, &before);
  churn();
  getrusage(RUSAGE_SELF, &after);
  EXPECT_LT(after.ru_minflt - before.ru_minflt, 200) << "freed memory went back to the kernel";
}

}  // namespace
}  // namespace rotorsens
