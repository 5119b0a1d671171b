// Checks of the rigid flap-lag-torsion blade model (docs/forward_flight_model.md):
//  (a) no-aerodynamics eigenvalues at x = 0 against the closed form FF-20..FF-22;
//  (b) AD Jacobians df/dx, df/dp (and hub-load derivatives) against central finite differences;
//  (c) momentum inflow FF-23: residual and AD derivatives;
//  (d) hover (mu = 0, no cyclic) is time invariant, also its linearization about equilibrium;
//  (e) an independent Lagrange (d'Alembert over mass points, partial velocities) formulation of the
//      same blade, for both hinge sequences, against the Newton-Euler projection FF-15;
//  (f) nested AD (second derivatives) against finite differences of the AD Jacobian;
//  (g) castParameters copies the configuration fields.
#include <rotorsens/models/flap_lag_torsion_blade.hpp>

#include <gtest/gtest.h>
#include <unsupported/Eigen/AutoDiff>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <set>
#include <string>
#include <vector>

namespace {

using rotorsens::models::BladeControls;
using rotorsens::models::FlapLagTorsionParameters;
using rotorsens::models::HingeSequence;
using rotorsens::models::HubLoads;
using AD = Eigen::AutoDiffScalar<Eigen::VectorXd>;
using State = Eigen::Matrix<double, 6, 1>;
using StateAD = Eigen::Matrix<AD, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

constexpr double kPi = 3.14159265358979323846;

BladeControls<AD> toAD(const BladeControls<double>& c) {
  return BladeControls<AD>{AD(c.collective), AD(c.cosine_cyclic), AD(c.sine_cyclic)};
}

/// df/dx by forward-mode AD, seeding only the six states (parameters keep empty derivatives,
/// which also exercises the header's handling of mixed derivative sizes).
Matrix6 stateJacobianAD(double psi, const State& x, const BladeControls<double>& controls, double inflow,
                        const FlapLagTorsionParameters<double>& p) {
  const FlapLagTorsionParameters<AD> p_ad = rotorsens::models::castParameters<AD>(p);
  StateAD x_ad;
  for (int i = 0; i < 6; ++i) x_ad(i) = AD(x(i), 6, i);
  const StateAD f = rotorsens::models::bladeStateDerivative(AD(psi), x_ad, toAD(controls), AD(inflow), p_ad);
  Matrix6 jacobian;
  for (int i = 0; i < 6; ++i) jacobian.row(i) = f(i).derivatives().transpose();
  return jacobian;
}

Matrix6 stateJacobianFD(double psi, const State& x, const BladeControls<double>& controls, double inflow,
                        const FlapLagTorsionParameters<double>& p, double step) {
  Matrix6 jacobian;
  for (int j = 0; j < 6; ++j) {
    State plus = x, minus = x;
    plus(j) += step;
    minus(j) -= step;
    State plus2 = x, minus2 = x;
    plus2(j) += 2.0 * step;
    minus2(j) -= 2.0 * step;
    const auto f = [&](const State& y) { return rotorsens::models::bladeStateDerivative(psi, y, controls, inflow, p); };
    // fourth-order central difference
    jacobian.col(j) = (8.0 * (f(plus) - f(minus)) - (f(plus2) - f(minus2))) / (12.0 * step);
  }
  return jacobian;
}

double* parameterByName(FlapLagTorsionParameters<double>& p, const std::string& name) {
  double* found = nullptr;
  rotorsens::models::forEachParameter(p, [&](const char* field_name, double& value) {
    if (name == field_name) found = &value;
  });
  return found;
}

/// Newton solve of the hover equilibrium (rates zero, accelerations zero) with the AD Jacobian.
State hoverEquilibrium(const BladeControls<double>& controls, double inflow, const FlapLagTorsionParameters<double>& p) {
  State x = State::Zero();
  const int position[3] = {1, 3, 5};
  const int acceleration[3] = {0, 2, 4};
  for (int iteration = 0; iteration < 30; ++iteration) {
    const State f = rotorsens::models::bladeStateDerivative(0.0, x, controls, inflow, p);
    const Matrix6 jacobian = stateJacobianAD(0.0, x, controls, inflow, p);
    Eigen::Matrix3d reduced;
    Eigen::Vector3d residual;
    for (int i = 0; i < 3; ++i) {
      residual(i) = f(acceleration[i]);
      for (int j = 0; j < 3; ++j) reduced(i, j) = jacobian(acceleration[i], position[j]);
    }
    const Eigen::Vector3d correction = reduced.partialPivLu().solve(residual);
    for (int j = 0; j < 3; ++j) x(position[j]) -= correction(j);
  }
  return x;
}

std::vector<std::complex<double>> sortedEigenvalues(const Matrix6& a) {
  Eigen::EigenSolver<Matrix6> solver(a);
  std::vector<std::complex<double>> values(solver.eigenvalues().data(), solver.eigenvalues().data() + 6);
  std::sort(values.begin(), values.end(), [](const std::complex<double>& l, const std::complex<double>& r) {
    return l.imag() < r.imag();
  });
  return values;
}

/// A configuration where the closed form is exact: no couplings, no aerodynamics.
FlapLagTorsionParameters<double> decoupledNoAeroParameters(double hinge_offset) {
  FlapLagTorsionParameters<double> p;
  p.lock_number = 0.0;
  p.cg_offset = 0.0;
  p.precone = 0.0;
  p.presweep = 0.0;
  p.pretwist = 0.0;
  p.torque_offset = 0.0;
  p.hinge_offset = hinge_offset;
  return p;
}

// ---------------------------------------------------------------------------------------------

TEST(FlapLagTorsionBlade, ParameterListHasUniqueSnakeCaseNames) {
  FlapLagTorsionParameters<double> p;
  std::set<std::string> names;
  int count = 0;
  rotorsens::models::forEachParameter(p, [&](const char* name, double&) {
    names.insert(name);
    ++count;
  });
  EXPECT_EQ(count, rotorsens::models::kFlapLagTorsionParameterCount);
  EXPECT_EQ(static_cast<int>(names.size()), count);
  for (const char* required :
       {"lock_number", "solidity", "lift_curve_slope", "drag_coefficient", "drag_alpha_coefficient", "tip_loss",
        "root_cutout", "hinge_offset", "torque_offset", "cg_offset", "ac_offset", "precone", "presweep",
        "pretwist", "chord", "structural_damping", "radius_of_gyration", "flap_frequency", "lag_frequency",
        "pitch_frequency", "number_of_blades", "advance_ratio", "thrust_coefficient", "shaft_angle"}) {
    EXPECT_EQ(names.count(required), 1u) << required;
  }
  // Table 2 spring constants follow from the frequencies (FF-9).
  EXPECT_NEAR(p.flap_frequency * p.flap_frequency, 0.2634, 5e-5);
  EXPECT_NEAR(p.lag_frequency * p.lag_frequency, 0.4956, 5e-5);
  EXPECT_NEAR(p.pitch_frequency * p.pitch_frequency, 9.1953, 5e-5);
  // The const overload visits the same values.
  const FlapLagTorsionParameters<double>& cp = p;
  double sum_const = 0.0, sum = 0.0;
  rotorsens::models::forEachParameter(cp, [&](const char*, const double& v) { sum_const += v; });
  rotorsens::models::forEachParameter(p, [&](const char*, double& v) { sum += v; });
  EXPECT_EQ(sum, sum_const);
}

TEST(FlapLagTorsionBlade, NoAerodynamicsEigenvaluesMatchClosedForm) {
  for (double hinge_offset : {0.0, 0.05, 0.15}) {
    const FlapLagTorsionParameters<double> p = decoupledNoAeroParameters(hinge_offset);
    const BladeControls<double> zero{0.0, 0.0, 0.0};
    const State x0 = State::Zero();
    // x = 0 is an equilibrium of the decoupled configuration.
    EXPECT_LT(rotorsens::models::bladeStateDerivative(0.3, x0, zero, 0.0, p).norm(), 1e-15);
    const std::vector<std::complex<double>> lambda = sortedEigenvalues(stateJacobianAD(0.3, x0, zero, 0.0, p));
    const auto closed = rotorsens::models::closedFormRotatingFrequencies(p);
    // sorted by imaginary part: -pitch, -flap, -lag, +lag, +flap, +pitch
    const std::complex<double> expected_positive[3] = {
        {-closed.lag_decay, closed.lag_damped()},
        {-closed.flap_decay, closed.flap_damped()},
        {-closed.pitch_decay, closed.pitch_damped()}};
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(lambda[3 + k].imag(), expected_positive[k].imag(), 1e-10) << "e = " << hinge_offset << " k " << k;
      EXPECT_NEAR(lambda[3 + k].real(), expected_positive[k].real(), 1e-10) << "e = " << hinge_offset << " k " << k;
      EXPECT_NEAR(lambda[2 - k].imag(), -expected_positive[k].imag(), 1e-10);
    }
    // Known limits: nu_theta^2 = omega_theta^2 + 1 (propeller moment) and the flap offset term.
    EXPECT_NEAR(closed.pitch_natural * closed.pitch_natural, p.pitch_frequency * p.pitch_frequency + 1.0, 1e-14);
    EXPECT_NEAR(closed.flap_natural * closed.flap_natural,
                1.0 + p.flap_frequency * p.flap_frequency + 1.5 * hinge_offset / (1.0 - hinge_offset), 1e-14);
  }
}

