#include "rotorsens/trim/trimmed_blade_system.hpp"

#include <functional>

namespace rotorsens::trim {
namespace {

// dD/dp at ψ by nested AD: the outer level differentiates f by x (D), the inner level carries the
// P directions (dx₀/dp, du/dp, dp/dp). The inner capacity is a template argument so that a few
// directions make small scalars (an outer scalar holds 1 + kStates inner ones).
template <int Capacity>
void nestedDerivatives(double psi, const RotorParameters& parameters, const std::vector<int>& selected,
                       const Vector& x0, const models::BladeControls<double>& u, const Matrix& dx, const Matrix& du,
                       Matrix& A, std::vector<Matrix>& dA) {
  using Inner = AutoDiffWith<Capacity>;
  using InnerGradient = typename Inner::DerType;
  using OuterGradient = Eigen::Matrix<Inner, Eigen::Dynamic, 1, 0, kStates, 1>;
  using Outer = Eigen::AutoDiffScalar<OuterGradient>;
  const int P = static_cast<int>(selected.size());
  auto innerConstant = [&](double value) { return Inner(value, InnerGradient::Zero(P)); };
  auto outerConstant = [&](const Inner& inner) {
    OuterGradient zero(kStates);
    for (int c = 0; c < kStates; ++c) zero(c) = innerConstant(0.0);
    return Outer(inner, zero);
  };
  Eigen::Matrix<Outer, kStates, 1> x;
  for (int r = 0; r < kStates; ++r) {
    OuterGradient e(kStates);
    for (int c = 0; c < kStates; ++c) e(c) = innerConstant(r == c ? 1.0 : 0.0);
    x(r) = Outer(Inner(x0(r), InnerGradient(dx.row(r).transpose())), e);
  }
  const models::BladeControls<Outer> controls{outerConstant(Inner(u.collective, InnerGradient(du.row(0).transpose()))),
                                              outerConstant(Inner(u.cosine_cyclic, InnerGradient(du.row(1).transpose()))),
                                              outerConstant(Inner(u.sine_cyclic, InnerGradient(du.row(2).transpose())))};
  auto p = models::castParameters<Outer>(parameters);
  std::vector<Outer*> fields;
  models::forEachParameter(p, [&](const char*, Outer& field) { fields.push_back(&field); });
  std::vector<double> values;
  models::forEachParameter(parameters, [&](const char*, const double& v) { values.push_back(v); });
  for (size_t k = 0; k < fields.size(); ++k) *fields[k] = outerConstant(innerConstant(values[k]));
  for (int i = 0; i < P; ++i) fields[selected[i]]->value().derivatives()(i) = 1.0;
  // The inflow follows C_T, μ, α through momentum theory (it is not a trim unknown).
  const Outer inflow = models::momentumInflow(p.thrust_coefficient, p.advance_ratio, p.shaft_angle);
  const auto f = models::bladeStateDerivative(outerConstant(innerConstant(psi)), x, controls, inflow, p);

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
  retrim(nullptr);
}

TrimmedBladeSystem::TrimmedBladeSystem(const RotorParameters& parameters, const TrimOptions& options,
                                       TrimResult trim)
    : parameters_(parameters), options_(options) {
  adopt(std::move(trim));
}

void TrimmedBladeSystem::retrim(const Eigen::Matrix<double, kUnknowns, 1>* warm_start) {
  TrimResult trimmed = trimRotor(parameters_, options_, warm_start);
  if (!trimmed.converged && warm_start) trimmed = trimRotor(parameters_, options_, nullptr);
  adopt(std::move(trimmed));
}

void TrimmedBladeSystem::adopt(TrimResult trim) {
  if (!trim.converged) throw TrimFailure("trim did not converge: " + trim.reason);
  trim_ = std::move(trim);
  response_ = PeriodicInterpolant(trim_.response, kTwoPi);
  sensitivities_.clear();
}

std::vector<std::string> TrimmedBladeSystem::stateNames() const {
  return {"beta_dot", "beta", "zeta_dot", "zeta", "theta_e_dot", "theta_e"};
}

void TrimmedBladeSystem::setParameter(const std::string& name, double value) {
  setRotorParameter(parameters_, name, value);
  const auto warm = trim_.unknowns;
  retrim(&warm);
}

std::unique_ptr<PeriodicSystem> TrimmedBladeSystem::clone() const {
  return std::make_unique<TrimmedBladeSystem>(*this);
}

void TrimmedBladeSystem::systemMatrix(double psi, Eigen::Ref<Matrix> A) const {
  // D(ψ) = ∂f/∂x at the trimmed response (Eq. 37): six AD directions, one per state, in a
  // scalar sized for exactly those six (this runs at every right-hand side of the Floquet
  // integration).
  using StateAutoDiff = AutoDiffWith<kStates>;
  using StateGradient = StateAutoDiff::DerType;
  const Vector x0 = response_(psi);
  Eigen::Matrix<StateAutoDiff, kStates, 1> x;
  for (int r = 0; r < kStates; ++r) x(r) = StateAutoDiff(x0(r), StateGradient::Unit(kStates, r));
  const auto u = trim_.controls();
  const models::BladeControls<StateAutoDiff> controls{StateAutoDiff(u.collective), StateAutoDiff(u.cosine_cyclic),
                                                      StateAutoDiff(u.sine_cyclic)};
  const auto p = models::castParameters<StateAutoDiff>(parameters_);
  const auto f = models::bladeStateDerivative(StateAutoDiff(psi), x, controls, StateAutoDiff(trim_.inflow_ratio), p);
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
  if (P <= 8) return nestedDerivatives<8>(psi, parameters_, selected, x0, u, dx, du, A, dA);
  if (P <= 16) return nestedDerivatives<16>(psi, parameters_, selected, x0, u, dx, du, A, dA);
  nestedDerivatives<kMaxDerivativeDirections>(psi, parameters_, selected, x0, u, dx, du, A, dA);
}

std::string TrimmedBladeSystem::modeLabel(const Vector& participation) const {
  const double flap = participation(1), lag = participation(3), pitch = participation(5);
  if (flap >= lag && flap >= pitch) return "flap";
  return lag >= pitch ? "lag" : "pitch";
}

std::vector<std::string> TrimmedBladeSystem::modeLabels(const std::vector<Vector>& participations,
                                                       const std::vector<int>& partner) const {
  const int n = static_cast<int>(participations.size());
  const char* names[3] = {"flap", "lag", "pitch"};
  const int dof_state[3] = {1, 3, 5};  // β, ζ, θ_e displacements
  Matrix share(n, 3);
  for (int d = 0; d < 3; ++d) {
    double total = 0;
    for (int k = 0; k < n; ++k) total += participations[k](dof_state[d]);
    for (int k = 0; k < n; ++k) share(k, d) = total > 0 ? participations[k](dof_state[d]) / total : 0.0;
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
  int used[3] = {0, 0, 0};
  std::function<void(int, double)> search = [&](int g, double score) {
    if (g == G) {
      if (score > best_score) best_score = score, best = current;
      return;
    }
    for (int d = 0; d < 3; ++d)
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
    for (int k : groups[g]) labels[k] = names[best[g]];
  return labels;
}

}  // namespace rotorsens::trim
