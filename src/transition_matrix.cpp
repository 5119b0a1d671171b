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


// One CVODES integration of Φ(ψ, t0), Φ(t0, t0) = I, to t1, sampled at `samples` (increasing, in
// [t0, t1]; a sample at t0 is I); with `sensitivities`, also dΦ(t1, t0)/dp.
struct SegmentIntegration {
  std::vector<Matrix> phi;          // at the samples
  Matrix end;                       // Φ(t1, t0)
  std::vector<Matrix> dphi_dp_end;  // dΦ(t1, t0)/dp_i
  long rhs_evaluations = 0, sensitivity_rhs_evaluations = 0, steps = 0;
};

SegmentIntegration integrateSegment(const PeriodicSystem& system, const IntegratorOptions& options, double t0,
                                    double t1, const std::vector<double>& samples,
                                    const ParameterSelection* sensitivities, TransitionInterpolant* interpolant,
                                    int segment) {
  const int n = system.dimension();
  const sunindextype size = static_cast<sunindextype>(n) * n;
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
  check(CVodeInit(cvode.mem, transitionRhs, t0, y.v), "CVodeInit");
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
  check(CVodeSetStopTime(cvode.mem, t1), "CVodeSetStopTime");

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

  SegmentIntegration out;
  // The output azimuths after t0, ending with t1 (Φ(t1, t0) is always wanted).
  std::vector<double> targets;
  for (double psi : samples) {
    if (psi > t0) targets.push_back(psi);
    else out.phi.push_back(Matrix::Identity(n, n));
  }
  const bool end_is_sample = !targets.empty() && targets.back() == t1;
  if (!end_is_sample) targets.push_back(t1);
  std::vector<Matrix> values;
  auto fail = [](int flag, double reached, double target) {
    std::ostringstream out;
    out << "CVODES failed integrating the transition matrix at psi = " << reached << " (target " << target
        << "): " << flagName(flag);
    throw IntegrationError(out.str());
  };
  // Step by step (what CV_NORMAL does inside): the azimuths a step passed are sampled from its
  // polynomial (CVodeGetDky, as CV_NORMAL does), and with `interpolant` the polynomial is kept.
  VectorOwner derivative(size, context.ctx);
  std::vector<Matrix> derivatives;
  long steps_since_sample = 0;  // CV_NORMAL's max_steps counts per output interval
  const size_t last = targets.size() - 1;
  for (size_t j = 0; j <= last;) {
    realtype reached = 0.0;
    // tout only bounds the first step, as in CV_NORMAL: the same steps, the same samples.
    const int flag = CVode(cvode.mem, targets[j], y.v, &reached, CV_ONE_STEP);
    if (flag < 0) fail(flag, reached, targets[j]);
    if (++steps_since_sample > options.max_steps) fail(CV_TOO_MUCH_WORK, reached, targets[j]);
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
      interpolant->appendStep(reached, step, derivatives, segment);
    }
    // At the stop time CVODES returns ψ = t1 exactly (its t_n may be below by round-off).
    const bool at_end = flag == CV_TSTOP_RETURN;
    for (; j <= last && (at_end || targets[j] <= reached); ++j) {
      check(CVodeGetDky(cvode.mem, j == last ? reached : targets[j], 0, derivative.v), "CVodeGetDky");
      values.emplace_back(Eigen::Map<Matrix>(N_VGetArrayPointer(derivative.v), n, n));
      steps_since_sample = 0;
    }
  }
  out.end = values.back();
  if (!end_is_sample) values.pop_back();
  for (auto& value : values) out.phi.push_back(std::move(value));
  if (sensitivity_count > 0) {
    realtype reached = 0.0;
    check(CVodeGetSens(cvode.mem, &reached, yS->v), "CVodeGetSens");
    for (int i = 0; i < sensitivity_count; ++i)
      out.dphi_dp_end.emplace_back(Eigen::Map<Matrix>(N_VGetArrayPointer(yS->v[i]), n, n));
    long fS = 0, fe_sens = 0;
    CVodeGetSensNumRhsEvals(cvode.mem, &fS);
    CVodeGetNumRhsEvalsSens(cvode.mem, &fe_sens);
    out.sensitivity_rhs_evaluations = fS;
    out.rhs_evaluations += fe_sens;
  }
  long nfe = 0, nst = 0;
  CVodeGetNumRhsEvals(cvode.mem, &nfe);
  CVodeGetNumSteps(cvode.mem, &nst);
  out.rhs_evaluations += nfe;
  out.steps = nst;
  return out;
}

}  // namespace

TransitionMatrixHistory integrateTransitionMatrix(const PeriodicSystem& system,
                                                  const IntegratorOptions& options, int intervals,
                                                  const ParameterSelection* sensitivities,
                                                  TransitionInterpolant* interpolant, int segments) {
  if (intervals < 1) throw std::invalid_argument("integrateTransitionMatrix: intervals < 1");
  if (segments < 1) throw std::invalid_argument("integrateTransitionMatrix: segments < 1");
  const double period = system.period();
  const int N = intervals, m = segments;
  auto sampleAzimuth = [&](int j) { return j == N ? period : period * j / N; };
  auto segmentStart = [&](int s) { return s == m ? period : period * s / m; };
  // Sample j lies in segment s: σ_s ≤ ψ_j < σ_s+1 (the last sample, ψ = T, in the last).
  auto segmentOf = [&](int j) { return j == N ? m - 1 : static_cast<int>((static_cast<long>(j) * m) / N); };

  TransitionMatrixHistory history;
  history.azimuths.reserve(N + 1);
  history.phi.reserve(N + 1);
  if (interpolant) *interpolant = TransitionInterpolant(system.dimension());
  int j = 0;
  for (int s = 0; s < m; ++s) {
    std::vector<double> samples;
    for (; j <= N && segmentOf(j) == s; ++j) {
      // A sample at the segment's start is σ_s itself (T j/N and T s/m can differ in the last bit,
      // and CVODES cannot step to a target that close): Φ(ψ_j, σ_s) = I.
      const bool at_start = j < N && (static_cast<long>(j) * m) % N == 0;
      samples.push_back(at_start ? segmentStart(s) : sampleAzimuth(j));
      history.azimuths.push_back(sampleAzimuth(j));
      history.sample_segment.push_back(s);
    }
    SegmentIntegration segment = integrateSegment(system, options, segmentStart(s), segmentStart(s + 1), samples,
                                                  sensitivities, interpolant, s);
    for (auto& phi : segment.phi) history.phi.push_back(std::move(phi));
    history.segment_starts.push_back(segmentStart(s));
    history.segment_transitions.push_back(std::move(segment.end));
    history.segment_dphi_dp.push_back(std::move(segment.dphi_dp_end));
    history.rhs_evaluations += segment.rhs_evaluations;
    history.sensitivity_rhs_evaluations += segment.sensitivity_rhs_evaluations;
    history.steps += segment.steps;
  }
  history.segment_starts.push_back(period);
  if (m == 1) history.dphi_dp_end = history.segment_dphi_dp.front();
  return history;
}

}  // namespace rotorsens