struct GeneralPoint {
  double psi = 0.7;
  State x;
  BladeControls<double> controls{0.15, 0.02, -0.06};
  double inflow = 0.03;
  FlapLagTorsionParameters<double> p;
  GeneralPoint() {
    x << 0.04, 0.05, -0.02, 0.01, 0.03, -0.02;
    p.hinge_offset = 0.04;  // away from e_rc = e_fa_x
    p.advance_ratio = 0.3;
    p.shaft_angle = 0.05;
    p.precone = 0.03;
    p.presweep = 0.02;
    p.torque_offset = 0.01;
    p.ac_offset = 0.002;
    p.cg_offset = 0.003;
    p.drag_alpha_coefficient = 0.05;
  }
};

TEST(FlapLagTorsionBlade, StateJacobianMatchesCentralDifferences) {
  const GeneralPoint point;
  const Matrix6 ad = stateJacobianAD(point.psi, point.x, point.controls, point.inflow, point.p);
  const Matrix6 fd = stateJacobianFD(point.psi, point.x, point.controls, point.inflow, point.p, 1e-6);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(ad(i, j), fd(i, j), 1e-7 * std::max(1.0, std::abs(ad(i, j)))) << i << "," << j;
    }
  }
  // The kinematic rows are exact.
  EXPECT_EQ(ad(1, 0), 1.0);
  EXPECT_EQ(ad(3, 2), 1.0);
  EXPECT_EQ(ad(5, 4), 1.0);
}

