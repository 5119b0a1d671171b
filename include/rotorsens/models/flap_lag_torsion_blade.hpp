// Rigid flap-lag-torsion blade of a hingeless rotor in forward flight (paper Eq. 35 / A3).
//
// The paper's own equations (its Ref. 24) are not available; this model is derived from first
// principles in docs/forward_flight_model.md, and the comments below cite its equations (FF-n).
// Everything is templated on the scalar S so that the same code gives values (S = double) and,
// through automatic differentiation (Eigen::AutoDiffScalar), the linearization dA/dx about the
// trimmed response and all parameter derivatives dA/dp.
//
// Nondimensionalization (FF-0): lengths by R, time by 1/Omega (Omega = 1, one revolution = 2*pi),
// moments by I_beta*Omega^2 (I_beta = flap inertia of the blade about the hinge), so that the
// air density times chord is rho*c = gamma / a.
#pragma once

#include <cmath>
#include <complex>
#include <type_traits>
#include <vector>

#include <Eigen/Dense>

#include "rotorsens/gauss_legendre.hpp"

namespace rotorsens {
namespace models {

/// Order of the three root rotations from the hub (undeformed) frame to the blade (deformed)
/// frame (FF-2). A configuration choice, not a differentiable parameter: it is not listed by
/// forEachParameter, but castParameters copies it.
enum class HingeSequence : int {
  /// Paper, Appendix assumption 2, read literally: flap about the hub lateral axis, then pitch about
  /// the flapped feathering axis, then lag about the pitched normal axis. The lag hinge is outboard
  /// of the pitch bearing: the lag hinge pitches with the blade, and a lagged blade is swept
  /// relative to the feathering axis (default).
  kFlapPitchLag = 0,
  /// Flap, then lag about the flapped normal axis, then pitch (and elastic twist) about the
  /// deformed blade axis: the feathering axis is swept with the lagged blade and the lag hinge does
  /// not pitch. The usual ordering of elastic-blade theories (twist about the deformed elastic axis).
  kFlapLagPitch = 1,
};

/// All model parameters, nondimensional: lengths / R, frequencies in per rev (Omega = 1), angles
/// in rad. Defaults are the paper's Table 2 plus documented BO-105-like values for the column that
/// was lost from Table 2 (ERRATA 14; see docs/forward_flight_model.md, "Parameter values").
///
/// Spring constants are given as nonrotating frequencies (FF-9):
///   k_beta  / (Omega^2 I_beta)  = flap_frequency^2   (Table 2: 0.2634 = 0.5132^2)
///   k_zeta  / (Omega^2 I_beta)  = lag_frequency^2    (Table 2: 0.4956 = 0.704^2)
///   k_theta / (Omega^2 I_theta) = pitch_frequency^2  (Table 2: 9.1953 = 3.03237^2)
/// with I_theta = m k_m^2 (1 - e) the blade's pitch inertia about the feathering axis (FF-8).
template <class S>
struct FlapLagTorsionParameters {
  S lock_number = S(5.5);             ///< gamma = rho a c R^4 / I_beta (BO-105-like, assumed)
  S solidity = S(0.070);              ///< sigma = N c / (pi R); used for load coefficients only
  S lift_curve_slope = S(5.73);       ///< a, per rad (BO-105-like, assumed)
  S drag_coefficient = S(0.01);       ///< c_d0, profile drag coefficient (Table 2)
  S drag_alpha_coefficient = S(0.0);  ///< c_d_alpha: c_d = c_d0 + c_d_alpha * alpha (per rad)
  S tip_loss = S(0.97);               ///< B: lift acts on r in [root, B], drag on [root, 1]
  S root_cutout = S(0.05);            ///< e_rc / R: lift and drag start here; needs e_rc >= e_fa_x
  S hinge_offset = S(0.05);           ///< e_fa_x / R: common flap/pitch/lag hinge (assumed)
  S torque_offset = S(0.0);           ///< e_fa_y / R: feathering axis ahead of rotor centre
  S cg_offset = S(-0.00006);          ///< e_cg / R: section cg ahead of the feathering axis
  S ac_offset = S(0.0);               ///< e_ac / R: aerodynamic centre ahead of feathering axis
  S precone = S(0.0);                 ///< beta_p, rad, positive up
  S presweep = S(0.0);                ///< zeta_s, rad, positive lag (swept back)
  S pretwist = S(-0.0392699081698724);  ///< theta_tw, rad per unit radius (-2.25 deg), nose up
  S chord = S(0.055);                 ///< c / R
  S structural_damping = S(0.03);     ///< xi_s: fraction of critical of each rotating in-vacuo mode (FF-9)
  S radius_of_gyration = S(0.01295);  ///< k_m / R: polar radius of gyration about feathering axis
  S flap_frequency = S(0.5132);       ///< omega_beta, nonrotating, per rev
  S lag_frequency = S(0.704);         ///< omega_zeta, nonrotating, per rev
  S pitch_frequency = S(3.03237);     ///< omega_theta, nonrotating, per rev
  S number_of_blades = S(4.0);        ///< N (a real number so that it can be listed with the rest)
  S advance_ratio = S(0.0);           ///< mu = V cos(alpha) / (Omega R)
  S thrust_coefficient = S(0.005);    ///< C_T target of the trim, T / (rho pi R^2 (Omega R)^2)
  S shaft_angle = S(0.0);             ///< alpha, rad, positive when the shaft tilts nose down
  S noncirculatory_pitch_damping = S(1.0);  ///< factor on the thin-airfoil pitch-rate moment FF-14
  /// Kinematic variant (FF-2); configuration only, not listed by forEachParameter.
  HingeSequence hinge_sequence = HingeSequence::kFlapPitchLag;
};

/// Number of fields listed by forEachParameter.
constexpr int kFlapLagTorsionParameterCount = 25;

namespace detail {
// One list of fields serves both the const and the non-const forEachParameter.
template <class P, class F>
void visitFlapLagTorsionParameters(P& p, F&& f) {
  f("lock_number", p.lock_number);
  f("solidity", p.solidity);
  f("lift_curve_slope", p.lift_curve_slope);
  f("drag_coefficient", p.drag_coefficient);
  f("drag_alpha_coefficient", p.drag_alpha_coefficient);
  f("tip_loss", p.tip_loss);
  f("root_cutout", p.root_cutout);
  f("hinge_offset", p.hinge_offset);
  f("torque_offset", p.torque_offset);
  f("cg_offset", p.cg_offset);
  f("ac_offset", p.ac_offset);
  f("precone", p.precone);
  f("presweep", p.presweep);
  f("pretwist", p.pretwist);
  f("chord", p.chord);
  f("structural_damping", p.structural_damping);
  f("radius_of_gyration", p.radius_of_gyration);
  f("flap_frequency", p.flap_frequency);
  f("lag_frequency", p.lag_frequency);
  f("pitch_frequency", p.pitch_frequency);
  f("number_of_blades", p.number_of_blades);
  f("advance_ratio", p.advance_ratio);
  f("thrust_coefficient", p.thrust_coefficient);
  f("shaft_angle", p.shaft_angle);
  f("noncirculatory_pitch_damping", p.noncirculatory_pitch_damping);
}
}  // namespace detail

/// Calls f("snake_case_name", field) for every parameter, in declaration order.
template <class S, class F>
void forEachParameter(FlapLagTorsionParameters<S>& p, F&& f) {
  detail::visitFlapLagTorsionParameters(p, f);
}

/// Read-only overload: f("snake_case_name", const field&).
template <class S, class F>
void forEachParameter(const FlapLagTorsionParameters<S>& p, F&& f) {
  detail::visitFlapLagTorsionParameters(p, f);
}

/// Copies every parameter into another scalar type (e.g. double -> AutoDiffScalar), T(value), and
/// the configuration fields that forEachParameter does not list (hinge_sequence).
template <class T, class S>
FlapLagTorsionParameters<T> castParameters(const FlapLagTorsionParameters<S>& source) {
  FlapLagTorsionParameters<T> target;
  target.hinge_sequence = source.hinge_sequence;
  T* slots[kFlapLagTorsionParameterCount];
  int count = 0;
  forEachParameter(target, [&](const char*, T& field) { slots[count++] = &field; });
  count = 0;
  forEachParameter(source, [&](const char*, const S& field) { *slots[count++] = T(field); });
  return target;
}

/// The parameters in an AD scalar with `count` directions on every field (the uniform seeding the
/// evaluation discipline needs) and unit direction first + k on the field selected[k]
/// (indices in forEachParameter order). `zero` makes a zero gradient of `count` directions.
template <class T, class S, class ZeroGradient>
FlapLagTorsionParameters<T> seededParameters(const FlapLagTorsionParameters<S>& source,
                                             const std::vector<int>& selected, int first, ZeroGradient&& zero) {
  FlapLagTorsionParameters<T> target = castParameters<T>(source);
  T* fields[kFlapLagTorsionParameterCount];
  int count = 0;
  forEachParameter(target, [&](const char*, T& field) { fields[count++] = &field; });
  for (T* field : fields) field->derivatives() = zero();
  for (size_t k = 0; k < selected.size(); ++k) fields[selected[k]]->derivatives()(first + static_cast<int>(k)) = 1.0;
  return target;
}

/// Swashplate controls, rad. Rigid pitch of a section at radius r (FF-3):
///   theta(psi, r) = collective + cosine_cyclic cos(psi) + sine_cyclic sin(psi)
///                   + theta_e + pretwist * (r - 0.75),
/// i.e. the collective is the pitch at the 3/4-radius station.
template <class S>
struct BladeControls {
  S collective;
  S cosine_cyclic;
  S sine_cyclic;
};

/// One blade's contribution to the rotor loads at azimuth psi (FF-17..FF-19). The rotor values are
/// the azimuth averages times N, e.g. rotor C_T = (1/2pi) Int_0^2pi N * thrust dpsi
/// (equivalently the sum over the N blades at psi + 2 pi m / N, averaged over psi).
/// These are the complete loads the blade exerts on the rotating hub (aerodynamic + inertial,
/// transmitted through the hinges and springs), normalized by rho pi R^2 (Omega R)^2 (force)
/// and rho pi R^2 (Omega R)^2 R (moments), in the nonrotating shaft frame:
///   thrust       along the shaft, positive up;
///   roll_moment  about the forward axis, positive advancing side (psi = 90 deg) down;
///   pitch_moment about the lateral axis, positive nose (psi = 180 deg side) up.
/// They are proportional to a*sigma/(N*gamma) and are undefined for lock_number = 0.
template <class S>
struct HubLoads {
  S thrust;
  S roll_moment;
  S pitch_moment;
};

/// Closed-form rotating natural frequencies without aerodynamics (FF-20..FF-22), per rev.
/// Exact for the decoupled configuration (cg_offset = precone = presweep = pretwist =
/// torque_offset = 0, zero controls, x = 0), where each mode is a damped oscillator
/// q'' + 2 decay q' + natural^2 q = 0 with eigenvalues -decay +- i sqrt(natural^2 - decay^2).
template <class S>
struct RotatingNaturalFrequencies {
  S flap_natural, lag_natural, pitch_natural;  ///< undamped nu_beta, nu_zeta, nu_theta
  S flap_decay, lag_decay, pitch_decay;        ///< minus the real parts of the eigenvalues
  S flap_damped() const { return damped(flap_natural, flap_decay); }
  S lag_damped() const { return damped(lag_natural, lag_decay); }
  S pitch_damped() const { return damped(pitch_natural, pitch_decay); }

