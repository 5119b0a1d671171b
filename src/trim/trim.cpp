#include "rotorsens/trim/trim.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "../cvodes_support.hpp"

namespace rotorsens::trim {
namespace {

using namespace cvodes;
using models::BladeControls;
using models::FlapLagTorsionParameters;
using Vector9 = Eigen::Matrix<double, kUnknowns, 1>;
constexpr int kLoads = 3;
constexpr int kAugmented = kStates + kLoads;  // x and the running load averages q

// The augmented blade ODE: x' = f(ψ, x; u, λ, p), q' = (N/2π)(thrust, roll, pitch)(ψ, x).
struct Shooting {
  Vector y_end;                  // (x(2π), q(2π))
  Matrix sensitivities_end;      // 9 × Ns: d y(2π) / d (z, p_selected)
  std::vector<Vector> x_samples; // x(ψ_j)
  std::vector<Matrix> s_samples; // 6 × Ns at ψ_j (only when requested)
  long rhs_evaluations = 0;
};

// What the right-hand sides need besides the state: the parameters and everything computed from
// them alone (blade properties, inflow), once per shooting instead of once per evaluation.
struct ShootingData {
  const RotorParameters* parameters;
  BladeControls<double> controls;
  double inflow;
  models::BladeProperties<double> properties;
  const void* seeded = nullptr;  // the SeededBlade<Scalar> of the sensitivity right-hand side
  bool seed_controls = true;     // directions 0-2 are the controls (false: parameters only)
  long evaluations = 0;
};

// The same in the sensitivities' AD scalar, seeded uniformly: every parameter carries all
// `count` directions, the selected ones a unit vector from direction `first`.
template <class Scalar>
struct SeededBlade {
  FlapLagTorsionParameters<Scalar> parameters;
  models::BladeProperties<Scalar> properties;
  Scalar inflow;
};

template <class Scalar>
SeededBlade<Scalar> seedBlade(const RotorParameters& parameters, const std::vector<int>& selected, int count,
                              int first) {
  SeededBlade<Scalar> seeded;
  seeded.parameters =
      models::seededParameters<Scalar>(parameters, selected, first, [count] { return zeroGradient<Scalar>(count); });
  seeded.properties = models::bladeProperties(seeded.parameters);
  const FlapLagTorsionParameters<Scalar>& p = seeded.parameters;
  seeded.inflow = models::momentumInflow(p.thrust_coefficient, p.advance_ratio, p.shaft_angle);
  return seeded;
}

template <class S>
void augmentedRhs(const S& psi, const Eigen::Matrix<S, kStates, 1>& x, const BladeControls<S>& u,
                  const S& inflow, const FlapLagTorsionParameters<S>& p, const models::BladeProperties<S>& properties,
                  Eigen::Matrix<S, kAugmented, 1>& out) {
  models::HubLoads<S> loads;
  const auto xdot = models::bladeStateDerivativeAndHubLoads(psi, x, u, inflow, p, properties, loads);
  const S scale = p.number_of_blades / S(kTwoPi);
  out.template head<kStates>() = xdot;
  out(6) = scale * loads.thrust;
  out(7) = scale * loads.roll_moment;
  out(8) = scale * loads.pitch_moment;
}

int shootingRhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* data = static_cast<ShootingData*>(user);
  ++data->evaluations;
  const Eigen::Map<const Eigen::Matrix<double, kAugmented, 1>> state(N_VGetArrayPointer(y));
  Eigen::Matrix<double, kAugmented, 1> out;
  augmentedRhs<double>(t, state.head<kStates>(), data->controls, data->inflow, *data->parameters, data->properties,
                       out);
  Eigen::Map<Eigen::Matrix<double, kAugmented, 1>>(N_VGetArrayPointer(ydot)) = out;
  return out.allFinite() ? 0 : 1;
}

// All sensitivities in one forward-mode AD evaluation: seeding x with the current sensitivities
// and (z, p) with unit directions gives J·s_i + ∂f/∂(z, p)_i directly.
template <class Scalar>
int shootingSensitivityRhs(int count, realtype t, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot,
                           void* user, N_Vector, N_Vector) {
  auto* data = static_cast<ShootingData*>(user);
  const auto& seeded = *static_cast<const SeededBlade<Scalar>*>(data->seeded);
  ++data->evaluations;
  using Derivatives = typename Scalar::DerType;
  const double* state = N_VGetArrayPointer(y);
  Eigen::Matrix<Scalar, kStates, 1> x;
  for (int r = 0; r < kStates; ++r) {
    Derivatives seed = zeroGradient<Scalar>(count);
    for (int i = 0; i < count; ++i) seed(i) = N_VGetArrayPointer(yS[i])[r];
    x(r) = Scalar(state[r], seed);
  }
  // The controls are directions 0-2 of a shooting that seeds them (always 10 or more directions).
  auto control = [&](double value, int direction) {
    Derivatives e = zeroGradient<Scalar>(count);
    if (data->seed_controls && direction < e.size()) e(direction) = 1.0;
    return Scalar(value, e);
  };
  const BladeControls<Scalar> u{control(data->controls.collective, 0), control(data->controls.cosine_cyclic, 1),
                                control(data->controls.sine_cyclic, 2)};
  Eigen::Matrix<Scalar, kAugmented, 1> out;
  augmentedRhs<Scalar>(Scalar(t, zeroGradient<Scalar>(count)), x, u, seeded.inflow, seeded.parameters,
                       seeded.properties, out);
  for (int i = 0; i < count; ++i) {
    double* target = N_VGetArrayPointer(ySdot[i]);
    for (int r = 0; r < kAugmented; ++r)
      target[r] = out(r).derivatives().size() > i ? out(r).derivatives()(i) : 0.0;
  }
  return 0;
}

// Which sensitivities a shooting integrates: to the 9 trim unknowns z and the selected parameters
// (the Newton iteration, with none selected), or to the parameters alone at fixed z.
enum class Directions { kUnknownsAndParameters, kParametersOnly };

// One revolution of the blade with the sensitivities in the AD scalar `Scalar`.
template <class Scalar>
Shooting shootWith(const RotorParameters& parameters, const Vector9& z, double inflow,
                   const std::vector<int>& selected, const TrimOptions& options, bool sample_sensitivities,
                   Directions directions) {
  const bool with_unknowns = directions == Directions::kUnknownsAndParameters;
  const int first_parameter = with_unknowns ? kUnknowns : 0;
  const int count = first_parameter + static_cast<int>(selected.size());
  ContextOwner context;
  VectorOwner y(kAugmented, context.ctx);
  double* y0 = N_VGetArrayPointer(y.v);
  for (int r = 0; r < kStates; ++r) y0[r] = z(3 + r);
  for (int r = kStates; r < kAugmented; ++r) y0[r] = 0.0;

  const SeededBlade<Scalar> seeded = seedBlade<Scalar>(parameters, selected, count, first_parameter);
  ShootingData data{&parameters, {z(0), z(1), z(2)}, inflow, models::bladeProperties(parameters), &seeded,
                    with_unknowns};
  const IntegratorOptions& io = options.integrator;
  CvodeOwner cvode(CV_ADAMS, context.ctx);
  check(CVodeInit(cvode.mem, shootingRhs, 0.0, y.v), "CVodeInit");
  check(CVodeSetUserData(cvode.mem, &data), "CVodeSetUserData");
  check(CVodeSStolerances(cvode.mem, io.relative_tolerance, io.absolute_tolerance), "CVodeSStolerances");
  check(CVodeSetMaxNumSteps(cvode.mem, io.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeSetStopTime(cvode.mem, kTwoPi), "CVodeSetStopTime");
  SolverOwner solver;
  solver.nls = SUNNonlinSol_FixedPoint(y.v, 0, context.ctx);
  check(CVodeSetNonlinearSolver(cvode.mem, solver.nls), "CVodeSetNonlinearSolver");

  VectorArrayOwner yS(count, y.v);
  for (int i = 0; i < count; ++i) {
    N_VConst(0.0, yS.v[i]);
    if (with_unknowns && i >= 3 && i < kUnknowns) N_VGetArrayPointer(yS.v[i])[i - 3] = 1.0;  // ∂x(0)/∂x₀ = I
  }
  check(CVodeSensInit(cvode.mem, count, CV_SIMULTANEOUS, shootingSensitivityRhs<Scalar>, yS.v), "CVodeSensInit");
  std::vector<realtype> abstol(count, io.absolute_tolerance);
  check(CVodeSensSStolerances(cvode.mem, io.relative_tolerance, abstol.data()), "CVodeSensSStolerances");
  // The sensitivities are in the error test: without it the response sensitivities dx₀/dp lose
  // about two digits (test TotalDerivativeOfDEqualsFiniteDifferencesWithRetrim fails).
  check(CVodeSetSensErrCon(cvode.mem, SUNTRUE), "CVodeSetSensErrCon");
  SolverOwner sensitivity_solver;
  sensitivity_solver.nls = SUNNonlinSol_FixedPointSens(count + 1, y.v, 0, context.ctx);
  check(CVodeSetNonlinearSolverSensSim(cvode.mem, sensitivity_solver.nls), "CVodeSetNonlinearSolverSensSim");

  Shooting out;
  const int N = options.samples;
  auto sample = [&]() {
    out.x_samples.emplace_back(Eigen::Map<const Vector>(N_VGetArrayPointer(y.v), kStates));
    if (sample_sensitivities) {
      Matrix s(kStates, count);
      realtype reached;
      check(CVodeGetSens(cvode.mem, &reached, yS.v), "CVodeGetSens");
      for (int i = 0; i < count; ++i) s.col(i) = Eigen::Map<const Vector>(N_VGetArrayPointer(yS.v[i]), kStates);
      out.s_samples.push_back(s);
    }
  };
  // ψ = 0 sample: the initial values.
  out.x_samples.emplace_back(z.segment<kStates>(3));
  if (sample_sensitivities) {
    Matrix s = Matrix::Zero(kStates, count);
    if (with_unknowns) s.block(0, 3, kStates, kStates).setIdentity();
    out.s_samples.push_back(s);
  }
  for (int j = 1; j <= N; ++j) {
    realtype reached = 0;
    const int flag = CVode(cvode.mem, j == N ? kTwoPi : kTwoPi * j / N, y.v, &reached, CV_NORMAL);
    if (flag < 0) {
      std::ostringstream message;
      message << "CVODES failed integrating the blade response at psi = " << reached << ": "
              << flagName(flag);
      throw IntegrationError(message.str(), data.evaluations);
    }
    if (j < N) sample();
  }
  out.y_end = Eigen::Map<const Vector>(N_VGetArrayPointer(y.v), kAugmented);
  realtype reached;
  check(CVodeGetSens(cvode.mem, &reached, yS.v), "CVodeGetSens");
  out.sensitivities_end.resize(kAugmented, count);
  for (int i = 0; i < count; ++i)
    out.sensitivities_end.col(i) = Eigen::Map<const Vector>(N_VGetArrayPointer(yS.v[i]), kAugmented);
  out.rhs_evaluations = data.evaluations;
  return out;
}

Shooting shoot(const RotorParameters& parameters, const Vector9& z, double inflow,
               const std::vector<int>& selected, const TrimOptions& options, bool sample_sensitivities,
               Directions directions = Directions::kUnknownsAndParameters) {
  const int P = static_cast<int>(selected.size());
  auto run = [&](auto scalar) {
    return shootWith<decltype(scalar)>(parameters, z, inflow, selected, options, sample_sensitivities, directions);
  };
  if (directions == Directions::kParametersOnly) {
    requireDerivativeCapacity(P, "trim shooting (parameters)");
    return withFixedAutoDiff(std::integer_sequence<int, 2, 4, 8>{}, P, run);
  }
  requireDerivativeCapacity(kUnknowns + P, "trim shooting (9 trim unknowns + parameters)");
  // 9 trim unknowns + P parameters: sizes that fit 1, 3, 7, 15 and 23 parameters.
  return withFixedAutoDiff(std::integer_sequence<int, 10, 12, 16, 24, 32>{}, kUnknowns + P, run);
}

Vector9 residualOf(const Shooting& s, const Vector9& z, double target_thrust) {
  Vector9 r;
  r.head<kStates>() = s.y_end.head<kStates>() - z.segment<kStates>(3);
  r(6) = s.y_end(6) - target_thrust;
  r(7) = s.y_end(7);
  r(8) = s.y_end(8);
  return r;
}

Eigen::Matrix<double, kUnknowns, kUnknowns> jacobianOf(const Shooting& s) {
  Eigen::Matrix<double, kUnknowns, kUnknowns> J = s.sensitivities_end.leftCols(kUnknowns);
  J.block(0, 3, kStates, kStates) -= Eigen::Matrix<double, kStates, kStates>::Identity();
  return J;
}

// Blade-element first guess: C_T = (σa/2)(θ₇₅/3 − λ/2) with B³ tip loss on the θ term.
Vector9 firstGuess(const RotorParameters& p, double inflow) {
  Vector9 z = Vector9::Zero();
  const double B = p.tip_loss;
  z(0) = (2.0 * p.thrust_coefficient / (p.solidity * p.lift_curve_slope) + inflow * B * B / 4.0) * 3.0 / (B * B * B);
  return z;
}

}  // namespace

std::vector<std::string> rotorParameterNames() {
  std::vector<std::string> names;
  const RotorParameters p;
  models::forEachParameter(p, [&](const char* name, const double&) { names.emplace_back(name); });
  return names;
}

double rotorParameter(const RotorParameters& p, const std::string& name) {
  const double* found = nullptr;
  models::forEachParameter(p, [&](const char* field, const double& value) {
    if (name == field) found = &value;
  });
  if (!found) throw UnknownParameterError(name, rotorParameterNames());
  return *found;
}

void setRotorParameter(RotorParameters& p, const std::string& name, double value) {
  bool found = false;
  models::forEachParameter(p, [&](const char* field, double& slot) {
    if (name == field) slot = value, found = true;
  });
  if (!found) throw UnknownParameterError(name, rotorParameterNames());
}

double rotorParameterScale(const std::string& name) {
  for (const char* small : {"torque_offset", "cg_offset", "ac_offset", "chord", "radius_of_gyration",
                            "thrust_coefficient", "drag_coefficient"})
    if (name == small) return 0.01;
  for (const char* angle : {"precone", "presweep", "pretwist", "shaft_angle", "hinge_offset", "root_cutout",
                            "structural_damping", "solidity"})
    if (name == angle) return 0.1;
  return 1.0;
}

std::string bladeCountNote() {
  // augmentedRhs scales the blade's loads by N/(2π) and bladeStateDerivativeAndHubLoads has them
  // in units of κ_c = aσ/(Nγ): the product aσ/(2πγ) holds no N, and nothing else reads it.
  return "number_of_blades has no effect on the flap_lag_torsion_rotor model: the isolated blade's loads are "
         "scaled by a*sigma/(N*gamma) and the rotor's coefficients sum N blades (N/2pi), so N cancels at the "
         "given solidity sigma, an input of its own: the trim, the exponents and their derivatives do not "
         "depend on it (its derivatives are zero). To study the blade count, change the solidity with it "
         "(sigma = N c/(pi R)) at the given thrust coefficient (docs/models.md)";
}

TrimOptions differencingTrimOptions(TrimOptions options) {
  const double resolved = std::max(10.0 * options.integrator.relative_tolerance, 1e-14);
  options.polish_tolerance = resolved < options.tolerance ? resolved : 0.0;
  return options;
}

namespace {

// A residual within this factor of the trim integrator's relative tolerance is at its resolution.
constexpr double kResolutionFactor = 1e3;

// Newton–Raphson from z = `start` (the blade-element guess where null).
TrimResult newtonTrim(const RotorParameters& parameters, const TrimOptions& options, const Vector9* start) {
  TrimResult result;
  result.inflow_ratio =
      models::momentumInflow(parameters.thrust_coefficient, parameters.advance_ratio, parameters.shaft_angle);
  Vector9 z = start ? *start : firstGuess(parameters, result.inflow_ratio);
  const std::vector<int> none;
  auto fail = [&](const std::string& why) {
    result.converged = false;
    result.reason = why;
  };
  try {
    Shooting current = shoot(parameters, z, result.inflow_ratio, none, options, true);
    result.rhs_evaluations += current.rhs_evaluations;
    Vector9 residual = residualOf(current, z, parameters.thrust_coefficient);
    for (int iteration = 0;; ++iteration) {
      result.unknowns = z;
      result.residual = residual;
      result.jacobian = jacobianOf(current);
      result.rotor_loads = current.y_end.tail<kLoads>();
      result.response = current.x_samples;
      result.response_sensitivities = current.s_samples;
      TrimIteration record;
      record.iteration = iteration;
      record.residual_norm = residual.lpNorm<Eigen::Infinity>();
      if (!residual.allFinite()) {
        result.history.push_back(record);
        return fail("non-finite residual (the blade response diverged)"), result;
      }
      if (record.residual_norm <= options.tolerance) {
        // Converged. Polishing (finite differences): a full Newton step, kept if it gains tenfold.
        const bool polish = options.polish_tolerance > 0 && record.residual_norm > options.polish_tolerance &&
                            iteration < options.max_iterations;
        bool polished = false;
        if (polish) {
          const Eigen::FullPivLU<Eigen::Matrix<double, kUnknowns, kUnknowns>> lu(result.jacobian);
          if (lu.rank() == kUnknowns) {
            const Vector9 step = -lu.solve(residual);
            try {
              Shooting attempt = shoot(parameters, z + step, result.inflow_ratio, none, options, true);
              result.rhs_evaluations += attempt.rhs_evaluations;
              const Vector9 polished_residual = residualOf(attempt, z + step, parameters.thrust_coefficient);
              if (polished_residual.allFinite() &&
                  polished_residual.lpNorm<Eigen::Infinity>() < 0.1 * record.residual_norm) {
                z += step;
                residual = polished_residual;
                current = std::move(attempt);
                record.step_norm = step.lpNorm<Eigen::Infinity>();
                polished = true;
              }
            } catch (const IntegrationError& error) {
              result.rhs_evaluations += error.rhs_evaluations;
            }
          }
        }
        result.history.push_back(record);
        if (polished) continue;
        result.converged = true;
        result.reason = "converged";
        break;
      }
      if (iteration >= options.max_iterations) {
        result.history.push_back(record);
        return fail("no convergence in " + std::to_string(options.max_iterations) + " Newton iterations"), result;
      }
      const Eigen::FullPivLU<Eigen::Matrix<double, kUnknowns, kUnknowns>> lu(result.jacobian);
      if (lu.rank() < kUnknowns) {
        result.history.push_back(record);
        return fail("singular trim Jacobian"), result;
      }
      const Vector9 step = -lu.solve(residual);
      // Backtracking on the residual max-norm keeps far-away starts from diverging.
      double fraction = 1.0;
      bool accepted = false;
      for (int halving = 0; halving < 8 && !accepted; ++halving, fraction *= 0.5) {
        const Vector9 trial = z + fraction * step;
        try {
          Shooting attempt = shoot(parameters, trial, result.inflow_ratio, none, options, true);
          result.rhs_evaluations += attempt.rhs_evaluations;
          const Vector9 trial_residual = residualOf(attempt, trial, parameters.thrust_coefficient);
          if (trial_residual.allFinite() &&
              trial_residual.lpNorm<Eigen::Infinity>() < record.residual_norm) {
            z = trial;
            residual = trial_residual;
            current = std::move(attempt);
            accepted = true;
            record.step_fraction = fraction;
          }
        } catch (const IntegrationError& error) {
          // a trial point the integrator cannot handle: shorten the step
          result.rhs_evaluations += error.rhs_evaluations;
        }
      }
      if (!accepted) {
        // No step was taken: the record says so (it showed a full step, fraction 1, before), and
        // the reason gives what was tried.
        record.step_fraction = 0;
        record.step_norm = 0;
        result.history.push_back(record);
        std::ostringstream why;
        why << "line search failed: no step reduced the residual (the Newton step, max-norm " << std::setprecision(3)
            << step.lpNorm<Eigen::Infinity>() << ", and its halvings down to 1/128 of it were tried)";
        // Near the integration's resolution the residual is noise no step reduces: with rtol 1e-6
        // a trim to 1e-10 stopped at |R| ~ 1e-7 with this message alone.
        if (record.residual_norm <= kResolutionFactor * options.integrator.relative_tolerance)
          why << "; the residual " << record.residual_norm << " is within " << static_cast<long>(kResolutionFactor)
              << " × the trim integrator's relative tolerance " << options.integrator.relative_tolerance
              << " of zero, where it is that integration's error: trim.tolerance " << options.tolerance
              << " is below what it resolves (tighten trim.integrator.relative_tolerance or loosen trim.tolerance)";
        return fail(why.str()), result;
      }
      record.step_norm = (fraction * 2.0) * step.lpNorm<Eigen::Infinity>();
      result.history.push_back(record);
    }
  } catch (const IntegrationError& error) {
    result.rhs_evaluations += error.rhs_evaluations;  // the work of the failed integration too
    return fail(std::string("integrator failure: ") + error.what()), result;
  }
  result.azimuths.resize(options.samples);
  for (int j = 0; j < options.samples; ++j) result.azimuths[j] = kTwoPi * j / options.samples;
  return result;
}

// The rotor a fraction s of the way from `from` to `to`: every real parameter interpolated
// linearly (each one's valid range is an interval, so every point of the path is a valid rotor);
// the hinge sequence is `to`'s throughout.
RotorParameters alongPath(const RotorParameters& from, const RotorParameters& to, double s) {
  RotorParameters p = to;
  std::vector<double> start;
  models::forEachParameter(from, [&](const char*, const double& value) { start.push_back(value); });
  size_t i = 0;
  models::forEachParameter(p, [&](const char*, double& value) {
    value = start[i] + s * (value - start[i]);
    ++i;
  });
  return p;
}

// Natural-parameter continuation from the default rotor (RotorParameters{}, which the
// blade-element guess trims) to `target`: each trim warm-started from the previous one's z, the
// step along the path doubled after a success and the failed increment halved after a failure. Returns the target's
// trim, or the failure that stopped the path (with how far it got in `progress`).
TrimResult continuationTrim(const RotorParameters& target, const TrimOptions& options, double& progress,
                            int& trims, long& evaluations) {
  RotorParameters start;
  start.hinge_sequence = target.hinge_sequence;
  TrimResult current = newtonTrim(start, options, nullptr);
  ++trims;
  evaluations += current.rhs_evaluations;
  progress = 0;
  if (!current.converged) return current;
  double step = 0.25;
  while (true) {
    const double next = std::min(1.0, progress + step);
    const Vector9 warm = current.unknowns;
    TrimResult attempt = newtonTrim(alongPath(start, target, next), options, &warm);
    ++trims;
    evaluations += attempt.rhs_evaluations;
    if (attempt.converged) {
      progress = next;
      current = std::move(attempt);
      if (progress >= 1.0) return current;
      step *= 2;
    } else {
      step = 0.5 * (next - progress);  // half the increment that failed
      if (step < kMinimumContinuationStep || trims >= kMaximumContinuationTrims) return attempt;
    }
  }
}

}  // namespace

TrimResult trimRotor(const RotorParameters& parameters, const TrimOptions& options, const Vector9* warm_start) {
  TrimResult direct = newtonTrim(parameters, options, warm_start);
  if (direct.converged || warm_start || !options.continuation) return direct;
  // The blade-element start failed (its x₀ = 0 can be far from the periodic response, e.g. near
  // the pitch-flutter boundary with cg and torque offsets, where Newton's first step went to a
  // collective of −30°): continue from the default rotor instead.
  double progress = 0;
  int trims = 0;
  long evaluations = direct.rhs_evaluations;
  TrimResult continued = continuationTrim(parameters, options, progress, trims, evaluations);
  std::ostringstream note;
  note << std::setprecision(3);
  if (continued.converged) {
    note << "the blade-element start failed (" << direct.reason << "); reached by continuation from the default rotor in "
         << trims << " trims";
    continued.start = note.str();
    continued.continuation_trims = trims;
    continued.rhs_evaluations = evaluations;
    return continued;
  }
  // Both failed: the blade-element start's record is returned, and the reason says how far the
  // continuation got.
  note << "; continuation from the default rotor also failed, " << 100.0 * progress
       << "% of the way to this rotor, after " << trims << " trims (" << continued.reason << ")";
  direct.reason += note.str();
  direct.continuation_trims = trims;
  direct.rhs_evaluations = evaluations;
  return direct;
}

TrimSensitivity trimSensitivity(const RotorParameters& parameters, const TrimResult& trim,
                                const std::vector<int>& parameter_indices, const TrimOptions& options) {
  if (!trim.converged) throw TrimFailure("trim sensitivities need a converged trim (" + trim.reason + ")");
  const int P = static_cast<int>(parameter_indices.size());
  int samples = static_cast<int>(trim.response.size());
  Matrix dR_dp(kUnknowns, P);
  std::vector<Matrix> S_z(samples), S_p(samples, Matrix(kStates, P));
  Eigen::Matrix<double, kUnknowns, kUnknowns> dR_dz;
  if (trim.response_sensitivities.size() == trim.response.size() && samples > 0 && samples == options.samples) {
    // The Newton iteration's last shooting already gave ∂R/∂z and S_z(ψ_j) at the returned z, so
    // only the P parameter columns are integrated, in groups of at most kParameterGroup: an AD
    // scalar of 8 directions costs the least per direction (its operations stay inlined and
    // vectorized), a larger one more than a second shooting.
    constexpr int kParameterGroup = 8;
    dR_dz = trim.jacobian;
    S_z = trim.response_sensitivities;
    for (int first = 0; first < P; first += kParameterGroup) {
      const int width = std::min(kParameterGroup, P - first);
      const std::vector<int> group(parameter_indices.begin() + first, parameter_indices.begin() + first + width);
      const Shooting s = shoot(parameters, trim.unknowns, trim.inflow_ratio, group, options, true,
                               Directions::kParametersOnly);
      dR_dp.middleCols(first, width) = s.sensitivities_end;
      for (int j = 0; j < samples; ++j) S_p[j].middleCols(first, width) = s.s_samples[j];
    }
  } else {
    // A trim without S_z (e.g. built by hand): all 9 + P directions in one shooting.
    const Shooting s = shoot(parameters, trim.unknowns, trim.inflow_ratio, parameter_indices, options, true);
    dR_dz = jacobianOf(s);
    dR_dp = s.sensitivities_end.rightCols(P);
    samples = static_cast<int>(s.s_samples.size());
    S_z.resize(samples);
    S_p.resize(samples);
    for (int j = 0; j < samples; ++j) {
      S_z[j] = s.s_samples[j].leftCols(kUnknowns);
      S_p[j] = s.s_samples[j].rightCols(P);
    }
  }
  const int thrust_index = indexOf(rotorParameterNames(), "thrust_coefficient");
  for (int k = 0; k < P; ++k)
    if (parameter_indices[k] == thrust_index) dR_dp(6, k) -= 1.0;  // the target moves too
  TrimSensitivity out;
  out.parameters = parameter_indices;
  out.dunknowns_dp = -dR_dz.fullPivLu().solve(dR_dp);
  out.dresponse_dp.resize(samples);
  for (int j = 0; j < samples; ++j) out.dresponse_dp[j] = S_z[j] * out.dunknowns_dp + S_p[j];
  return out;
}

}  // namespace rotorsens::trim