TEST(FlapLagTorsionBlade, ParameterDerivativesMatchCentralDifferences) {
  const GeneralPoint point;
  const std::vector<std::string> names = {
      "lock_number", "lift_curve_slope", "drag_coefficient", "drag_alpha_coefficient", "tip_loss",
      "root_cutout",  "hinge_offset",    "torque_offset",    "cg_offset",              "ac_offset",
      "precone",      "presweep",        "pretwist",         "chord",                  "structural_damping",
      "radius_of_gyration", "flap_frequency", "lag_frequency", "pitch_frequency", "advance_ratio",
      "solidity", "number_of_blades", "noncirculatory_pitch_damping"};
  const int n = static_cast<int>(names.size());
  // AD: seed every listed parameter; each derivative vector has n entries.
  FlapLagTorsionParameters<AD> p_ad = rotorsens::models::castParameters<AD>(point.p);
  for (int k = 0; k < n; ++k) {
    rotorsens::models::forEachParameter(p_ad, [&](const char* name, AD& value) {
      if (names[k] == name) value = AD(value.value(), n, k);
    });
  }
  StateAD x_ad;
  for (int i = 0; i < 6; ++i) x_ad(i) = AD(point.x(i));
  const StateAD f = rotorsens::models::bladeStateDerivative(AD(point.psi), x_ad, toAD(point.controls),
                                                            AD(point.inflow), p_ad);
  const HubLoads<AD> loads = rotorsens::models::bladeHubLoads(AD(point.psi), x_ad, toAD(point.controls),
                                                              AD(point.inflow), p_ad);
  for (int k = 0; k < n; ++k) {
    // fourth-order central differences in parameter k
    FlapLagTorsionParameters<double> shifted[4] = {point.p, point.p, point.p, point.p};
    const double base_value = *parameterByName(shifted[0], names[k]);
    const double step = 1e-4 * std::max(1.0, std::abs(base_value));
    const double offsets[4] = {step, -step, 2 * step, -2 * step};
    State f_shifted[4];
    HubLoads<double> l_shifted[4];
    for (int s = 0; s < 4; ++s) {
      double* value = parameterByName(shifted[s], names[k]);
      ASSERT_NE(value, nullptr) << names[k];
      *value += offsets[s];
      f_shifted[s] = rotorsens::models::bladeStateDerivative(point.psi, point.x, point.controls, point.inflow, shifted[s]);
      l_shifted[s] = rotorsens::models::bladeHubLoads(point.psi, point.x, point.controls, point.inflow, shifted[s]);
    }
    const auto difference = [&](double a_plus, double a_minus, double a_plus2, double a_minus2) {
      return (8.0 * (a_plus - a_minus) - (a_plus2 - a_minus2)) / (12.0 * step);
    };
    State fd;
    for (int i = 0; i < 6; ++i) fd(i) = difference(f_shifted[0](i), f_shifted[1](i), f_shifted[2](i), f_shifted[3](i));
    const double fd_loads[3] = {
        difference(l_shifted[0].thrust, l_shifted[1].thrust, l_shifted[2].thrust, l_shifted[3].thrust),
        difference(l_shifted[0].roll_moment, l_shifted[1].roll_moment, l_shifted[2].roll_moment, l_shifted[3].roll_moment),
        difference(l_shifted[0].pitch_moment, l_shifted[1].pitch_moment, l_shifted[2].pitch_moment,
                   l_shifted[3].pitch_moment)};
    for (int i = 0; i < 6; i += 2) {
      const double derivative = f(i).derivatives().size() ? f(i).derivatives()(k) : 0.0;
      EXPECT_NEAR(derivative, fd(i), 1e-7 * std::max(1.0, std::abs(derivative))) << names[k] << " row " << i;
    }
    const AD* ad_loads[3] = {&loads.thrust, &loads.roll_moment, &loads.pitch_moment};
    for (int i = 0; i < 3; ++i) {
      const double derivative = ad_loads[i]->derivatives()(k);
      EXPECT_NEAR(derivative, fd_loads[i], 1e-7 * std::max(1e-2, std::abs(derivative))) << names[k] << " load " << i;
    }
  }
}