 private:
  static S damped(const S& natural, const S& decay) {
    using std::sqrt;
    const S natural_squared = natural * natural;
    const S decay_squared = decay * decay;
    const S difference = natural_squared - decay_squared;
    return sqrt(difference);
  }
};

namespace detail {

template <class S>
using Vector3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Matrix3 = Eigen::Matrix<S, 3, 3>;

// Evaluation discipline for Eigen::AutoDiffScalar<VectorXd>: it builds lazy expressions and
// cannot reconcile an unevaluated product whose derivative vector is empty (a constant, e.g. an
// unseeded parameter) with an operand that carries derivatives; Eigen's own cross() does exactly
// that. Hence every scalar product and quotient below goes through product()/quotient(), which
// evaluate to a plain S, and sums only combine plain values. For S = double these are no-ops.

template <class S>
S product(const S& a) {
  return a;
}

template <class S, class... Rest>
S product(const S& a, const S& b, const Rest&... rest) {
  const S ab = a * b;
  return product(ab, rest...);
}

template <class S>
S quotient(const S& numerator, const S& denominator) {
  const S result = numerator / denominator;
  return result;
}

template <class S>
Vector3<S> cross(const Vector3<S>& a, const Vector3<S>& b) {
  return Vector3<S>(product(a(1), b(2)) - product(a(2), b(1)),
                    product(a(2), b(0)) - product(a(0), b(2)),
                    product(a(0), b(1)) - product(a(1), b(0)));
}

/// Spring plus viscous structural damping moment per unit inertia (FF-9):
/// -(w^2 q + 2 xi nu q'), w the nonrotating spring frequency, nu the rotating in-vacuo frequency.
template <class S>
S springMoment(const S& frequency, const S& damping_ratio, const S& damping_frequency, const S& deflection,
               const S& rate) {
  const S stiffness_term = product(frequency, frequency, deflection);
  const S damping_term = product(S(2), damping_ratio, damping_frequency, rate);
  return -(stiffness_term + damping_term);
}

}  // namespace detail

/// Rotating natural frequencies and decay rates without aerodynamics, per rev (FF-20..FF-22);
/// exact for the decoupled configuration described at RotatingNaturalFrequencies.
template <class S>
RotatingNaturalFrequencies<S> closedFormRotatingFrequencies(const FlapLagTorsionParameters<S>& p) {
  using detail::product;
  using detail::quotient;
  using std::sqrt;
  const S length = S(1) - p.hinge_offset;
  const S offset_stiffness = quotient(product(S(1.5), p.hinge_offset), length);  // e S_beta / I_beta (FF-20)
  const S pitch_inertia =
      quotient(product(S(3), p.radius_of_gyration, p.radius_of_gyration), product(length, length));
  const S lag_inertia = S(1) + pitch_inertia;  // the chordwise mass adds to the lag inertia (FF-21)
  const S flap_spring = product(p.flap_frequency, p.flap_frequency);
  const S lag_spring = product(p.lag_frequency, p.lag_frequency);
  const S pitch_spring = product(p.pitch_frequency, p.pitch_frequency);
  RotatingNaturalFrequencies<S> result;
  result.flap_natural = sqrt(S(S(1) + flap_spring + offset_stiffness));
  result.lag_natural = sqrt(quotient(S(lag_spring + offset_stiffness), lag_inertia));
  result.pitch_natural = sqrt(S(pitch_spring + S(1)));  // propeller moment adds 1 (FF-22)
  // xi_s is the fraction of critical damping of each rotating in-vacuo mode (FF-9).
  result.flap_decay = product(p.structural_damping, result.flap_natural);
  result.lag_decay = product(p.structural_damping, result.lag_natural);
  result.pitch_decay = product(p.structural_damping, result.pitch_natural);
  return result;
}

namespace detail {

using rotorsens::GaussLegendreRule;
using rotorsens::gaussLegendre;

constexpr int kSpanPoints = 12;  // lifting span and mass integrals (smooth integrands)
constexpr int kTipPoints = 4;    // drag-only tip region [B, 1]
constexpr double kCollectiveReferenceRadius = 0.75;  // FF-3

/// Section twist relative to the pitch bearing at distance xi from the hinge (FF-3).
template <class S>
S sectionTwist(const S& xi, const FlapLagTorsionParameters<S>& p) {
  const S radius = p.hinge_offset + xi;
  return product(p.pretwist, S(radius - S(kCollectiveReferenceRadius)));
}

/// Mass properties of the blade about the hinge point, in blade axes (FF-7, FF-8).
template <class S>
struct BladeInertia {
  S mass;                   ///< blade mass, units I_beta / R^2
  S pitch_inertia;          ///< I_theta = m k_m^2 L about the feathering axis
  Vector3<S> first_moment;  ///< Int rho dm
  Matrix3<S> inertia;       ///< Int (|rho|^2 1 - rho rho^T) dm
};

template <class S>
BladeInertia<S> bladeInertia(const FlapLagTorsionParameters<S>& p) {
  using std::cos;
  using std::sin;
  const S length = S(1) - p.hinge_offset;
  // Uniform mass per unit length, fixed by I_beta = Int xi^2 m dxi = 1 (FF-7).
  const S mass_per_length = quotient(S(3), product(length, length, length));
  const S k2 = product(p.radius_of_gyration, p.radius_of_gyration);
  BladeInertia<S> result;
  result.mass = product(mass_per_length, length);
  result.pitch_inertia = product(mass_per_length, k2, length);
  result.first_moment.setZero();
  Matrix3<S> second_moment = Matrix3<S>::Zero();  // Int rho rho^T dm
  const Vector3<S> spanwise(S(1), S(0), S(0));
  const GaussLegendreRule<kSpanPoints>& rule = gaussLegendre<kSpanPoints>();
  for (int g = 0; g < kSpanPoints; ++g) {
    const S xi = product(S(0.5 * (1.0 + rule.node[g])), length);
    const S w = product(S(0.5 * rule.weight[g]), length, mass_per_length);
    const S twist = sectionTwist(xi, p);
    const S cos_twist = cos(twist), sin_twist = sin(twist);
    const Vector3<S> chordwise(S(0), cos_twist, sin_twist);
    // Thin section: mass on the chord line with Int eta = e_cg and Int eta^2 = k_m^2 (FF-7).
    const S w_xi = product(w, xi);
    const S w_cg = product(w, p.cg_offset);
    const S w_xi_xi = product(w_xi, xi);
    const S w_xi_cg = product(w_xi, p.cg_offset);
    const S w_k2 = product(w, k2);
    result.first_moment += w_xi * spanwise + w_cg * chordwise;
    second_moment += w_xi_xi * (spanwise * spanwise.transpose()) +
                     w_xi_cg * (spanwise * chordwise.transpose() + chordwise * spanwise.transpose()) +
                     w_k2 * (chordwise * chordwise.transpose());
  }
  const S trace = second_moment(0, 0) + second_moment(1, 1) + second_moment(2, 2);
  result.inertia = trace * Matrix3<S>::Identity() - second_moment;
  return result;
}

/// Section geometry at one Gauss point of a strip-theory span (FF-3, FF-13): distance from the
/// hinge, quadrature weight and the pretwist's direction cosines.
template <class S>
struct SpanStation {
  S xi;
  S weight;
  S cos_twist;
  S sin_twist;
};

/// The Gauss stations of the span [xi_begin, xi_end] (FF-13).
template <class S, int N>
void spanStations(const S& xi_begin, const S& xi_end, const FlapLagTorsionParameters<S>& p,
                  SpanStation<S> (&stations)[N]) {
  using std::cos;
  using std::sin;
  const GaussLegendreRule<N>& rule = gaussLegendre<N>();
  const S half_span = product(S(0.5), S(xi_end - xi_begin));
  for (int g = 0; g < N; ++g) {
    SpanStation<S>& station = stations[g];
    station.xi = xi_begin + product(half_span, S(1.0 + rule.node[g]));
    station.weight = product(half_span, S(rule.weight[g]));
    const S twist = sectionTwist(station.xi, p);
    station.cos_twist = cos(twist);
    station.sin_twist = sin(twist);
  }
}

}  // namespace detail

/// Everything of the blade equations that depends on the parameters alone, not on the azimuth,
/// the state or the controls: mass properties (FF-7, FF-8), rotating in-vacuo frequencies
/// (FF-20..FF-22) and the strip-theory stations (FF-13). The equations are evaluated thousands
/// of times per revolution at one parameter point, so computing these once per point (and, for
/// automatic differentiation, in a scalar that carries only the parameter directions) removes
/// most of the work that does not depend on the state.
template <class S>
struct BladeProperties {
  detail::BladeInertia<S> inertia;
  RotatingNaturalFrequencies<S> rotating;
  detail::SpanStation<S> lifting_span[detail::kSpanPoints];  ///< [e_rc, B]: lift and drag
  detail::SpanStation<S> tip_span[detail::kTipPoints];       ///< [B, 1]: drag only
};

/// Calls f(scalar) for every scalar of the properties, in a fixed order (for casts).
template <class Properties, class F>
void forEachPropertyScalar(Properties& q, F&& f) {
  f(q.inertia.mass);
  f(q.inertia.pitch_inertia);
  for (int i = 0; i < 3; ++i) f(q.inertia.first_moment(i));
  for (int i = 0; i < 9; ++i) f(q.inertia.inertia(i));
  f(q.rotating.flap_natural), f(q.rotating.lag_natural), f(q.rotating.pitch_natural);
  f(q.rotating.flap_decay), f(q.rotating.lag_decay), f(q.rotating.pitch_decay);
  for (auto& station : q.lifting_span) f(station.xi), f(station.weight), f(station.cos_twist), f(station.sin_twist);
  for (auto& station : q.tip_span) f(station.xi), f(station.weight), f(station.cos_twist), f(station.sin_twist);
}

template <class S>
BladeProperties<S> bladeProperties(const FlapLagTorsionParameters<S>& p) {
  BladeProperties<S> q;
  q.inertia = detail::bladeInertia(p);
  q.rotating = closedFormRotatingFrequencies(p);
  // The lifting span is [e_rc, B] (FF-13); the model requires e_rc >= e_fa_x (the aerodynamic
  // blade starts outboard of the hinge), so no branch is needed and d/d(e_rc) is smooth.
  const S length = S(1) - p.hinge_offset;
  detail::spanStations<S, detail::kSpanPoints>(S(p.root_cutout - p.hinge_offset), S(p.tip_loss - p.hinge_offset),
                                               p, q.lifting_span);
  detail::spanStations<S, detail::kTipPoints>(S(p.tip_loss - p.hinge_offset), length, p, q.tip_span);
  return q;
}

/// The same properties in another scalar, T(value) per entry (e.g. double -> AutoDiffScalar with
/// no derivatives, or a parameter-direction scalar -> a nested one).
template <class T, class S>
BladeProperties<T> castProperties(const BladeProperties<S>& source) {
  BladeProperties<T> target;
  constexpr int kScalars = 2 + 3 + 9 + 6 + 4 * (detail::kSpanPoints + detail::kTipPoints);
  const S* values[kScalars];
  int count = 0;
  forEachPropertyScalar(source, [&](const S& v) { values[count++] = &v; });
  count = 0;
  forEachPropertyScalar(target, [&](T& v) { v = T(*values[count++]); });
  return target;
}

namespace detail {

/// Solves M a = b for a 3x3 matrix by Cramer's rule: no pivoting branches, AD friendly. The
/// generalized mass matrix FF-15 is symmetric positive definite, so the determinant is positive.
template <class S>
Vector3<S> solve3x3(const Matrix3<S>& m, const Vector3<S>& b) {
  // cofactor(i, j) = m(i+1, j+1) m(i+2, j+2) - m(i+1, j+2) m(i+2, j+1), indices mod 3
  Matrix3<S> cofactor;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      cofactor(i, j) = product(m(i1, j1), m(i2, j2)) - product(m(i1, j2), m(i2, j1));
    }
  }
  const S determinant = m.row(0).dot(cofactor.row(0));
  const S inverse_determinant = quotient(S(1), determinant);
  // inverse = adjugate / det, adjugate = cofactor^T
  const Vector3<S> adjugate_b = cofactor.transpose() * b;
  return inverse_determinant * adjugate_b;
}

/// Aerodynamic load resultants in blade axes: force and moment about the hinge point.
template <class S>
struct AerodynamicLoads {
  Vector3<S> force;
  Vector3<S> moment;
};

/// The relative wind at one strip-theory station (FF-10, FF-11): the section's axes (pretwist,
/// FF-3) and aerodynamic centre, and the air's velocity relative to the 3/4-chord point resolved
/// into U_T (towards the leading edge) and U_P (positive for positive incidence). One function
/// for the loads (accumulateStripLoads) and for where a station meets reverse flow
/// (spanRelativeWind: the quadrature of Eq. 24 is told of the azimuths where U_T vanishes).
template <class S>
struct StationWind {
  Vector3<S> chordwise;           ///< towards the leading edge
  Vector3<S> normal;              ///< spanwise x chordwise
  Vector3<S> aerodynamic_centre;  ///< from the hinge, blade axes
  S tangential;                   ///< U_T: air arriving at the leading edge
  S perpendicular;                ///< U_P: positive for positive incidence
};

/// three_quarter_chord_offset = e_ac - c/2 (computed once per span by the caller).
template <class S>
StationWind<S> stationWind(const SpanStation<S>& station, const S& three_quarter_chord_offset,
                           const Vector3<S>& hinge_velocity_blade, const Vector3<S>& air_velocity_blade,
                           const Vector3<S>& omega_blade, const FlapLagTorsionParameters<S>& p) {
  const Vector3<S> spanwise(S(1), S(0), S(0));
  StationWind<S> wind;
  wind.chordwise = Vector3<S>(S(0), station.cos_twist, station.sin_twist);
  wind.normal = Vector3<S>(S(0), -station.sin_twist, station.cos_twist);
  // Lift acts at the ac; the angle of attack is taken at the 3/4-chord point (FF-10).
  wind.aerodynamic_centre = station.xi * spanwise + p.ac_offset * wind.chordwise;
  const Vector3<S> three_quarter_chord = station.xi * spanwise + three_quarter_chord_offset * wind.chordwise;
  const Vector3<S> section_velocity = hinge_velocity_blade + cross(omega_blade, three_quarter_chord);
  const Vector3<S> relative_air = air_velocity_blade - section_velocity;  // FF-11
  wind.tangential = -relative_air.dot(wind.chordwise);
  wind.perpendicular = relative_air.dot(wind.normal);
  return wind;
}

/// Adds the strip-theory loads of the span xi in [xi_begin, xi_end] (FF-10..FF-14).
/// lift_factor = 1 on the lifting span, 0 on the tip-loss region where only drag acts.
template <class S, int N>
void accumulateStripLoads(const SpanStation<S> (&stations)[N], double lift_factor,
                          const Vector3<S>& hinge_velocity_blade, const Vector3<S>& air_velocity_blade,
                          const Vector3<S>& omega_blade, const FlapLagTorsionParameters<S>& p,
                          AerodynamicLoads<S>& loads) {
  using std::sqrt;
  const S rho_chord = quotient(p.lock_number, p.lift_curve_slope);  // rho c = gamma / a (FF-0)
  const S half_lift_factor = product(S(0.5 * lift_factor), rho_chord, p.lift_curve_slope);
  const S half_rho_chord = product(S(0.5), rho_chord);
  // Thin-airfoil pitch-rate damping coefficient rho a c^3 / 16 = gamma c^2 / 16 (FF-14).
  const S pitch_rate_coefficient =
      product(S(-lift_factor / 16.0), p.noncirculatory_pitch_damping, p.lock_number, p.chord, p.chord);
  const S three_quarter_chord_offset = p.ac_offset - product(S(0.5), p.chord);
  const Vector3<S> spanwise(S(1), S(0), S(0));
  for (int g = 0; g < N; ++g) {
    const S& weight = stations[g].weight;
    const StationWind<S> wind =
        stationWind(stations[g], three_quarter_chord_offset, hinge_velocity_blade, air_velocity_blade, omega_blade, p);
    const Vector3<S>& chordwise = wind.chordwise;
    const Vector3<S>& normal = wind.normal;
    const Vector3<S>& aerodynamic_centre = wind.aerodynamic_centre;
    const S& tangential = wind.tangential;
    const S& perpendicular = wind.perpendicular;
    const S speed_squared = product(tangential, tangential) + product(perpendicular, perpendicular);
    const S speed = sqrt(speed_squared);
    const S inverse_speed = quotient(S(1), speed);
    // c_l = a sin(alpha)cos(alpha): linear a*alpha for small alpha, smooth in reverse flow.
    const S tangential_perpendicular = product(tangential, perpendicular);
    const S sin_cos_alpha = quotient(tangential_perpendicular, speed_squared);
    const S drag_coefficient = p.drag_coefficient + product(p.drag_alpha_coefficient, sin_cos_alpha);
    const S lift = product(half_lift_factor, tangential_perpendicular);  // FF-12
    const S drag = product(half_rho_chord, drag_coefficient, speed_squared);
    // Lift normal to the relative wind, drag along it (FF-12).
    const S chordwise_force =
        product(S(product(lift, perpendicular) - product(drag, tangential)), inverse_speed);
    const S normal_force = product(S(product(lift, tangential) + product(drag, perpendicular)), inverse_speed);
    const Vector3<S> section_force = chordwise_force * chordwise + normal_force * normal;
    const S pitch_rate_moment = product(pitch_rate_coefficient, tangential, omega_blade(0));  // FF-14
    loads.force += weight * section_force;
    const Vector3<S> section_moment = cross(aerodynamic_centre, section_force) + pitch_rate_moment * spanwise;
    loads.moment += weight * section_moment;
  }
}

/// Everything the blade equations produce at one instant.
template <class S>
struct BladeEvaluation {
  Vector3<S> generalized_acceleration;  ///< (beta'', zeta'', theta_e'')
  HubLoads<S> hub_loads;
};

/// The blade's rotations, angular velocity and hinge motion at one instant (FF-1..FF-6), in hub
/// rotating components: shared by the equations (evaluateBlade) and the stations' relative wind
/// (spanRelativeWind), so that both see the same kinematics.
template <class S>
struct BladeKinematics {
  S cos_psi, sin_psi;
  Vector3<S> flap_axis, pitch_axis, lag_axis;  ///< unit hinge axes in hub components
  Matrix3<S> hub_from_blade, blade_from_hub;
  Vector3<S> omega;                        ///< angular velocity (Omega = 1 plus the hinge rates)
  Vector3<S> alpha_without_accelerations;  ///< angular acceleration less the generalized accelerations' part
  Vector3<S> hinge_position, hinge_velocity, hinge_acceleration;  ///< hinge point P on the rotating hub
  Vector3<S> omega_blade, hinge_velocity_blade;                   ///< omega and the hinge velocity in blade axes
};

template <class S>
BladeKinematics<S> bladeKinematics(const S& psi, const Eigen::Matrix<S, 6, 1>& x, const BladeControls<S>& controls,
                                   const FlapLagTorsionParameters<S>& p) {
  using std::cos;
  using std::sin;
  BladeKinematics<S> k;
  const S flap_rate = x(0), flap_deflection = x(1);
  const S lag_rate = x(2), lag_deflection = x(3);
  const S elastic_pitch_rate = x(4), elastic_pitch = x(5);
  k.cos_psi = cos(psi);
  k.sin_psi = sin(psi);
  const S& cos_psi = k.cos_psi;
  const S& sin_psi = k.sin_psi;

  // Prescribed swashplate pitch and its rates (FF-3).
  const S cyclic_cosine_part = product(controls.cosine_cyclic, cos_psi);
  const S cyclic_sine_part = product(controls.sine_cyclic, sin_psi);
  const S control_pitch = controls.collective + cyclic_cosine_part + cyclic_sine_part;
  const S control_pitch_rate = product(controls.sine_cyclic, cos_psi) - product(controls.cosine_cyclic, sin_psi);
  const S control_pitch_acceleration = -(cyclic_cosine_part + cyclic_sine_part);

  // Three successive rotations from the hub rotating frame to the blade frame (FF-1, FF-2).
  const S flap = p.precone + flap_deflection;
  const S pitch = control_pitch + elastic_pitch;
  const S pitch_rate = control_pitch_rate + elastic_pitch_rate;
  const S lag = p.presweep + lag_deflection;
  const S cf = cos(flap), sf = sin(flap), cp = cos(pitch), sp = sin(pitch), cl = cos(lag), sl = sin(lag);
  k.flap_axis = Vector3<S>(S(0), S(-1), S(0));  // positive flap up
  const Vector3<S>& flap_axis = k.flap_axis;
  const Vector3<S> flapped_x(cf, S(0), sf);
  const Vector3<S> flapped_y(S(0), S(1), S(0));
  const Vector3<S> flapped_z(-sf, S(0), cf);
  Vector3<S>& pitch_axis = k.pitch_axis;
  Vector3<S>& lag_axis = k.lag_axis;
  Vector3<S> second_axis, third_axis;  // the 2nd and 3rd rotation axes of the sequence
  S second_rate, third_rate;
  Matrix3<S>& hub_from_blade = k.hub_from_blade;
  if (p.hinge_sequence == HingeSequence::kFlapLagPitch) {
    // flap -> lag about -flapped_z -> pitch about the lagged (deformed) blade axis.
    const Vector3<S> lagged_x = cl * flapped_x - sl * flapped_y;
    const Vector3<S> lagged_y = sl * flapped_x + cl * flapped_y;
    lag_axis = -flapped_z;
    pitch_axis = lagged_x;
    hub_from_blade.col(0) = lagged_x;
    hub_from_blade.col(1) = cp * lagged_y + sp * flapped_z;
    hub_from_blade.col(2) = cp * flapped_z - sp * lagged_y;
    second_axis = lag_axis;
    second_rate = lag_rate;
    third_axis = pitch_axis;
    third_rate = pitch_rate;
  } else {
    // flap -> pitch about the flapped feathering axis -> lag about -pitched_z (paper, literal).
    const Vector3<S> pitched_y = cp * flapped_y + sp * flapped_z;
    const Vector3<S> pitched_z = cp * flapped_z - sp * flapped_y;
    pitch_axis = flapped_x;
    lag_axis = -pitched_z;  // positive lag = against the rotation
    hub_from_blade.col(0) = cl * flapped_x - sl * pitched_y;
    hub_from_blade.col(1) = sl * flapped_x + cl * pitched_y;
    hub_from_blade.col(2) = pitched_z;
    second_axis = pitch_axis;
    second_rate = pitch_rate;
    third_axis = lag_axis;
    third_rate = lag_rate;
  }
  k.blade_from_hub = hub_from_blade.transpose();

  // Angular velocity and the rate-dependent part of the angular acceleration (FF-4, FF-5): the
  // second axis turns with the first rotation, the third axis with the first two.
  const Vector3<S> shaft(S(0), S(0), S(1));  // Omega = 1
  const Vector3<S> flap_omega = flap_rate * flap_axis;
  const Vector3<S> second_frame_omega = flap_omega + second_rate * second_axis;
  const Vector3<S> relative_omega = second_frame_omega + third_rate * third_axis;
  k.omega = shaft + relative_omega;
  const Vector3<S> second_axis_rate = cross(flap_omega, second_axis);
  const Vector3<S> third_axis_rate = cross(second_frame_omega, third_axis);
  k.alpha_without_accelerations = control_pitch_acceleration * pitch_axis + second_rate * second_axis_rate +
                                  third_rate * third_axis_rate + cross(shaft, relative_omega);

  // Hinge point P on the rotating hub, with its (centripetal) acceleration (FF-6).
  k.hinge_position = Vector3<S>(p.hinge_offset, p.torque_offset, S(0));
  k.hinge_velocity = cross(shaft, k.hinge_position);
  k.hinge_acceleration = cross(shaft, k.hinge_velocity);
  // In blade axes, as the strip theory and the moment equation use them (FF-11, FF-15).
  k.omega_blade = k.blade_from_hub * k.omega;
  k.hinge_velocity_blade = k.blade_from_hub * k.hinge_velocity;
  return k;
}

/// The free stream and inflow relative to the hub, (mu cos psi, -mu sin psi, -lambda) in hub
/// rotating components (FF-10), in blade axes.
template <class S>
Vector3<S> airVelocityBlade(const BladeKinematics<S>& kinematics, const S& inflow_ratio,
                            const FlapLagTorsionParameters<S>& p) {
  const Vector3<S> air_velocity_hub(product(p.advance_ratio, kinematics.cos_psi),
                                    -product(p.advance_ratio, kinematics.sin_psi), -inflow_ratio);
  return kinematics.blade_from_hub * air_velocity_hub;
}

template <class S>
BladeEvaluation<S> evaluateBlade(const S& psi, const Eigen::Matrix<S, 6, 1>& x,
                                 const BladeControls<S>& controls, const S& inflow_ratio,
                                 const FlapLagTorsionParameters<S>& p, const BladeProperties<S>& properties,
                                 bool with_hub_loads) {
  const S flap_rate = x(0), flap_deflection = x(1);
  const S lag_rate = x(2), lag_deflection = x(3);
  const S elastic_pitch_rate = x(4), elastic_pitch = x(5);
  const BladeKinematics<S> kinematics = bladeKinematics(psi, x, controls, p);
  const S& cos_psi = kinematics.cos_psi;
  const S& sin_psi = kinematics.sin_psi;
  const Vector3<S>& flap_axis = kinematics.flap_axis;
  const Vector3<S>& pitch_axis = kinematics.pitch_axis;
  const Vector3<S>& lag_axis = kinematics.lag_axis;
  const Matrix3<S>& hub_from_blade = kinematics.hub_from_blade;
  const Matrix3<S>& blade_from_hub = kinematics.blade_from_hub;
  const Vector3<S>& alpha_without_accelerations = kinematics.alpha_without_accelerations;
  const Vector3<S>& hinge_position = kinematics.hinge_position;
  const Vector3<S>& hinge_acceleration = kinematics.hinge_acceleration;

  const BladeInertia<S>& mass = properties.inertia;
  const Vector3<S>& omega_b = kinematics.omega_blade;
  const Vector3<S> alpha0_b = blade_from_hub * alpha_without_accelerations;
  const Vector3<S> hinge_acceleration_b = blade_from_hub * hinge_acceleration;
  Matrix3<S> axes_b;  // hinge axes of (flap, lag, pitch) in blade components
  axes_b.col(0) = blade_from_hub * flap_axis;
  axes_b.col(1) = blade_from_hub * lag_axis;
  axes_b.col(2) = blade_from_hub * pitch_axis;

  // Aerodynamic loads (FF-10..FF-14): air velocity relative to the hub, in blade axes.
  const Vector3<S> air_velocity_b = airVelocityBlade(kinematics, inflow_ratio, p);
  const Vector3<S>& hinge_velocity_b = kinematics.hinge_velocity_blade;
  AerodynamicLoads<S> aero{Vector3<S>::Zero(), Vector3<S>::Zero()};
  accumulateStripLoads(properties.lifting_span, 1.0, hinge_velocity_b, air_velocity_b, omega_b, p, aero);
  accumulateStripLoads(properties.tip_span, 0.0, hinge_velocity_b, air_velocity_b, omega_b, p, aero);

  // Moment equation about the moving hinge point (FF-15), projected on the hinge axes.
  const Vector3<S> angular_momentum_b = mass.inertia * omega_b;
  const Vector3<S> gyroscopic_moment = cross(omega_b, angular_momentum_b);
  const Vector3<S> hinge_acceleration_moment = cross(mass.first_moment, hinge_acceleration_b);
  const Vector3<S> inertial_moment_without_accelerations =
      mass.inertia * alpha0_b + gyroscopic_moment + hinge_acceleration_moment;
  // Spring and viscous structural damping moments on the hinge axes (FF-9); the dampers are
  // fractions xi_s of the critical damping of the rotating in-vacuo modes (FF-20..FF-22).
  const RotatingNaturalFrequencies<S>& rotating = properties.rotating;
  const S lag_reference_inertia = S(1) + mass.pitch_inertia;  // I_zz of the untwisted blade (FF-8)
  const Vector3<S> spring_moment(
      springMoment(p.flap_frequency, p.structural_damping, rotating.flap_natural, flap_deflection, flap_rate),
      springMoment(p.lag_frequency, p.structural_damping, S(product(rotating.lag_natural, lag_reference_inertia)),
                   lag_deflection, lag_rate),
      product(mass.pitch_inertia, springMoment(p.pitch_frequency, p.structural_damping, rotating.pitch_natural,
                                               elastic_pitch, elastic_pitch_rate)));
  const Matrix3<S> generalized_mass = axes_b.transpose() * mass.inertia * axes_b;
  const Vector3<S> generalized_force =
      spring_moment + axes_b.transpose() * (aero.moment - inertial_moment_without_accelerations);

  BladeEvaluation<S> result;
  result.generalized_acceleration = solve3x3(generalized_mass, generalized_force);  // FF-16

  if (with_hub_loads) {
    // Loads of the blade on the hub by Newton-Euler on the whole blade (FF-17, FF-18).
    const Vector3<S> alpha_b = alpha0_b + axes_b * result.generalized_acceleration;
    const Vector3<S> hinge_moment_on_blade =
        mass.inertia * alpha_b + gyroscopic_moment + hinge_acceleration_moment - aero.moment;
    const Vector3<S> hinge_force_on_blade = mass.mass * hinge_acceleration_b +
                                            cross(alpha_b, mass.first_moment) +
                                            cross(omega_b, cross(omega_b, mass.first_moment)) - aero.force;
    const Vector3<S> force_on_hub = -(hub_from_blade * hinge_force_on_blade);
    const Vector3<S> moment_on_hub = cross(hinge_position, force_on_hub) - hub_from_blade * hinge_moment_on_blade;
    // Rotating (i, j) -> nonrotating (X aft, Y advancing side) components (FF-19).
    const S moment_aft = product(moment_on_hub(0), cos_psi) - product(moment_on_hub(1), sin_psi);
    const S moment_lateral = product(moment_on_hub(0), sin_psi) + product(moment_on_hub(1), cos_psi);
    const S coefficient_scale =
        quotient(product(p.lift_curve_slope, p.solidity), product(p.number_of_blades, p.lock_number));
    result.hub_loads.thrust = product(coefficient_scale, force_on_hub(2));
    result.hub_loads.roll_moment = -product(coefficient_scale, moment_aft);
    result.hub_loads.pitch_moment = product(coefficient_scale, moment_lateral);
  } else {
    result.hub_loads = HubLoads<S>{S(0), S(0), S(0)};
  }
  return result;
}

// x' from the generalized accelerations: (β̈, β̇, ζ̈, ζ̇, θ̈_e, θ̇_e).
template <class S>
Eigen::Matrix<S, 6, 1> stateDerivativeOf(const Eigen::Matrix<S, 6, 1>& x, const BladeEvaluation<S>& evaluation) {
  Eigen::Matrix<S, 6, 1> derivative;
  derivative(0) = evaluation.generalized_acceleration(0);
  derivative(1) = x(0);
  derivative(2) = evaluation.generalized_acceleration(1);
  derivative(3) = x(2);
  derivative(4) = evaluation.generalized_acceleration(2);
  derivative(5) = x(4);
  return derivative;
}

}  // namespace detail

