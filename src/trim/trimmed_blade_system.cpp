#include "rotorsens/trim/trimmed_blade_system.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

namespace rotorsens::trim {
namespace {

// The labels and the displacement each names (stateNames: β, ζ, θ_e at 1, 3, 5).
constexpr int kLabels = 3;
const char* const kLabelNames[kLabels] = {"flap", "lag", "pitch"};
constexpr int kLabelState[kLabels] = {1, 3, 5};
}  // namespace

std::vector<std::string> bladeModeLabels() { return {kLabelNames, kLabelNames + kLabels}; }

std::vector<std::string> TrimmedBladeSystem::modelNotes() const { return rotorModelNotes(parameters_); }

std::vector<std::string> rotorModelNotes(const RotorParameters& parameters) {
  if (parameters.advance_ratio <= kAdequateAdvanceRatio) return {};
  std::ostringstream note;
  note << "advance_ratio " << parameters.advance_ratio << " is above " << kAdequateAdvanceRatio
       << ", beyond which the model's reverse-flow aerodynamics are not adequate (no reverse-flow "
          "correction: the noncirculatory pitch moment turns into anti-damping where U_T < 0; "
          "docs/forward_flight_model.md, What is neglected): the numbers are those of the model, "
          "not of a rotor";
  return {note.str()};
}

namespace {

// dD/dp at ψ by nested AD: the outer level differentiates f by x (D), the inner level carries the
// P directions (dx₀/dp, du/dp, dp/dp). The inner scalar is a template argument: a fixed-size
// gradient just large enough for P (withFixedAutoDiff), as an outer scalar holds 1 + kStates
// inner ones.
//
// Everything that does not depend on the state (parameters, the blade's properties, the inflow)
// is computed at the inner level only and enters the outer level as a constant. The outer
// gradient has the fixed size kStates, so its operations are unrolled; the dynamic one with an
// inline capacity of kStates (empty on constants) spent its time in size reconciliation: the
// fixed one makes the derivative evaluation about a sixth faster (forward-flight blade, P = 4),
// although its constants carry zeros. At each level the seeding is uniform (every inner scalar of
// a parameter carries P directions), which the model's evaluation discipline requires.
template <class Inner>
void nestedDerivatives(double psi, const RotorParameters& parameters, const std::vector<int>& selected,
                       const Vector& x0, const models::BladeControls<double>& u, const Matrix& dx, const Matrix& du,
                       const double* frozen_inflow, Matrix& A, std::vector<Matrix>& dA) {
  using InnerGradient = typename Inner::DerType;
  using OuterGradient = Eigen::Matrix<Inner, kStates, 1>;
  using Outer = Eigen::AutoDiffScalar<OuterGradient>;
  const int P = static_cast<int>(selected.size());
  // A fixed-size inner gradient has room for at least P directions; the rest stay zero.
  auto gradientOf = [&](const auto& directions) {
    InnerGradient g = zeroGradient<Inner>(P);
    g.head(P) = directions;
    return g;
  };
  auto innerConstant = [&](double value) { return Inner(value, zeroGradient<Inner>(P)); };

  // Inner level: the parameter directions.
  const auto p_inner =
      models::seededParameters<Inner>(parameters, selected, 0, [P] { return zeroGradient<Inner>(P); });
  const models::BladeProperties<Inner> properties_inner = models::bladeProperties(p_inner);
  // The inflow follows C_T, μ, α through momentum theory (it is not a trim unknown), unless the
  // trim, inflow included, is frozen.
  const Inner inflow_inner = frozen_inflow ? innerConstant(*frozen_inflow)
                                           : models::momentumInflow(p_inner.thrust_coefficient,
                                                                    p_inner.advance_ratio, p_inner.shaft_angle);

  // Outer level: the state directions; everything above is a constant here.
  const auto p = models::castParameters<Outer>(p_inner);
  const auto properties = models::castProperties<Outer>(properties_inner);
  Eigen::Matrix<Outer, kStates, 1> x;
  for (int r = 0; r < kStates; ++r) {
    OuterGradient e;
    for (int c = 0; c < kStates; ++c) e(c) = innerConstant(r == c ? 1.0 : 0.0);
    x(r) = Outer(Inner(x0(r), gradientOf(dx.row(r).transpose())), e);
  }
  const models::BladeControls<Outer> controls{Outer(Inner(u.collective, gradientOf(du.row(0).transpose()))),
                                              Outer(Inner(u.cosine_cyclic, gradientOf(du.row(1).transpose()))),
                                              Outer(Inner(u.sine_cyclic, gradientOf(du.row(2).transpose())))};
  const auto f = models::bladeStateDerivative(Outer(innerConstant(psi)), x, controls, Outer(inflow_inner), p,
                                              properties);

  A.resize(kStates, kStates);
  dA.assign(P, Matrix::Zero(kStates, kStates));
  for (int r = 0; r < kStates; ++r)
    for (int c = 0; c < kStates; ++c) {
      if (f(r).derivatives().size() <= c) {
        A(r, c) = 0.0;
        continue;
      }
      const Inner& entry = f(r).derivatives()(c);
      A(r, c) = entry.value();
      for (int i = 0; i < P && i < entry.derivatives().size(); ++i) dA[i](r, c) = entry.derivatives()(i);
    }
}

}  // namespace

TrimmedBladeSystem::TrimmedBladeSystem(const RotorParameters& parameters, const TrimOptions& options)
    : parameters_(parameters), options_(options) {
  retrim(nullptr, options_);
}

TrimmedBladeSystem::TrimmedBladeSystem(const RotorParameters& parameters, const TrimOptions& options,
                                       TrimResult trim)
    : parameters_(parameters), options_(options) {
  adopt(std::move(trim));
}

void TrimmedBladeSystem::retrim(const Eigen::Matrix<double, kUnknowns, 1>* warm_start, const TrimOptions& options) {
  TrimResult trimmed = trimRotor(parameters_, options, warm_start);
  if (!trimmed.converged && warm_start) trimmed = trimRotor(parameters_, options, nullptr);
  adopt(std::move(trimmed));
}

void TrimmedBladeSystem::adopt(TrimResult trim) {
  if (!trim.converged) throw TrimFailure("trim did not converge: " + trim.reason);
  trim_ = std::move(trim);
  state_parameters_ = models::castParameters<StateAutoDiff>(parameters_);
  state_properties_ = models::castProperties<StateAutoDiff>(models::bladeProperties(parameters_));
  response_ = PeriodicInterpolant(trim_.response, kTwoPi);
  sensitivities_.clear();
  features_.reset();
}

double TrimmedBladeSystem::definitionAccuracy() const {
  return trim_.residual.allFinite() ? trim_.residual.lpNorm<Eigen::Infinity>() : options_.tolerance;
}

std::vector<std::string> TrimmedBladeSystem::bladeStateNames() {
  return {"beta_dot", "beta", "zeta_dot", "zeta", "theta_e_dot", "theta_e"};
}

std::string TrimmedBladeSystem::parameterNote(const std::string& name) const {
  return name == "number_of_blades" ? bladeCountNote() : std::string();
}

void TrimmedBladeSystem::setParameter(const std::string& name, double value) {
  setRotorParameter(parameters_, name, value);
  const auto warm = trim_.unknowns;
  // Setting a parameter is what finite differences do: their error includes the trims' residuals
  // over the step (a tolerance of 1e-3 over h = 1e-4·0.1 is 1e+2), so this trim is polished to
  // what its integration resolves (two more Newton steps at most from 1e-3, quadratically).
  retrim(&warm, differencingTrimOptions(options_));
}

std::unique_ptr<PeriodicSystem> TrimmedBladeSystem::clone() const {
  return std::make_unique<TrimmedBladeSystem>(*this);
}

void TrimmedBladeSystem::systemMatrix(double psi, Eigen::Ref<Matrix> A) const {
  // D(ψ) = ∂f/∂x at the trimmed response (Eq. 37): six AD directions, one per state, in a
  // scalar sized for exactly those six (this runs at every right-hand side of the Floquet
  // integration).
  using StateGradient = StateAutoDiff::DerType;
  const Vector x0 = response_(psi);
  Eigen::Matrix<StateAutoDiff, kStates, 1> x;
  for (int r = 0; r < kStates; ++r) x(r) = StateAutoDiff(x0(r), StateGradient::Unit(kStates, r));
  const auto u = trim_.controls();
  const models::BladeControls<StateAutoDiff> controls{StateAutoDiff(u.collective), StateAutoDiff(u.cosine_cyclic),
                                                      StateAutoDiff(u.sine_cyclic)};
  const auto f = models::bladeStateDerivative(StateAutoDiff(psi), x, controls, StateAutoDiff(trim_.inflow_ratio),
                                              state_parameters_, state_properties_);
  for (int r = 0; r < kStates; ++r)
    for (int c = 0; c < kStates; ++c)
      A(r, c) = f(r).derivatives().size() > c ? f(r).derivatives()(c) : 0.0;
}

const TrimSensitivity& TrimmedBladeSystem::trimSensitivityFor(const std::vector<int>& selected) const {
  auto found = sensitivities_.find(selected);
  if (found == sensitivities_.end()) {
    auto entry = std::make_shared<Sensitivity>();
    entry->trim = trimSensitivity(parameters_, trim_, selected, options_);
    std::vector<Vector> stacked;
    for (const Matrix& d : entry->trim.dresponse_dp) stacked.emplace_back(Eigen::Map<const Vector>(d.data(), d.size()));
    entry->response = PeriodicInterpolant(stacked, kTwoPi);
    found = sensitivities_.emplace(selected, entry).first;
  }
  return found->second->trim;
}

void TrimmedBladeSystem::systemMatrixDerivatives(double psi, const std::vector<int>& selected, Matrix& A,
                                                 std::vector<Matrix>& dA) const {
  const int P = static_cast<int>(selected.size());
  requireDerivativeCapacity(P, "TrimmedBladeSystem::systemMatrixDerivatives");
  // Directions of the total derivative: (dx₀/dp, du/dp, dp/dp) per selected parameter.
  Matrix dx = Matrix::Zero(kStates, P);
  Matrix du = Matrix::Zero(3, P);
  if (total_derivatives_ && P > 0) {
    const TrimSensitivity& s = trimSensitivityFor(selected);
    const Vector stacked = sensitivities_.at(selected)->response(psi);
    dx = Eigen::Map<const Matrix>(stacked.data(), kStates, P);
    du = s.dunknowns_dp.topRows(3);
  }
  const Vector x0 = response_(psi);
  const auto u = trim_.controls();
  const double* frozen_inflow = total_derivatives_ ? nullptr : &trim_.inflow_ratio;
  // The parameters in groups of at most 8 directions: a nested scalar of 8 costs the least per
  // direction (a larger inner gradient's operations stop being inlined), so two passes of 8 beat
  // one of 16 (docs/models.md, N-4).
  constexpr int kParameterGroup = 8;
  dA.assign(P, Matrix());
  std::vector<Matrix> group_dA;
  for (int first = 0; first == 0 || first < P; first += kParameterGroup) {  // one pass even for P = 0 (A)
    const int width = std::min(kParameterGroup, P - first);
    const std::vector<int> group(selected.begin() + first, selected.begin() + first + width);
    withFixedAutoDiff(std::integer_sequence<int, 2, 4, 8>{}, width, [&](auto inner) {
      nestedDerivatives<decltype(inner)>(psi, parameters_, group, x0, u, dx.middleCols(first, width),
                                         du.middleCols(first, width), frozen_inflow, A, group_dA);
    });
    for (int i = 0; i < width; ++i) dA[first + i] = std::move(group_dA[i]);
  }
}

std::vector<IntegrandFeature> TrimmedBladeSystem::integrandFeatures() const {
  if (features_) return *features_;
  using Wind = models::SpanRelativeWind<double>;
  const models::BladeProperties<double> properties = models::bladeProperties(parameters_);
  const auto u = trim_.controls();
  // Every station's U_T and U_P on the trimmed response, by the equations' own kinematics.
  auto wind = [&](double psi) {
    const Eigen::Matrix<double, kStates, 1> x = response_(psi);
    return models::spanRelativeWind<double>(psi, x, u, trim_.inflow_ratio, parameters_, properties);
  };
  const int M = kFeatureScanPoints;
  const double step = kTwoPi / M;
  std::vector<Wind> grid;
  grid.reserve(M + 1);
  for (int j = 0; j <= M; ++j) grid.push_back(wind(j == M ? 0.0 : j * step));  // periodic: ψ_M = ψ_0
  std::vector<IntegrandFeature> features;
  for (int station = 0; station < Wind::kStations; ++station)
    for (int j = 0; j < M; ++j) {
      double a = j * step, b = (j + 1) * step;
      double fa = grid[j].tangential[station];
      const double fb = grid[j + 1].tangential[station];
      if ((fa < 0) == (fb < 0)) continue;
      // Bisection to round-off (the bracket is 0.0087 rad: 50 halvings reach 1e-17).
      for (int iteration = 0; iteration < 50 && b - a > 1e-15; ++iteration) {
        const double m = 0.5 * (a + b), fm = wind(m).tangential[station];
        if ((fm < 0) == (fa < 0)) a = m, fa = fm;
        else b = m;
      }
      const double centre = 0.5 * (a + b), h = 1e-6;
      const double slope = (wind(centre + h).tangential[station] - wind(centre - h).tangential[station]) / (2 * h);
      const double width = std::abs(wind(centre).perpendicular[station]) / std::abs(slope);
      if (!std::isfinite(width)) continue;  // U_T tangent to zero: no width to map by
      // A width of round-off (U_P = 0 at the crossing: a kink, not a feature) still grades the panels.
      features.push_back({centre, std::max(width, 1e-10)});
    }
  std::sort(features.begin(), features.end(),
            [](const IntegrandFeature& a, const IntegrandFeature& b) { return a.centre < b.centre; });
  features_ = std::make_shared<const std::vector<IntegrandFeature>>(std::move(features));
  return *features_;
}

std::string TrimmedBladeSystem::modeLabel(const Vector& participation) const {
  const double flap = participation(kLabelState[0]), lag = participation(kLabelState[1]), pitch = participation(kLabelState[2]);
  if (flap >= lag && flap >= pitch) return "flap";
  return lag >= pitch ? "lag" : "pitch";
}

std::vector<std::string> TrimmedBladeSystem::modeLabels(const std::vector<Vector>& participations,
                                                       const std::vector<int>& partner) const {
  const int n = static_cast<int>(participations.size());
  Matrix share(n, kLabels);
  for (int d = 0; d < kLabels; ++d) {
    double total = 0;
    for (int k = 0; k < n; ++k) total += participations[k](kLabelState[d]);
    for (int k = 0; k < n; ++k) share(k, d) = total > 0 ? participations[k](kLabelState[d]) / total : 0.0;
  }
  // Groups: pairs (or single modes without a partner), each to receive one label.
  std::vector<std::vector<int>> groups;
  std::vector<bool> seen(n, false);
  for (int k = 0; k < n; ++k) {
    if (seen[k]) continue;
    seen[k] = true;
    std::vector<int> group{k};
    if (partner[k] >= 0 && !seen[partner[k]]) seen[partner[k]] = true, group.push_back(partner[k]);
    groups.push_back(group);
  }
  // Exhaustive assignment, each label used by at most ceil(groups/3) groups (one each for 3 pairs).
  const int G = static_cast<int>(groups.size());
  const int capacity = (G + 2) / 3;
  std::vector<int> best(G, 0), current(G, 0);
  double best_score = -1;
  int used[kLabels] = {0, 0, 0};
  std::function<void(int, double)> search = [&](int g, double score) {
    if (g == G) {
      if (score > best_score) best_score = score, best = current;
      return;
    }
    for (int d = 0; d < kLabels; ++d)
      if (used[d] < capacity) {
        double gain = 0;
        for (int k : groups[g]) gain += share(k, d);
        ++used[d];
        current[g] = d;
        search(g + 1, score + gain);
        --used[d];
      }
  };
  search(0, 0.0);
  std::vector<std::string> labels(n);
  for (int g = 0; g < G; ++g)
    for (int k : groups[g]) labels[k] = kLabelNames[best[g]];
  return labels;
}

std::vector<int> TrimmedBladeSystem::labelStates(const std::string& label) const {
  for (int d = 0; d < kLabels; ++d)
    if (label == kLabelNames[d]) return {kLabelState[d]};
  return {};
}

}  // namespace rotorsens::trim