TEST(FlapLagTorsionBlade, MomentumInflowSolvesItsEquationAndDifferentiates) {
  for (double thrust : {0.002, 0.005, 0.012}) {
    for (double mu : {0.0, 0.05, 0.1, 0.3, 0.55}) {
      for (double alpha_deg : {-6.0, 0.0, 4.0, 10.0}) {
        const double alpha = alpha_deg * kPi / 180.0;
        const double lambda = rotorsens::models::momentumInflow(thrust, mu, alpha);
        const double residual = lambda - mu * std::tan(alpha) - thrust / (2.0 * std::sqrt(mu * mu + lambda * lambda));
        EXPECT_LT(std::abs(residual), 1e-13) << thrust << " " << mu << " " << alpha_deg;
        const AD lambda_ad =
            rotorsens::models::momentumInflow(AD(thrust, 3, 0), AD(mu, 3, 1), AD(alpha, 3, 2));
        EXPECT_NEAR(lambda_ad.value(), lambda, 1e-15);
        const double inputs[3] = {thrust, mu, alpha};
        for (int k = 0; k < 3; ++k) {
          if (k == 1 && mu == 0.0) continue;  // one-sided at mu = 0 (|mu| enters through mu^2)
          double plus[3] = {inputs[0], inputs[1], inputs[2]}, minus[3] = {inputs[0], inputs[1], inputs[2]};
          const double step = 1e-6;
          plus[k] += step;
          minus[k] -= step;
          const double fd = (rotorsens::models::momentumInflow(plus[0], plus[1], plus[2]) -
                             rotorsens::models::momentumInflow(minus[0], minus[1], minus[2])) /
                            (2 * step);
          EXPECT_NEAR(lambda_ad.derivatives()(k), fd, 1e-7 * std::max(1.0, std::abs(fd)));
        }
      }
    }
  }
  // Hover closed form.
  EXPECT_NEAR(rotorsens::models::momentumInflow(0.005, 0.0, 0.0), std::sqrt(0.0025), 1e-15);
}

// Steep descent (mu <= 0.1, alpha <= -1.1 rad, within the accepted shaft angles): Newton from the
// hover value cycled there and returned a lambda that solves nothing (-0.049 at the first case,
// residual 0.007; about -79 at the second), silently. The references are the roots of FF-23 found
// independently (scipy brentq on a fine sign scan): the first two are its only roots; the third
// has three, -0.0982, -0.00499 and 0.00453, and lambda is the smallest (the windmill branch, which
// the Newton iteration reached there too). Derivatives against central differences.
TEST(FlapLagTorsionBlade, MomentumInflowInSteepDescentIsTheSmallestRootOfItsEquation) {
  struct Case {
    double thrust, mu, alpha, root;
  };
  const Case cases[] = {{0.005, 0.02, -1.35, 0.013794295823158033},
                        {0.016, 0.055, -1.17, 0.012202603374521517},
                        {0.001, 0.001, -1.5611155778894472, -0.09820335461189733}};
  for (const Case& c : cases) {
    const double lambda = rotorsens::models::momentumInflow(c.thrust, c.mu, c.alpha);
    EXPECT_NEAR(lambda, c.root, 1e-13 * std::max(1.0, std::abs(c.root))) << c.thrust << " " << c.mu << " " << c.alpha;
    const AD lambda_ad = rotorsens::models::momentumInflow(AD(c.thrust, 3, 0), AD(c.mu, 3, 1), AD(c.alpha, 3, 2));
    EXPECT_NEAR(lambda_ad.value(), lambda, 1e-15);
    const double inputs[3] = {c.thrust, c.mu, c.alpha};
    for (int k = 0; k < 3; ++k) {
      double plus[3] = {inputs[0], inputs[1], inputs[2]}, minus[3] = {inputs[0], inputs[1], inputs[2]};
      const double step = 1e-7 * std::max(std::abs(inputs[k]), 1e-3);
      plus[k] += step;
      minus[k] -= step;
      const double fd = (rotorsens::models::momentumInflow(plus[0], plus[1], plus[2]) -
                         rotorsens::models::momentumInflow(minus[0], minus[1], minus[2])) /
                        (2 * step);
      EXPECT_NEAR(lambda_ad.derivatives()(k), fd, 1e-6 * std::max(1.0, std::abs(fd))) << "input " << k;
    }
  }
}

TEST(FlapLagTorsionBlade, HoverIsTimeInvariant) {
  FlapLagTorsionParameters<double> p;  // defaults: mu = 0
  const double inflow = rotorsens::models::momentumInflow(p.thrust_coefficient, 0.0, 0.0);
  const BladeControls<double> collective_only{0.18, 0.0, 0.0};
  State arbitrary;
  arbitrary << 0.1, 0.04, -0.05, 0.01, 0.2, -0.03;
  const State f0 = rotorsens::models::bladeStateDerivative(0.0, arbitrary, collective_only, inflow, p);
  for (double psi : {0.4, 1.9, 3.3, 5.1}) {
    const State f = rotorsens::models::bladeStateDerivative(psi, arbitrary, collective_only, inflow, p);
    EXPECT_LT((f - f0).norm(), 1e-13) << psi;
  }
  // Linearization about the hover equilibrium: constant, and the equilibrium is one.
  const State equilibrium = hoverEquilibrium(collective_only, inflow, p);
  EXPECT_LT(rotorsens::models::bladeStateDerivative(0.0, equilibrium, collective_only, inflow, p).norm(), 1e-12);
  const Matrix6 a0 = stateJacobianAD(0.0, equilibrium, collective_only, inflow, p);
  for (double psi : {1.0, 2.5, 4.0}) {
    EXPECT_LT(rotorsens::models::bladeStateDerivative(psi, equilibrium, collective_only, inflow, p).norm(), 1e-12);
    EXPECT_LT((stateJacobianAD(psi, equilibrium, collective_only, inflow, p) - a0).norm(), 1e-12) << psi;
  }
  // Steady hover: positive thrust, and the hub moments of one blade rotate with it (1/rev in the
  // nonrotating frame) so that their azimuth average, the rotor's mean moment, vanishes.
  double mean_roll = 0.0, mean_pitch = 0.0;
  const int samples = 16;
  for (int k = 0; k < samples; ++k) {
    const double psi = 2.0 * kPi * k / samples;
    const HubLoads<double> loads = rotorsens::models::bladeHubLoads(psi, equilibrium, collective_only, inflow, p);
    EXPECT_GT(loads.thrust, 0.0);
    mean_roll += loads.roll_moment / samples;
    mean_pitch += loads.pitch_moment / samples;
  }
  EXPECT_LT(std::abs(mean_roll), 1e-15);
  EXPECT_LT(std::abs(mean_pitch), 1e-15);
}