/// Nonlinear blade equations of motion x' = f(psi, x) (paper Eq. 35/A3 solved for x'; FF-16).
/// psi: azimuth, rad (psi = 0 downstream); x = (beta', beta, zeta', zeta, theta_e', theta_e), rad
/// and rad/rev, deflections from the spring-neutral position (precone, presweep, swashplate pitch);
/// inflow_ratio: total uniform inflow lambda = mu tan(alpha) + lambda_i, positive down through
/// the disk (e.g. from momentumInflow). Returns x' = d x / d psi.
/// `properties` must be bladeProperties(p) (possibly computed in a scalar with fewer
/// derivative directions and cast, see castProperties).
template <class S>
Eigen::Matrix<S, 6, 1> bladeStateDerivative(const S& psi, const Eigen::Matrix<S, 6, 1>& x,
                                            const BladeControls<S>& controls, const S& inflow_ratio,
                                            const FlapLagTorsionParameters<S>& p,
                                            const BladeProperties<S>& properties) {
  const detail::BladeEvaluation<S> evaluation =
      detail::evaluateBlade(psi, x, controls, inflow_ratio, p, properties, false);
  return detail::stateDerivativeOf(x, evaluation);
}

template <class S>
Eigen::Matrix<S, 6, 1> bladeStateDerivative(const S& psi, const Eigen::Matrix<S, 6, 1>& x,
                                            const BladeControls<S>& controls, const S& inflow_ratio,
                                            const FlapLagTorsionParameters<S>& p) {
  return bladeStateDerivative(psi, x, controls, inflow_ratio, p, bladeProperties(p));
}

