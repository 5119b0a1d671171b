#include "rotorsens/transition_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cvodes_support.hpp"

namespace rotorsens {
namespace {

using namespace cvodes;

struct RhsData {
  const PeriodicSystem* system;
  const ParameterSelection* selection;
  int n;
  Matrix A;                  // for the state right-hand side
  Matrix A_sensitivity;      // A at dA_time, for the sensitivity right-hand side
  std::vector<Matrix> dA;
  double dA_time;            // ψ at which A_sensitivity and dA were last evaluated (NaN: never)
};

// dΦ/dψ = A(ψ) Φ, with Φ stored column-major in y (n² entries).
int transitionRhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* data = static_cast<RhsData*>(user);
  const int n = data->n;
  data->system->systemMatrix(t, data->A);
  Eigen::Map<const Matrix> phi(N_VGetArrayPointer(y), n, n);
  Eigen::Map<Matrix> dphi(N_VGetArrayPointer(ydot), n, n);
  dphi.noalias() = data->A * phi;
  return phi.allFinite() && data->A.allFinite() ? 0 : 1;  // recoverable: CVODES cuts the step
}

// Block-diagonal Jacobian I ⊗ A(ψ) for the Newton iteration of BDF.
int transitionJacobian(realtype t, N_Vector, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector,
                       N_Vector) {
  auto* data = static_cast<RhsData*>(user);
  const int n = data->n;
  data->system->systemMatrix(t, data->A);
  SUNMatZero(J);
  for (int block = 0; block < n; ++block)
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) SM_ELEMENT_D(J, block * n + r, block * n + c) = data->A(r, c);
  return 0;
}

// d(dΦ/dp_i)/dψ = A dΦ/dp_i + (∂A/∂p_i) Φ  (the augmented system, Lim & Chopra).
int sensitivityRhs(int count, realtype t, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot,
                   void* user, N_Vector, N_Vector) {
  auto* data = static_cast<RhsData*>(user);
  const int n = data->n;
  // CVODES calls this repeatedly at the same ψ (corrector iterations): the AD evaluation of
  // ∂A/∂p is the expensive part, so it is reused while ψ repeats.
  if (!(t == data->dA_time)) {
    data->system->systemMatrixDerivatives(t, data->selection->indices, data->A_sensitivity, data->dA);
    data->dA_time = t;
  }
  Eigen::Map<const Matrix> phi(N_VGetArrayPointer(y), n, n);
  for (int i = 0; i < count; ++i) {
    Eigen::Map<const Matrix> s(N_VGetArrayPointer(yS[i]), n, n);
    Eigen::Map<Matrix> ds(N_VGetArrayPointer(ySdot[i]), n, n);
    ds.noalias() = data->A_sensitivity * s;
    ds.noalias() += data->dA[i] * phi;
  }
  return 0;
}

}  // namespace