TEST(FlapLagTorsionBlade, HoverThrustMatchesBladeElementTheory) {
  // Near-rigid blade (stiff springs), no twist, tip loss, root cutout, drag or hinge offset, at
  // its hover equilibrium (where the inertial shear vanishes): classic blade-element theory gives
  // C_T = sigma a / 2 (theta / 3 - lambda / 2) to O(theta^2, lambda^2).
  FlapLagTorsionParameters<double> p;
  p.hinge_offset = 0.0;
  p.root_cutout = 0.0;
  p.tip_loss = 1.0;
  p.pretwist = 0.0;
  p.drag_coefficient = 0.0;
  p.cg_offset = 0.0;
  p.chord = 1e-9;  // no 3/4-chord or pitch-rate terms
  p.flap_frequency = 100.0;
  p.lag_frequency = 100.0;
  p.pitch_frequency = 100.0;
  const double theta = 0.02, inflow = 0.01;
  const BladeControls<double> controls{theta - p.pretwist * 0.75, 0.0, 0.0};
  const State equilibrium = hoverEquilibrium(controls, inflow, p);
  const double rotor_thrust =
      p.number_of_blades * rotorsens::models::bladeHubLoads(0.0, equilibrium, controls, inflow, p).thrust;
  const double classic = p.solidity * p.lift_curve_slope / 2.0 * (theta / 3.0 - inflow / 2.0);
  EXPECT_NEAR(rotor_thrust / classic, 1.0, 2e-3);
}


// ---------------------------------------------------------------------------------------------
// (e) Independent formulation. The header writes Euler's equation about the hinge point with the
// angular velocity vector and projects the moments on the hinge axes (FF-15). Here the same blade
// is written from scratch as a set of point masses whose positions come from the product of
// elementary rotation matrices; the equations are d'Alembert's principle in generalized
// coordinates, sum_i m_i a_i . dr_i/dq_j = Q_j, with dr_i/dq_j and the accelerations from exact
// derivatives of the rotation matrices, and the aerodynamic generalized forces from the partial
// velocities of the load points (virtual work), not from a moment projection. Untwisted blade with
// the cg on the feathering axis (point masses at +-k_m on the chord line), any other parameter.

Eigen::Matrix3d elementaryRotation(int axis, double angle, int derivative_order) {
  Eigen::Matrix3d rotation = Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
  Eigen::Matrix3d skew = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d u = Eigen::Vector3d::Unit(axis);
  skew << 0, -u(2), u(1), u(2), 0, -u(0), -u(1), u(0), 0;
  for (int k = 0; k < derivative_order; ++k) rotation = rotation * skew;  // d/da R(a) = R(a) [u]x
  return rotation;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& skew) { return Eigen::Vector3d(skew(2, 1), skew(0, 2), skew(1, 0)); }