/// bladeStateDerivative and bladeHubLoads from one evaluation of the blade (the trim's shooting
/// integrates both: one pass over the span instead of two). `properties` = bladeProperties(p).
template <class S>
Eigen::Matrix<S, 6, 1> bladeStateDerivativeAndHubLoads(const S& psi, const Eigen::Matrix<S, 6, 1>& x,
                                                       const BladeControls<S>& controls, const S& inflow_ratio,
                                                       const FlapLagTorsionParameters<S>& p,
                                                       const BladeProperties<S>& properties, HubLoads<S>& loads) {
  const detail::BladeEvaluation<S> evaluation =
      detail::evaluateBlade(psi, x, controls, inflow_ratio, p, properties, true);
  loads = evaluation.hub_loads;
  return detail::stateDerivativeOf(x, evaluation);
}

/// U_T and U_P (FF-11) of every strip-theory station at one instant: the lifting span's stations
/// (BladeProperties::lifting_span) first, then the tip region's (tip_span). The kinematics and the
/// relative wind are those of the equations (bladeKinematics, stationWind); a station is in
/// reverse flow where U_T < 0. `properties` = bladeProperties(p).
template <class S>
struct SpanRelativeWind {
  static constexpr int kStations = detail::kSpanPoints + detail::kTipPoints;
  S tangential[kStations];
  S perpendicular[kStations];
};