TransitionMatrixHistory integrateTransitionMatrix(const PeriodicSystem& system,
                                                  const IntegratorOptions& options, int intervals,
                                                  const ParameterSelection* sensitivities,
                                                  TransitionInterpolant* interpolant) {
  if (intervals < 1) throw std::invalid_argument("integrateTransitionMatrix: intervals < 1");
  const int n = system.dimension();
  const sunindextype size = static_cast<sunindextype>(n) * n;
  const double period = system.period();
  const bool bdf = options.method == IntegratorOptions::Method::Bdf;
  const int sensitivity_count = sensitivities ? sensitivities->size() : 0;

  ContextOwner context;
  VectorOwner y(size, context.ctx);
  Eigen::Map<Matrix>(N_VGetArrayPointer(y.v), n, n).setIdentity();

  RhsData data{&system, sensitivities, n, Matrix(n, n), Matrix(n, n), {}, std::nan("")};

  CvodeOwner cvode(bdf ? CV_BDF : CV_ADAMS, context.ctx);
  SolverOwner solver;
  LinearOwner linear;
  // Adams with fixed-point iteration, or BDF with Newton on the block-diagonal Jacobian.
  check(CVodeInit(cvode.mem, transitionRhs, 0.0, y.v), "CVodeInit");
  check(CVodeSetUserData(cvode.mem, &data), "CVodeSetUserData");
  check(CVodeSStolerances(cvode.mem, options.relative_tolerance, options.absolute_tolerance),
        "CVodeSStolerances");
  if (options.max_order > 0) check(CVodeSetMaxOrd(cvode.mem, options.max_order), "CVodeSetMaxOrd");
  if (bdf) {
    linear.J = SUNDenseMatrix(size, size, context.ctx);
    linear.ls = SUNLinSol_Dense(y.v, linear.J, context.ctx);
    check(CVodeSetLinearSolver(cvode.mem, linear.ls, linear.J), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(cvode.mem, transitionJacobian), "CVodeSetJacFn");
  } else {
    solver.nls = SUNNonlinSol_FixedPoint(y.v, 0, context.ctx);
    check(CVodeSetNonlinearSolver(cvode.mem, solver.nls), "CVodeSetNonlinearSolver");
  }
  check(CVodeSetStopTime(cvode.mem, period), "CVodeSetStopTime");

  std::unique_ptr<VectorArrayOwner> yS;
  SolverOwner sensitivity_solver;
  if (sensitivity_count > 0) {
    yS = std::make_unique<VectorArrayOwner>(sensitivity_count, y.v);
    for (int i = 0; i < sensitivity_count; ++i) N_VConst(0.0, yS->v[i]);
    check(CVodeSensInit(cvode.mem, sensitivity_count, CV_SIMULTANEOUS, sensitivityRhs, yS->v),
          "CVodeSensInit");
    std::vector<realtype> abstol(sensitivity_count, options.absolute_tolerance);
    check(CVodeSensSStolerances(cvode.mem, options.relative_tolerance, abstol.data()),
          "CVodeSensSStolerances");
    check(CVodeSetSensErrCon(cvode.mem, SUNTRUE), "CVodeSetSensErrCon");
    if (!bdf) {
      sensitivity_solver.nls = SUNNonlinSol_FixedPointSens(sensitivity_count + 1, y.v, 0, context.ctx);
      check(CVodeSetNonlinearSolverSensSim(cvode.mem, sensitivity_solver.nls),
            "CVodeSetNonlinearSolverSensSim");
    }
  }

  TransitionMatrixHistory history;
  history.azimuths.reserve(intervals + 1);
  history.phi.reserve(intervals + 1);
  history.azimuths.push_back(0.0);
  history.phi.push_back(Matrix::Identity(n, n));
  auto fail = [](int flag, double reached, double target) {
    std::ostringstream out;
    out << "CVODES failed integrating the transition matrix at psi = " << reached << " (target " << target
        << "): " << flagName(flag);
    throw IntegrationError(out.str());
  };
  auto sampleAzimuth = [&](int j) { return j == intervals ? period : period * j / intervals; };
  // Step by step (what CV_NORMAL does inside): the azimuths a step passed are sampled from its
  // polynomial (CVodeGetDky, as CV_NORMAL does), and with `interpolant` the polynomial is kept.
  if (interpolant) *interpolant = TransitionInterpolant(n);
  VectorOwner derivative(size, context.ctx);
  std::vector<Matrix> derivatives;
  long steps_since_sample = 0;  // CV_NORMAL's max_steps counts per output interval
  for (int j = 1; j <= intervals;) {
    realtype reached = 0.0;
    // tout only bounds the first step, as in CV_NORMAL: the same steps, the same samples.
    const int flag = CVode(cvode.mem, sampleAzimuth(j), y.v, &reached, CV_ONE_STEP);
    if (flag < 0) fail(flag, reached, sampleAzimuth(j));
    if (++steps_since_sample > options.max_steps) fail(CV_TOO_MUCH_WORK, reached, sampleAzimuth(j));
    // A step below the resolution of ψ (CVODES warns "t + h = t" and goes on) spans nothing.
    if (interpolant && (interpolant->steps() == 0 || reached > interpolant->end())) {
      realtype step = 0.0;
      int order = 0;
      check(CVodeGetLastStep(cvode.mem, &step), "CVodeGetLastStep");
      check(CVodeGetLastOrder(cvode.mem, &order), "CVodeGetLastOrder");
      derivatives.resize(order + 1);
      for (int k = 0; k <= order; ++k) {
        check(CVodeGetDky(cvode.mem, reached, k, derivative.v), "CVodeGetDky");
        derivatives[k] = Eigen::Map<Matrix>(N_VGetArrayPointer(derivative.v), n, n);
      }
      interpolant->appendStep(reached, step, derivatives);
    }
    // At the stop time CVODES returns ψ = T exactly (its t_n may be below by round-off).
    const bool at_end = flag == CV_TSTOP_RETURN;
    for (; j <= intervals && (at_end || sampleAzimuth(j) <= reached); ++j) {
      check(CVodeGetDky(cvode.mem, j == intervals ? reached : sampleAzimuth(j), 0, derivative.v), "CVodeGetDky");
      history.azimuths.push_back(sampleAzimuth(j));
      history.phi.emplace_back(Eigen::Map<Matrix>(N_VGetArrayPointer(derivative.v), n, n));
      steps_since_sample = 0;
    }
  }
  if (sensitivity_count > 0) {
    realtype reached = 0.0;
    check(CVodeGetSens(cvode.mem, &reached, yS->v), "CVodeGetSens");
    for (int i = 0; i < sensitivity_count; ++i)
      history.dphi_dp_end.emplace_back(Eigen::Map<Matrix>(N_VGetArrayPointer(yS->v[i]), n, n));
    long fS = 0, fe_sens = 0;
    CVodeGetSensNumRhsEvals(cvode.mem, &fS);
    CVodeGetNumRhsEvalsSens(cvode.mem, &fe_sens);
    history.sensitivity_rhs_evaluations = fS;
    history.rhs_evaluations += fe_sens;
  }
  long nfe = 0, nst = 0;
  CVodeGetNumRhsEvals(cvode.mem, &nfe);
  CVodeGetNumSteps(cvode.mem, &nst);
  history.rhs_evaluations += nfe;
  history.steps = nst;
  return history;
}

}  // namespace rotorsens