/// Lagrange-form accelerations (beta'', zeta'', theta_e'') of the blade.
Eigen::Vector3d lagrangeAccelerations(double psi, const State& x, const BladeControls<double>& u, double inflow,
                                      const FlapLagTorsionParameters<double>& p) {
  // angles a = (flap, lag, pitch), their rates and prescribed accelerations; generalized q = (beta, zeta, theta_e)
  const double theta_c = u.collective + u.cosine_cyclic * std::cos(psi) + u.sine_cyclic * std::sin(psi);
  const double theta_c_rate = -u.cosine_cyclic * std::sin(psi) + u.sine_cyclic * std::cos(psi);
  const double theta_c_acc = -(u.cosine_cyclic * std::cos(psi) + u.sine_cyclic * std::sin(psi));
  const double angle[3] = {p.precone + x(1), p.presweep + x(3), theta_c + x(5)};
  const double rate[3] = {x(0), x(2), theta_c_rate + x(4)};
  // hub_from_blade = product of elementary rotations in sequence order; flap = rotation about -y by
  // beta, lag = about -z by zeta, pitch = about +x by theta.
  const int axis_of[3] = {1, 2, 0};
  const double sign_of[3] = {-1.0, -1.0, 1.0};
  int order[3];
  if (p.hinge_sequence == HingeSequence::kFlapLagPitch) {
    order[0] = 0; order[1] = 1; order[2] = 2;
  } else {
    order[0] = 0; order[1] = 2; order[2] = 1;
  }
  // R with derivative orders d[k] for angle k: product over the sequence, chain rule sign^d.
  const auto rotation = [&](const int d[3]) {
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    for (int position = 0; position < 3; ++position) {
      const int k = order[position];
      r = r * elementaryRotation(axis_of[k], sign_of[k] * angle[k], d[k]) * std::pow(sign_of[k], d[k]);
    }
    return r;
  };
  const int none[3] = {0, 0, 0};
  const Eigen::Matrix3d r0 = rotation(none);
  Eigen::Matrix3d r1[3], r2[3][3];
  for (int j = 0; j < 3; ++j) {
    int d[3] = {0, 0, 0};
    d[j] = 1;
    r1[j] = rotation(d);
    for (int k = 0; k < 3; ++k) {
      int dd[3] = {0, 0, 0};
      dd[j] += 1;
      dd[k] += 1;
      r2[j][k] = rotation(dd);
    }
  }
  Eigen::Matrix3d r_dot = Eigen::Matrix3d::Zero(), r_ddot_known = r1[2] * theta_c_acc;  // without q''
  for (int j = 0; j < 3; ++j) {
    r_dot += r1[j] * rate[j];
    for (int k = 0; k < 3; ++k) r_ddot_known += r2[j][k] * rate[j] * rate[k];
  }
  const int coordinate_of_angle[3] = {0, 1, 2};  // q = (beta, zeta, theta_e) <-> angles (flap, lag, pitch)
  const Eigen::Vector3d shaft(0, 0, 1), hinge(p.hinge_offset, p.torque_offset, 0);
  const double length = 1.0 - p.hinge_offset;
  Eigen::Matrix3d mass_matrix = Eigen::Matrix3d::Zero();
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  // Inertia: point masses.
  const auto& rule = rotorsens::models::detail::gaussLegendre<12>();
  const double mass_per_length = 3.0 / (length * length * length);
  for (int g = 0; g < 12; ++g) {
    const double xi = 0.5 * (1.0 + rule.node[g]) * length;
    for (double eta : {p.radius_of_gyration, -p.radius_of_gyration}) {
      const double m = 0.25 * rule.weight[g] * length * mass_per_length;
      const Eigen::Vector3d rho(xi, eta, 0.0);
      const Eigen::Vector3d r = hinge + r0 * rho, v_rel = r_dot * rho;
      const Eigen::Vector3d a_known = r_ddot_known * rho + 2.0 * shaft.cross(v_rel) + shaft.cross(shaft.cross(r));
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d partial_j = r1[j] * rho;
        force(coordinate_of_angle[j]) -= m * a_known.dot(partial_j);
        for (int k = 0; k < 3; ++k) mass_matrix(j, k) += m * (r1[k] * rho).dot(partial_j);
      }
    }
  }
  // Aerodynamics by virtual work of the section loads.
  const Eigen::Vector3d air(p.advance_ratio * std::cos(psi), -p.advance_ratio * std::sin(psi), -inflow);
  const Eigen::Matrix3d omega_skew = r_dot * r0.transpose();
  const Eigen::Vector3d omega = shaft + vee(omega_skew);
  const double rho_c = p.lock_number / p.lift_curve_slope;
  const auto strip = [&](double begin, double end, double lift_factor, const auto& gauss, int n) {
    for (int g = 0; g < n; ++g) {
      const double xi = begin + 0.5 * (end - begin) * (1.0 + gauss.node[g]);
      const double w = 0.5 * (end - begin) * gauss.weight[g];
      const Eigen::Vector3d ac(xi, p.ac_offset, 0.0), tq(xi, p.ac_offset - 0.5 * p.chord, 0.0);
      const Eigen::Vector3d chordwise = r0.col(1), normal = r0.col(2);
      const Eigen::Vector3d v = shaft.cross(hinge + r0 * tq) + r_dot * tq;
      const Eigen::Vector3d relative = air - v;
      const double ut = -relative.dot(chordwise), up = relative.dot(normal);
      const double speed = std::sqrt(ut * ut + up * up);
      const double cd = p.drag_coefficient + p.drag_alpha_coefficient * ut * up / (speed * speed);
      const double lift = 0.5 * lift_factor * rho_c * p.lift_curve_slope * ut * up;
      const double drag = 0.5 * rho_c * cd * speed * speed;
      const Eigen::Vector3d f = ((lift * up - drag * ut) * chordwise + (lift * ut + drag * up) * normal) / speed;
      const double spin = omega.dot(r0.col(0));
      const double moment = -lift_factor / 16.0 * p.noncirculatory_pitch_damping * p.lock_number * p.chord *
                            p.chord * ut * spin;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d partial_angular = vee(r1[j] * r0.transpose());
        force(coordinate_of_angle[j]) += w * (f.dot(r1[j] * ac) + moment * r0.col(0).dot(partial_angular));
      }
    }
  };
  strip(p.root_cutout - p.hinge_offset, p.tip_loss - p.hinge_offset, 1.0, rule, 12);
  strip(p.tip_loss - p.hinge_offset, length, 0.0, rotorsens::models::detail::gaussLegendre<4>(), 4);
  // Springs and dampers (FF-9).
  const auto nu = rotorsens::models::closedFormRotatingFrequencies(p);
  const double pitch_inertia = mass_per_length * p.radius_of_gyration * p.radius_of_gyration * length;
  force(0) -= p.flap_frequency * p.flap_frequency * x(1) + 2 * p.structural_damping * nu.flap_natural * x(0);
  force(1) -= p.lag_frequency * p.lag_frequency * x(3) +
              2 * p.structural_damping * nu.lag_natural * (1.0 + pitch_inertia) * x(2);
  force(2) -= pitch_inertia * (p.pitch_frequency * p.pitch_frequency * x(5) +
                               2 * p.structural_damping * nu.pitch_natural * x(4));
  return mass_matrix.ldlt().solve(force);
}