template <class S>
SpanRelativeWind<S> spanRelativeWind(const S& psi, const Eigen::Matrix<S, 6, 1>& x, const BladeControls<S>& controls,
                                     const S& inflow_ratio, const FlapLagTorsionParameters<S>& p,
                                     const BladeProperties<S>& properties) {
  const detail::BladeKinematics<S> kinematics = detail::bladeKinematics(psi, x, controls, p);
  const detail::Vector3<S> air_velocity_b = detail::airVelocityBlade(kinematics, inflow_ratio, p);
  const S three_quarter_chord_offset = p.ac_offset - detail::product(S(0.5), p.chord);
  SpanRelativeWind<S> out;
  int station = 0;
  auto add = [&](const detail::SpanStation<S>& section) {
    const detail::StationWind<S> wind = detail::stationWind(section, three_quarter_chord_offset,
                                                            kinematics.hinge_velocity_blade, air_velocity_b,
                                                            kinematics.omega_blade, p);
    out.tangential[station] = wind.tangential;
    out.perpendicular[station] = wind.perpendicular;
    ++station;
  };
  for (const auto& section : properties.lifting_span) add(section);
  for (const auto& section : properties.tip_span) add(section);
  return out;
}

/// Loads of ONE blade on the hub at azimuth psi (see HubLoads for axes and normalization; FF-17..19).
/// The rotor's steady loads are the azimuth averages times N of the periodic response's values.
template <class S>
HubLoads<S> bladeHubLoads(const S& psi, const Eigen::Matrix<S, 6, 1>& x, const BladeControls<S>& controls,
                          const S& inflow_ratio, const FlapLagTorsionParameters<S>& p) {
  return detail::evaluateBlade(psi, x, controls, inflow_ratio, p, bladeProperties(p), true).hub_loads;
}

