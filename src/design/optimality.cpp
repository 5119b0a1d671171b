#include "rotorsens/design/optimality.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <nlopt.hpp>

namespace rotorsens::design {
namespace {

// min ½‖g + Bμ‖² over μ ≥ 0 (NLopt SLSQP: exact on a quadratic, bounds native).
Vector nonNegativeLeastSquares(const Matrix& B, const Vector& g) {
  const int m = static_cast<int>(B.cols());
  if (m == 0) return Vector();
  struct Data {
    const Matrix& B;
    const Vector& g;
  } data{B, g};
  nlopt::opt opt(nlopt::LD_SLSQP, m);
  opt.set_lower_bounds(std::vector<double>(m, 0.0));
  opt.set_min_objective(
      [](unsigned n, const double* mu, double* gradient, void* user) {
        const auto& d = *static_cast<const Data*>(user);
        const Vector r = d.g + d.B * Eigen::Map<const Vector>(mu, n);
        if (gradient) Eigen::Map<Vector>(gradient, n) = d.B.transpose() * r;
        return 0.5 * r.squaredNorm();
      },
      &data);
  opt.set_xtol_rel(1e-15);
  opt.set_ftol_abs(1e-300);
  opt.set_maxeval(1000);
  // Start from the unconstrained least-squares fit, clipped at 0.
  const Vector start = B.completeOrthogonalDecomposition().solve(-g).cwiseMax(0.0);
  std::vector<double> mu(start.data(), start.data() + m);
  double value = 0;
  try {
    opt.optimize(mu, value);
  } catch (const nlopt::roundoff_limited&) {
    // the fit is as good as double allows
  }
  return Eigen::Map<const Vector>(mu.data(), m);
}

}  // namespace

OptimalityCheck checkOptimality(const DesignProblem& problem, const OptimizationResult& result,
                                double constraint_tolerance) {
  OptimalityCheck out;
  const int P = static_cast<int>(problem.variables.size());
  const HistoryEntry* at = nullptr;
  const HistoryEntry* first = nullptr;
  for (const auto& h : result.history) {
    if (h.ok && !first) first = &h;
    if (result.x.size() == P && h.x.size() == P && h.x == result.x) at = &h;
  }
  auto hasGradients = [P](const HistoryEntry& h) {
    if (!h.ok || !h.has_gradients || h.measure_gradients.empty()) return false;
    for (const auto& g : h.measure_gradients)
      if (g.size() != P) return false;
    return h.constraints.size() == 0 || h.constraint_gradients.cols() == P;
  };
  if (!at) {
    out.reason = "no evaluated design to check";
    return out;
  }
  if (!hasGradients(*at)) {
    out.reason = "the design's evaluation has no gradients (a gradient-free optimizer)";
    return out;
  }
  Vector s(P), lower(P), upper(P);
  for (int i = 0; i < P; ++i) {
    s(i) = problem.variables[i].scale;
    lower(i) = problem.variables[i].lower;
    upper(i) = problem.variables[i].upper;
  }
  const bool several = at->measures.size() > 1;
  const int n = P + (several ? 1 : 0);  // (y[, t])
  Vector g = Vector::Zero(n);
  if (several) g(P) = 1.0;
  else g.head(P) = at->measure_gradients[0].cwiseProduct(s);
  // Candidates: every constraint, measure and bound within a scaled distance kCandidateWindow of
  // its boundary. An interior-point optimizer (Ipopt) stops a little inside a weakly active bound
  // (7.7e-5 of its range from a bound whose multiplier is 6e-6, the others' 1e-2), where a
  // window of 1e-6 left the bound out and the fit failed at a design every other algorithm reached.
  // A candidate that is not active must not carry a multiplier: complementarity, μ_j·slack_j
  // (slack in the objective's units per multiplier), is fitted with the stationarity (rows below).
  std::vector<Vector> columns;
  std::vector<double> per_unit;  // multiplier factor: 1, or 1/scale for a bound (per unit of the variable)
  std::vector<double> slack;     // μ_j · slack_j is complementarity's residual, in the units of g
  std::vector<bool> tight;       // within the narrow window: reported active whatever its multiplier
  auto activate = [&](Vector column, std::string name, double value, double factor, double complementarity_slack,
                      bool within_narrow) {
    columns.push_back(std::move(column));
    per_unit.push_back(factor);
    slack.push_back(std::max(complementarity_slack, 0.0));
    tight.push_back(within_narrow);
    out.active.push_back({std::move(name), value, 0.0});
  };
  auto threshold = [&](const Vector& scaled_gradient, double window) {
    return std::max(10.0 * constraint_tolerance, window * scaled_gradient.lpNorm<Eigen::Infinity>());
  };
  if (several) {
    const double least = *std::min_element(at->measures.begin(), at->measures.end());
    for (size_t c = 0; c < at->measures.size(); ++c) {
      const Vector scaled = at->measure_gradients[c].cwiseProduct(s);
      const double gap = at->measures[c] - least;
      if (gap > threshold(scaled, kCandidateWindow)) continue;
      Vector column(n);
      column << scaled, -1.0;
      const std::string name = c < problem.conditions.size() ? problem.conditions[c].name : std::to_string(c);
      activate(column, "condition " + name, gap, 1.0, gap, gap <= threshold(scaled, kActiveWindow));
    }
  }
  // The objective's size, which a constraint's gradient is measured against: the objective's
  // gradient here and at the first design, and its value (an interior optimum has ∇f → 0).
  double objective_size = std::max(g.head(P).lpNorm<Eigen::Infinity>(), std::abs(at->objective));
  if (first && hasGradients(*first))
    for (const auto& gradient : first->measure_gradients)
      objective_size = std::max(objective_size, gradient.cwiseProduct(s).lpNorm<Eigen::Infinity>());
  std::vector<ActiveConstraint> flat;  // at their boundary, with a gradient of round-off: no multiplier
  for (Eigen::Index k = 0; k < at->constraints.size(); ++k) {
    const Vector scaled = at->constraint_gradients.row(k).transpose().cwiseProduct(s);
    const double value = at->constraints(k);
    if (value > threshold(scaled, kCandidateWindow)) continue;
    const std::string name =
        k < static_cast<Eigen::Index>(at->constraint_names.size()) ? at->constraint_names[k] : std::to_string(k);
    // A constraint whose gradient is round-off (a root that does not move with the design: the
    // free body of rotor_body_hover under a decay margin of 0, −Re λ = ±1e-16 with a gradient of
    // 1e-17) has no direction to balance ∇f along: the fit gave it a multiplier of 6e14, whose
    // product with that round-off equalled ∇f, and a start SLSQP never improved on passed as a
    // first-order optimum (exit 0). It is reported active, with no multiplier.
    if (scaled.lpNorm<Eigen::Infinity>() <= kRoundOffGradient * objective_size) {
      if (value <= threshold(scaled, kActiveWindow)) flat.push_back({name, value, 0.0});
      continue;
    }
    Vector column = Vector::Zero(n);
    column.head(P) = scaled;
    activate(column, name, value, 1.0, value, value <= threshold(scaled, kActiveWindow));
  }
  for (int i = 0; i < P; ++i) {
    // A fixed variable (lower == upper) has both bounds active: its multiplier may have either sign.
    const double range = upper(i) - lower(i);
    Vector column = Vector::Zero(n);
    const double below = at->x(i) - lower(i), above = upper(i) - at->x(i);
    if (below <= kCandidateWindow * range) {
      column(i) = 1.0;
      activate(column, problem.variables[i].name + " lower bound", below, 1.0 / s(i), below / s(i), below <= kActiveWindow * range);
    }
    if (above <= kCandidateWindow * range) {
      column(i) = -1.0;
      activate(column, problem.variables[i].name + " upper bound", above, 1.0 / s(i), above / s(i), above <= kActiveWindow * range);
    }
  }
  const int m = static_cast<int>(columns.size());
  // [B; diag(slack)] μ ≈ [−g; 0]: stationarity and complementarity together.
  Matrix B(n, m), augmented = Matrix::Zero(n + m, m);
  for (int j = 0; j < m; ++j) {
    B.col(j) = columns[j];
    augmented.col(j).head(n) = columns[j];
    augmented(n + j, j) = slack[j];
  }
  Vector augmented_g = Vector::Zero(n + m);
  augmented_g.head(n) = g;
  const Vector mu = nonNegativeLeastSquares(augmented, augmented_g);
  const Vector residual = columns.empty() ? g : Vector(g + B * mu);
  // The size the residual is relative to: the largest term of the sum in the design variables,
  // the objective's gradient at the first design, and the objective itself per scaled variable
  // (an interior optimum has ∇f → 0, and the first design may be it).
  double size = objective_size;
  for (size_t j = 0; j < columns.size(); ++j) size = std::max(size, mu(j) * B.col(j).head(P).lpNorm<Eigen::Infinity>());
  double complementarity = 0;
  for (int j = 0; j < m; ++j) complementarity = std::max(complementarity, mu(j) * slack[j]);
  out.stationarity = std::max(residual.head(P).lpNorm<Eigen::Infinity>(), complementarity) / std::max(size, 1e-300);
  if (several) out.stationarity = std::max(out.stationarity, std::abs(residual(P)));
  // Reported active: the tight ones, and the candidates the fit gave a multiplier (a term above
  // 1e-8 of the sum, far above the fit's round-off).
  std::vector<ActiveConstraint> active;
  for (int j = 0; j < m; ++j) {
    out.active[j].multiplier = mu(j) * per_unit[j];
    if (tight[j] || mu(j) * B.col(j).head(P).lpNorm<Eigen::Infinity>() > 1e-8 * std::max(size, 1e-300))
      active.push_back(out.active[j]);
  }
  active.insert(active.end(), flat.begin(), flat.end());
  out.active = std::move(active);
  out.available = true;
  // The least violating design of an infeasible problem is no optimum, however stationary: there a
  // violated constraint took a multiplier (183, for a decay margin 0.025 short), and the check said
  // first_order_optimal.
  if (at->constraints.size() > 0) out.constraint_violation = std::max(0.0, -at->constraints.minCoeff());
  out.first_order_optimal = out.stationarity <= kFirstOrderOptimalStationarity &&
                            out.constraint_violation <= constraint_tolerance;
  return out;
}

bool rejectUnconfirmedConvergence(const OptimalityCheck& check, OptimizationResult& result) {
  if (!result.success || !check.available || check.first_order_optimal) return false;
  std::ostringstream why;
  why << "the optimizer reported convergence (" << result.status << ") at a design that is not a first-order "
      << "optimum: KKT stationarity " << std::scientific << std::setprecision(2) << check.stationarity << " > "
      << kFirstOrderOptimalStationarity;
  bool at_start = !result.history.empty() && result.history.front().x.size() == result.x.size() &&
                  result.history.front().x == result.x;
  if (at_start) why << "; it is the initial design (no evaluated step improved on it)";
  result.success = false;
  result.message = why.str();
  return true;
}

}  // namespace rotorsens::design