FlapLagTorsionParameters<double> lagrangeComparisonParameters(HingeSequence sequence) {
  GeneralPoint point;
  FlapLagTorsionParameters<double> p = point.p;
  p.pretwist = 0.0;
  p.cg_offset = 0.0;
  p.hinge_sequence = sequence;
  return p;
}

TEST(FlapLagTorsionBlade, NewtonEulerProjectionMatchesIndependentLagrangeFormulation) {
  for (HingeSequence sequence : {HingeSequence::kFlapPitchLag, HingeSequence::kFlapLagPitch}) {
    const FlapLagTorsionParameters<double> p = lagrangeComparisonParameters(sequence);
    GeneralPoint point;
    // Several states, including a large lag and pitch where the hinge axes are far from orthogonal.
    State states[3];
    states[0] = point.x;
    states[1] << -0.3, 0.2, 0.4, 0.3, -1.0, 0.4;
    states[2] << 0.0, 0.04, 0.0, 0.005, 0.0, -0.03;
    for (const State& x : states) {
      const State f = rotorsens::models::bladeStateDerivative(point.psi, x, point.controls, point.inflow, p);
      const Eigen::Vector3d lagrange = lagrangeAccelerations(point.psi, x, point.controls, point.inflow, p);
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(f(2 * j), lagrange(j), 1e-10 * std::max(1.0, std::abs(lagrange(j))))
            << "sequence " << static_cast<int>(sequence) << " coordinate " << j;
      }
      // Linearizations: AD of the Newton-Euler form against central differences of the Lagrange form.
      const Matrix6 ad = stateJacobianAD(point.psi, x, point.controls, point.inflow, p);
      for (int k = 0; k < 6; ++k) {
        State plus = x, minus = x;
        const double h = 1e-6;
        plus(k) += h;
        minus(k) -= h;
        const Eigen::Vector3d column = (lagrangeAccelerations(point.psi, plus, point.controls, point.inflow, p) -
                                        lagrangeAccelerations(point.psi, minus, point.controls, point.inflow, p)) /
                                       (2 * h);
        for (int j = 0; j < 3; ++j) {
          EXPECT_NEAR(ad(2 * j, k), column(j), 2e-6 * std::max(1.0, std::abs(column(j))))
              << "sequence " << static_cast<int>(sequence) << " row " << 2 * j << " col " << k;
        }
      }
    }
  }
}

// The static pitch coupling of the literal flap -> pitch -> lag sequence (docs FF-15a): in
// equilibrium, the hinge equations combine to
//   M_x = cos(zeta) k_theta theta_e + sin(zeta) (k_beta beta / cos(theta) + tan(theta) k_zeta zeta),
// M_x the blade-axis component of the external (aerodynamic + inertial) moment, so the pitch spring
// carries sin(zeta) times the flap spring moment. With the pitch last (flap -> lag -> pitch) it
// carries M_x alone. Both are checked at a hover equilibrium of the default blade.
TEST(FlapLagTorsionBlade, PitchSpringCarriesTheSweptFlapMomentOnlyForTheLiteralSequence) {
  for (HingeSequence sequence : {HingeSequence::kFlapPitchLag, HingeSequence::kFlapLagPitch}) {
    FlapLagTorsionParameters<double> p;
    p.hinge_sequence = sequence;
    const double inflow = rotorsens::models::momentumInflow(p.thrust_coefficient, 0.0, 0.0);
    const BladeControls<double> controls{0.18, 0.0, 0.0};
    const State x = hoverEquilibrium(controls, inflow, p);
    // External moment about the hinge = inertial moment of the blade (no hinge accelerations at
    // equilibrium) minus the aerodynamic one; compute M_x from the Lagrange form's residual pieces
    // via the identity above, using the generalized forces the model balances.
    const double beta = x(1), zeta = x(3), theta = controls.collective + x(5);
    const double k_beta = p.flap_frequency * p.flap_frequency, k_zeta = p.lag_frequency * p.lag_frequency;
    const double length = 1.0 - p.hinge_offset;
    const double k_theta = 3.0 * p.radius_of_gyration * p.radius_of_gyration / (length * length) *
                           p.pitch_frequency * p.pitch_frequency;
    const double swept_flap_moment = k_beta * beta / std::cos(theta) + std::tan(theta) * k_zeta * zeta;
    // d(theta_e)/d(zeta) of the quasi-static pitch balance: minus row 4's zeta column over its theta column.
    const Matrix6 a = stateJacobianAD(0.0, x, controls, inflow, p);
    const double static_coupling = -a(4, 3) / a(4, 5);
    if (sequence == HingeSequence::kFlapPitchLag) {
      EXPECT_GT(beta, 0.03);
      // dominated by -k_beta beta / k_theta (the swept flap moment); the rest is aerodynamic
      EXPECT_NEAR(static_coupling, -swept_flap_moment / k_theta, 0.1 * swept_flap_moment / k_theta);
    } else {
      EXPECT_LT(std::abs(static_coupling), 0.02 * swept_flap_moment / k_theta);
    }
  }
}