namespace detail {

/// The value of a scalar as a double: itself, or the innermost value of a (nested) AD scalar.
template <class S>
double plainValue(const S& x) {
  if constexpr (std::is_arithmetic_v<S>) {
    return static_cast<double>(x);
  } else {
    return plainValue(x.value());
  }
}

/// The smallest root lambda > climb of the momentum equation FF-23, in double. Multiplied by
/// 2 sqrt(mu^2 + lambda^2) > 0 it reads h(lambda) = 2 (lambda - climb) sqrt(mu^2 + lambda^2) - C_T = 0,
/// whose roots are FF-23's. h(climb) = -C_T < 0 and h(|climb| + sqrt(C_T)) > 0 (there sqrt(mu^2 + lambda^2)
/// >= sqrt(C_T), so FF-23's residual is at least sqrt(C_T)/2), and h' =
/// 2 (2 lambda^2 - climb lambda + mu^2) / sqrt(mu^2 + lambda^2) vanishes at most twice, at
/// lambda = (climb +- sqrt(climb^2 - 8 mu^2)) / 4: between those points h is monotone, so the first
/// piece on which h changes sign holds the smallest root, found there by bisection to round-off.
/// Newton from the hover value, which this replaces, cycled without converging in steep descent
/// (mu <= 0.1, |alpha| >= 1.1 rad: at C_T = 0.005, mu = 0.02, alpha = -1.35 it returned -0.049, a
/// residual of 0.007, where the only root is 0.0138); where it converged it reached this root.
inline double smallestMomentumRoot(double thrust_coefficient, double advance_ratio, double climb_inflow) {
  const double mu2 = advance_ratio * advance_ratio;
  auto h = [&](double lambda) {
    return 2.0 * (lambda - climb_inflow) * std::sqrt(mu2 + lambda * lambda) - thrust_coefficient;
  };
  const double upper = std::abs(climb_inflow) + std::sqrt(thrust_coefficient);
  double breaks[4] = {climb_inflow, upper, upper, upper};
  int count = 1;
  const double discriminant = climb_inflow * climb_inflow - 8.0 * mu2;
  if (discriminant >= 0) {
    for (double sign : {-1.0, 1.0}) {
      const double critical = 0.25 * (climb_inflow + sign * std::sqrt(discriminant));
      if (critical > breaks[count - 1] && critical < upper) breaks[count++] = critical;
    }
  }
  breaks[count++] = upper;
  for (int piece = 0; piece + 1 < count; ++piece) {
    double a = breaks[piece], b = breaks[piece + 1];
    if (h(b) < 0) continue;  // h(a) < 0 too (the previous piece ended below zero): no root here
    // h is monotone on [a, b] with h(a) < 0 <= h(b): bisection until the bracket stops shrinking.
    for (int iteration = 0; iteration < 200; ++iteration) {
      const double m = 0.5 * (a + b);
      if (!(m > a && m < b)) break;
      (h(m) < 0 ? a : b) = m;
    }
    return b;
  }
  return upper;  // not reached: h(upper) > 0
}

}  // namespace detail

/// Uniform inflow ratio lambda (positive down through the disk) from momentum theory (FF-23):
///   lambda = mu tan(alpha) + C_T / (2 sqrt(mu^2 + lambda^2)),
/// alpha = shaft angle, positive nose down (forward tilt in forward flight). lambda is the smallest
/// root above mu tan(alpha) (unique except in steep descent, where the smallest is the windmill
/// branch), found in double (detail::smallestMomentumRoot); `newton_iterations` Newton steps in S
/// from that value then carry the derivatives: from a converged value the first step already gives
/// the implicit-function derivative -(dR/dp)/(dR/dlambda), whatever the start's derivative.
/// Valid for C_T > 0.
template <class S>
S momentumInflow(const S& thrust_coefficient, const S& advance_ratio, const S& shaft_angle,
                 int newton_iterations = 2) {
  using detail::product;
  using detail::quotient;
  using std::sqrt;
  using std::tan;
  const S tan_alpha = tan(shaft_angle);
  const S climb_inflow = product(advance_ratio, tan_alpha);
  const double root = detail::smallestMomentumRoot(detail::plainValue(thrust_coefficient),
                                                   detail::plainValue(advance_ratio),
                                                   detail::plainValue(climb_inflow));
  // The start carries the climb inflow's derivative structure (the evaluation discipline above);
  // its value is the root.
  S lambda = climb_inflow + S(root - detail::plainValue(climb_inflow));
  for (int iteration = 0; iteration < newton_iterations; ++iteration) {
    const S radius2 = product(advance_ratio, advance_ratio) + product(lambda, lambda);
    const S radius = sqrt(radius2);
    const S residual = lambda - climb_inflow - quotient(thrust_coefficient, product(S(2), radius));
    const S slope = S(1) + quotient(product(thrust_coefficient, lambda), product(S(2), radius2, radius));
    lambda = lambda - quotient(residual, slope);
  }
  return lambda;
}

}  // namespace models
}  // namespace rotorsens