// (f) Second derivatives with a nested scalar, as the trim code needs them: d/dp of the Jacobian
// df/dx from one evaluation, against central differences of the (first-order) AD Jacobian.
TEST(FlapLagTorsionBlade, NestedAutoDiffSecondDerivativesMatchDifferencesOfTheJacobian) {
  using Inner = AD;
  using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, Eigen::Dynamic, 1>>;
  for (HingeSequence sequence : {HingeSequence::kFlapPitchLag, HingeSequence::kFlapLagPitch}) {
    GeneralPoint point;
    point.p.hinge_sequence = sequence;
    for (const std::string name : {"lag_frequency", "precone", "lock_number", "hinge_offset", "structural_damping"}) {
      FlapLagTorsionParameters<Outer> p_outer = rotorsens::models::castParameters<Outer>(point.p);
      EXPECT_EQ(p_outer.hinge_sequence, sequence);
      rotorsens::models::forEachParameter(p_outer, [&](const char* field, Outer& value) {
        if (name == field) {
          // inner derivative direction: the parameter; the outer value carries it too
          value = Outer(Inner(value.value().value(), 1, 0), Eigen::Matrix<Inner, Eigen::Dynamic, 1>::Zero(6));
        }
      });
      Eigen::Matrix<Outer, 6, 1> x_outer;
      for (int i = 0; i < 6; ++i) {
        Eigen::Matrix<Inner, Eigen::Dynamic, 1> seed = Eigen::Matrix<Inner, Eigen::Dynamic, 1>::Zero(6);
        seed(i) = Inner(1.0);
        x_outer(i) = Outer(Inner(point.x(i)), seed);
      }
      const BladeControls<Outer> controls{Outer(Inner(point.controls.collective)),
                                          Outer(Inner(point.controls.cosine_cyclic)),
                                          Outer(Inner(point.controls.sine_cyclic))};
      const Eigen::Matrix<Outer, 6, 1> f =
          rotorsens::models::bladeStateDerivative(Outer(Inner(point.psi)), x_outer, controls,
                                                  Outer(Inner(point.inflow)), p_outer);
      const double base = *parameterByName(point.p, name);
      const double step = 1e-5 * std::max(1.0, std::abs(base));
      FlapLagTorsionParameters<double> plus = point.p, minus = point.p;
      *parameterByName(plus, name) += step;
      *parameterByName(minus, name) -= step;
      const Matrix6 difference =
          (stateJacobianAD(point.psi, point.x, point.controls, point.inflow, plus) -
           stateJacobianAD(point.psi, point.x, point.controls, point.inflow, minus)) /
          (2 * step);
      const Matrix6 jacobian = stateJacobianAD(point.psi, point.x, point.controls, point.inflow, point.p);
      for (int i = 0; i < 6; ++i) {
        ASSERT_EQ(f(i).derivatives().size(), 6);
        for (int j = 0; j < 6; ++j) {
          const Inner& entry = f(i).derivatives()(j);
          EXPECT_NEAR(entry.value(), jacobian(i, j), 1e-12 * std::max(1.0, std::abs(jacobian(i, j))));
          const double second = entry.derivatives().size() ? entry.derivatives()(0) : 0.0;
          EXPECT_NEAR(second, difference(i, j), 1e-6 * std::max(1.0, std::abs(second)))
              << name << " " << i << "," << j;
        }
      }
    }
  }
}

// (g) The hinge sequence is a configuration field: not listed, but copied by castParameters, and it
// changes the model.
TEST(FlapLagTorsionBlade, HingeSequenceIsCopiedAndMatters) {
  FlapLagTorsionParameters<double> p;
  p.hinge_sequence = HingeSequence::kFlapLagPitch;
  int listed = 0;
  rotorsens::models::forEachParameter(p, [&](const char*, double&) { ++listed; });
  EXPECT_EQ(listed, rotorsens::models::kFlapLagTorsionParameterCount);
  EXPECT_EQ(rotorsens::models::castParameters<AD>(p).hinge_sequence, HingeSequence::kFlapLagPitch);
  EXPECT_EQ(rotorsens::models::castParameters<double>(p).hinge_sequence, HingeSequence::kFlapLagPitch);
  EXPECT_EQ(FlapLagTorsionParameters<double>().hinge_sequence, HingeSequence::kFlapPitchLag);
  GeneralPoint point;
  FlapLagTorsionParameters<double> other = point.p;
  other.hinge_sequence = HingeSequence::kFlapLagPitch;
  const State a = rotorsens::models::bladeStateDerivative(point.psi, point.x, point.controls, point.inflow, point.p);
  const State b = rotorsens::models::bladeStateDerivative(point.psi, point.x, point.controls, point.inflow, other);
  EXPECT_GT((a - b).norm(), 1e-3);
}

}  // namespace
