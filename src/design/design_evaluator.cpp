#include "rotorsens/design/design_evaluator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "rotorsens/chain_rule.hpp"
#include "rotorsens/damping_ratio.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace rotorsens::design {
namespace {

using Clock = std::chrono::steady_clock;

// d(−Re λ) and d(−Re λ/|λ|) from dλ (Complex, per design variable).
double measureOf(Complex lambda, DampingMeasure measure) {
  return measure == DampingMeasure::DecayRate ? -lambda.real() : -lambda.real() / std::abs(lambda);
}

Vector measureGradient(Complex lambda, const ComplexVector& d, DampingMeasure measure) {
  Vector g(d.size());
  const double r = std::abs(lambda);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (measure == DampingMeasure::DecayRate) {
      g(i) = -d(i).real();
    } else {
      const double dr = (lambda.real() * d(i).real() + lambda.imag() * d(i).imag()) / r;
      g(i) = -d(i).real() / r + lambda.real() * dr / (r * r);
    }
  }
  return g;
}

// The mode with `label` (Im ≥ 0) whose eigenvector s (of Φ(T)) overlaps most with `previous`. If
// no mode has the label any more (labels come from participations: the cos/sin halves of a
// cyclic pair, or strongly coupled modes, can trade it between nearby designs), the mode that
// overlaps most with `previous`, whatever its label. Without `previous` (the first design; a
// frequency constraint of another label than the objective's, at every design) the label's least
// damped mode, the one that limits its stability. The first in the analysis's order (the highest
// |Im λ|) had been taken, which jumps to another root where two of the label's frequencies cross:
// the hover rotor-body's four "rotor flap" pairs, from γ = 7 to 7.5, went from the least damped
// root (decay 0.196) to the collective's (γ/16 = 0.469), and an optimization's objective with it.
int trackMode(const FloquetAnalysis& a, const std::string& label, const ComplexVector* previous) {
  // The label's Im ≥ 0 members; else any of its members (a frequency-locked pair on a branch with
  // both Im < 0); else, tracking, any mode.
  for (int pass = 0; pass < 3; ++pass) {
    const bool any_label = pass == 2, any_sign = pass >= 1;
    if (any_label && !previous) break;
    int best = -1;
    double best_score = -1;
    for (size_t k = 0; k < a.modes.size(); ++k) {
      if ((!any_label && a.modes[k].label != label) || (!any_sign && a.modes[k].exponent.imag() < 0)) continue;
      const double score = previous ? std::abs(previous->dot(a.eigenvectors.col(k).normalized()))
                                      : a.modes[k].exponent.real();
      if (best < 0 || score > best_score) best = static_cast<int>(k), best_score = score;
    }
    if (best >= 0) return best;
  }
  return -1;
}

// A mode whose pair has split into real roots (overdamped, or frequency-locked at 0 or 1/2 per
// rev) is two roots of one label with different decay rates: the measure is the stability margin,
// the least damped of them. Following the eigenvector instead can move onto the other root, and
// an optimizer maximizing damping then "improves" the root that does not limit stability.
int leastDampedRealRoot(const FloquetAnalysis& a, int k) {
  if (k < 0 || !a.modes[k].real_multiplier) return k;
  int best = k;
  for (size_t j = 0; j < a.modes.size(); ++j)
    if (a.modes[j].real_multiplier && a.modes[j].label == a.modes[k].label &&
        (a.modes[j].multiplier.real() < 0) == (a.modes[k].multiplier.real() < 0) &&
        a.modes[j].exponent.real() > a.modes[best].exponent.real())
      best = static_cast<int>(j);
  return best;
}

}  // namespace

DesignEvaluator::DesignEvaluator(DesignProblem problem) : problem_(std::move(problem)) {
  if (problem_.conditions.empty()) problem_.conditions.push_back({"nominal", {}});
}

Vector DesignEvaluator::initialPoint() const {
  Vector x(dimension());
  for (int i = 0; i < dimension(); ++i) x(i) = problem_.variables[i].initial;
  return x;
}
Vector DesignEvaluator::lowerBounds() const {
  Vector x(dimension());
  for (int i = 0; i < dimension(); ++i) x(i) = problem_.variables[i].lower;
  return x;
}
Vector DesignEvaluator::upperBounds() const {
  Vector x(dimension());
  for (int i = 0; i < dimension(); ++i) x(i) = problem_.variables[i].upper;
  return x;
}

const PointEvaluation& DesignEvaluator::evaluate(const Vector& x, bool gradients) {
  // A design evaluated before is not evaluated again (an NLopt restart after a failed design starts
  // at the best design so far, MMA's inner iterations repeat designs): its result, and the state
  // it left, are those of that evaluation. The newest match first.
  for (auto it = evaluated_.rbegin(); it != evaluated_.rend(); ++it)
    if (it->first.x.size() == x.size() && it->first.x == x && (it->second || !gradients)) {
      cache_ = it->first;
      restore(cache_.carried);
      last_reused_ = true;
      last_replayed_ = false;
      return cache_;
    }
  last_reused_ = last_replayed_ = false;
  if (replay_position_ < static_cast<int>(replay_.size())) {
    const PointEvaluation& next = replay_[replay_position_];
    if (next.x.size() == x.size() && next.x == x) {
      cache_ = next;
      ++replay_position_;
      restore(cache_.carried);  // the warm start and tracking the recorded run had after it
      last_replayed_ = true;
      evaluated_.emplace_back(cache_, true);
      return cache_;
    }
    replay_diverged_ = true;
  }
  replay_.clear();
  cache_ = evaluateWith(x, problem_.gradient, gradients);
  evaluated_.emplace_back(cache_, gradients);
  return cache_;
}

void DesignEvaluator::replay(std::vector<PointEvaluation> recorded) {
  replay_ = std::move(recorded);
  replay_position_ = 0;
  replay_diverged_ = false;
}

PointEvaluation DesignEvaluator::evaluateWith(const Vector& x, SensitivityMethod method, bool gradients) {
  const auto start = Clock::now();
  PointEvaluation out = evaluatePoint(x, method, gradients);
  // Timed here, so that a design that failed (a trim, a refused method: evaluatePoint returns
  // early) has its time too: it was written 0 in history.jsonl.
  out.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  out.carried = carriedState();
  return out;
}

std::vector<CarriedState> DesignEvaluator::carriedState() const {
  std::vector<CarriedState> state(problem_.conditions.size());
  for (size_t c = 0; c < state.size(); ++c) {
    state[c].trim_unknowns = problem_.model->warmStart(static_cast<int>(c));
    if (c < previous_mode_vectors_.size()) state[c].mode_vector = previous_mode_vectors_[c];
    if (c < previous_frequencies_.size()) state[c].frequencies = previous_frequencies_[c];
  }
  return state;
}

void DesignEvaluator::restore(const std::vector<CarriedState>& state) {
  if (state.empty()) return;
  previous_mode_vectors_.resize(state.size());
  previous_frequencies_.resize(state.size());
  for (size_t c = 0; c < state.size(); ++c) {
    problem_.model->setWarmStart(static_cast<int>(c), state[c].trim_unknowns);
    previous_mode_vectors_[c] = state[c].mode_vector;
    previous_frequencies_[c] = state[c].frequencies;
  }
}

PointEvaluation DesignEvaluator::evaluatePoint(const Vector& x, SensitivityMethod method, bool gradients) {
  PointEvaluation out;
  out.x = x;
  const int P = dimension();
  std::vector<std::string> names;
  for (const auto& v : problem_.variables) names.push_back(v.name);
  std::vector<double> constraint_values;
  std::vector<Vector> constraint_rows;
  auto addConstraint = [&](std::string name, double value, Vector gradient) {
    out.constraint_names.push_back(std::move(name));
    constraint_values.push_back(value);
    constraint_rows.push_back(std::move(gradient));
  };
  if (previous_mode_vectors_.size() < problem_.conditions.size())
    previous_mode_vectors_.resize(problem_.conditions.size());
  if (previous_frequencies_.size() < problem_.conditions.size())
    previous_frequencies_.resize(problem_.conditions.size());
  // The tracked eigenvectors move on only with a design that evaluated completely: a failed one
  // (a trim, a non-finite measure) must not become the reference of the next design's tracking.
  std::vector<ComplexVector> tracked_vectors = previous_mode_vectors_;
  out.objective = INFINITY;
  // Gradients the method could not give (refused, docs/models.md N-8; a solver failure): the
  // design fails, but its values are computed at every condition and kept with the reason, and
  // no further gradient is computed.
  std::string gradient_failure;
  const bool with_gradients = gradients && P > 0;
  try {
    for (size_t c = 0; c < problem_.conditions.size(); ++c) {
      std::vector<std::pair<std::string, double>> values = problem_.conditions[c].values;
      for (int i = 0; i < P; ++i) values.emplace_back(names[i], x(i));
      std::string failure;
      auto system = problem_.model->build(values, static_cast<int>(c), &failure);
      if (problem_.model->isTrimmed()) ++trims_;
      if (!system) {
        out.failure = "condition '" + problem_.conditions[c].name + "': " + failure;
        return out;
      }
      FloquetOptions options = problem_.floquet;
      options.modal_matrices = method == SensitivityMethod::Adjoint;
      const FloquetAnalysis analysis = analyzeFloquet(*system, options);
      ++floquet_analyses_;
      ConditionResult result;
      result.exponents = analysis.exponents();
      for (const auto& m : analysis.modes) result.labels.push_back(m.label);
      result.measure = NAN;
      result.measure_gradient = Vector::Constant(P, NAN);
      const ComplexVector* previous = previous_mode_vectors_[c].size() ? &previous_mode_vectors_[c] : nullptr;
      result.objective_mode = leastDampedRealRoot(analysis, trackMode(analysis, problem_.objective.mode, previous));
      auto unknownMode = [&](const std::string& label, const std::string& spec_path) {
        out.failure = "no mode labelled '" + label + "' at condition '" + problem_.conditions[c].name + "'";
        out.unknown_mode_path = spec_path;
        std::vector<std::string> labels;
        std::string listed;
        for (const auto& m : analysis.modes)
          if (std::find(labels.begin(), labels.end(), m.label) == labels.end()) {
            labels.push_back(m.label);
            listed += (listed.empty() ? "'" : ", '") + m.label + "'";
          }
        out.failure += " (its modes are labelled " + listed + ")";
        out.conditions.push_back(result);  // its exponents and labels (and measure, once known)
        return out;
      };
      if (result.objective_mode < 0) return unknownMode(problem_.objective.mode, "/design/objective/mode");
      tracked_vectors[c] = analysis.eigenvectors.col(result.objective_mode).normalized();
      // −Re λ/|λ| of a root that is zero to the integration's accuracy is the direction of
      // round-off: the free body of rotor_body_hover (λ = −7e-17) measured 1, a "critically
      // damped" neutral mode, and the optimizer stopped there as a success. `analyze` and `sweep`
      // write null for it (damping_ratio.hpp); here the design fails with the reason.
      if (problem_.objective.measure == DampingMeasure::DampingRatio &&
          !std::isfinite(dampingRatio(analysis, result.objective_mode))) {
        const Complex lambda = analysis.modes[result.objective_mode].exponent;
        char numbers[160];
        std::snprintf(numbers, sizeof numbers, "%.3g %+.3gi, |λ| below the resolution %.3g",
                      lambda.real(), lambda.imag(), exponentResolution(analysis, result.objective_mode));
        out.failure = "condition '" + problem_.conditions[c].name + "': the damping ratio of the '" +
                      problem_.objective.mode + "' mode is undefined: its exponent (" + numbers +
                      ") is zero to the integration's accuracy; maximize its decay_rate instead";
        out.conditions.push_back(result);
        return out;
      }

      const std::string at_condition =
          problem_.conditions.size() > 1 ? "condition '" + problem_.conditions[c].name + "': " : "";
      ComplexMatrix d = ComplexMatrix::Zero(analysis.modes.size(), P);
      if (with_gradients && gradient_failure.empty()) {
        try {
          const ParameterSelection selection = selectParameters(*system, names);
          if (method == SensitivityMethod::Adjoint)
            d = adjointExponentSensitivity(*system, analysis, selection).d_exponent;
          else if (method == SensitivityMethod::ChainRule)
            d = chainRuleExponentSensitivity(*system, analysis, selection, options.integrator).d_exponent;
          else
            d = finiteDifferenceExponentSensitivity(*system, analysis, selection, options, problem_.finite_difference)
                    .d_exponent;
        } catch (const IllConditionedModesError& failure) {
          // Every mode's analytic derivative is spoiled there, the objective's too (docs/models.md
          // N-8): the design fails, with the way through such designs.
          gradient_failure = at_condition + failure.what() +
                             ". To optimize through such designs: \"optimizer\": {\"gradient\": \"finite_difference\"}";
        } catch (const std::exception& failure) {
          gradient_failure = at_condition + failure.what();
        }
      }
      if (with_gradients && !gradient_failure.empty()) d.setConstant(Complex(NAN, NAN));
      const Complex lambda = analysis.modes[result.objective_mode].exponent;
      result.measure = measureOf(lambda, problem_.objective.measure);
      result.measure_gradient = measureGradient(lambda, d.row(result.objective_mode).transpose(), problem_.objective.measure);
      out.objective = std::min(out.objective, result.measure);

      const std::string at = problem_.conditions.size() > 1 ? " @" + problem_.conditions[c].name : "";
      if (problem_.decay_margin) {
        // One constraint per pair of modes: within each label the modes sorted by decay rate, every
        // other one (a complex pair has one decay rate; a frequency-locked pair of real multipliers
        // two, and the slower one is kept). Ordered by label, so that a frequency crossing between
        // differently labelled modes does not permute the constraints under the optimizer.
        std::vector<int> order(analysis.modes.size());
        for (size_t k = 0; k < order.size(); ++k) order[k] = static_cast<int>(k);
        std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
          if (analysis.modes[a].label != analysis.modes[b].label) return analysis.modes[a].label < analysis.modes[b].label;
          return -analysis.modes[a].exponent.real() < -analysis.modes[b].exponent.real();
        });
        std::string current;
        int position = 0;
        for (int k : order) {
          if (analysis.modes[k].label != current) current = analysis.modes[k].label, position = 0;
          if (position++ % 2 != 0) continue;
          addConstraint("decay_rate[" + analysis.modes[k].label + " " + std::to_string(position / 2) + "]" + at,
                        -analysis.modes[k].exponent.real() - *problem_.decay_margin, -d.row(k).transpose().real());
        }
      }
      for (size_t i = 0; i < problem_.frequencies.size(); ++i) {
        const auto& fc = problem_.frequencies[i];
        const int k = fc.mode == problem_.objective.mode ? result.objective_mode : trackMode(analysis, fc.mode, nullptr);
        if (k < 0) return unknownMode(fc.mode, "/design/constraints/frequencies/" + std::to_string(i) + "/mode");
        // The dominant branch where it is unambiguous: its harmonic outweighs all the others
        // together (always so for a time-invariant system, whose eigenvector is one harmonic). An
        // optimizer's step may change the frequency a lot (an overdamped flap root at the start
        // becoming a 0.98/rev pair), and that change is real. Where no harmonic dominates, the
        // dominant harmonic of a strongly coupled mode can switch between nearby points: then a
        // jump of more than 3/4 of a harmonic takes the branch nearest the previous frequency
        // (continuity). With the principal branch rule the frequency is unwrapped the same way.
        // Continuity is for nearby points only: across a step over which the frequency's own
        // derivative (here or at the previous design) moves it by more than a quarter harmonic,
        // the jump may be real (the flap-lag-pitch rotor's pitch mode climbs 370/rev per unit of
        // cg offset, 1.6/rev in one Ipopt step; the nearest branch put it two harmonics low, and a
        // design with its pitch at 5.5/rev met pitch ≤ 3.5/rev), and the branch is the analysis's.
        // A real multiplier is its own conjugate: ±Im λ are one root (a locked pair may have both
        // members at −(k + 1/2)/rev), its frequency |Im λ|.
        double f = analysis.modes[k].exponent.imag();
        if (analysis.modes[k].real_multiplier) f = std::abs(f);
        const auto previous = previous_frequencies_[c].find(fc.mode);
        const bool tracked = previous != previous_frequencies_[c].end();
        const double harmonic = kTwoPi / analysis.period;
        const bool unambiguous = problem_.floquet.branch == BranchRule::Dominant &&
                                 analysis.modes[k].dominant_harmonic_fraction > 0.5;
        const Vector df = d.row(k).transpose().imag();
        const bool has_rate = with_gradients && gradient_failure.empty() && df.allFinite();
        double predicted_change = 0;  // |∇f · Δx| by the gradients known at either end
        if (tracked && previous->second.design.size() == P) {
          const Vector step = x - previous->second.design;
          if (has_rate) predicted_change = std::abs(df.dot(step));
          const Vector& rate = previous->second.gradient;
          if (rate.size() == P && rate.allFinite()) predicted_change = std::max(predicted_change, std::abs(rate.dot(step)));
        }
        if (!unambiguous && tracked && std::abs(f - previous->second.value) > 0.75 * harmonic &&
            predicted_change <= 0.25 * harmonic)
          f -= harmonic * std::round((f - previous->second.value) / harmonic);
        previous_frequencies_[c][fc.mode] = {f, x, has_rate ? df : Vector()};
        if (std::isfinite(fc.at_least)) addConstraint("frequency[" + fc.mode + "] >= " + std::to_string(fc.at_least) + at, f - fc.at_least, df);
        if (std::isfinite(fc.at_most)) addConstraint("frequency[" + fc.mode + "] <= " + std::to_string(fc.at_most) + at, fc.at_most - f, -df);
      }
      if (!problem_.control_limits.empty()) {
        auto* trimmed = dynamic_cast<trim::TrimmedBladeSystem*>(system.get());
        const auto indices = selectParameters(*system, names).indices;
        Matrix dz = Matrix::Zero(9, P);
        if (with_gradients && gradient_failure.empty()) {
          try {
            dz = trimmed->trimSensitivityFor(indices).dunknowns_dp;
          } catch (const std::exception& failure) {
            gradient_failure = at_condition + "trim sensitivity: " + failure.what();
          }
        }
        if (with_gradients && !gradient_failure.empty()) dz.setConstant(NAN);
        const char* control_names[3] = {"collective", "cosine_cyclic", "sine_cyclic"};
        for (const auto& limit : problem_.control_limits) {
          const double value = trimmed->trim().unknowns(limit.control);
          const Vector grad = dz.row(limit.control).transpose();
          if (std::isfinite(limit.lower)) addConstraint(std::string(control_names[limit.control]) + " >= lower" + at, value - limit.lower, grad);
          if (std::isfinite(limit.upper)) addConstraint(std::string(control_names[limit.control]) + " <= upper" + at, limit.upper - value, -grad);
        }
      }
      if (auto* trimmed = dynamic_cast<trim::TrimmedBladeSystem*>(system.get())) result.trim = trimmed->trim();
      out.conditions.push_back(std::move(result));
    }
  } catch (const std::exception& failure) {
    out.failure = failure.what();
    return out;
  }
  out.constraints = Eigen::Map<const Vector>(constraint_values.data(), constraint_values.size());
  out.constraint_gradients.resize(constraint_values.size(), P);
  for (size_t i = 0; i < constraint_rows.size(); ++i) out.constraint_gradients.row(i) = constraint_rows[i].transpose();
  out.values_complete = true;
  out.ok = std::isfinite(out.objective) && out.constraints.allFinite();
  if (!out.ok && out.failure.empty()) out.failure = "non-finite objective or constraint";
  if (out.ok && !gradient_failure.empty()) {
    out.ok = false;
    out.failure = gradient_failure;
  }
  // A gradient with a NaN would steer the optimizer anywhere: the design point failed.
  // Named, with the usual cause: a mode without a derivative (a defective root, or a mode above the
  // eigenvector-range limit under finite differences) that the objective or a constraint measures.
  std::string non_finite;
  for (size_t c = 0; c < out.conditions.size(); ++c)
    if (!out.conditions[c].measure_gradient.allFinite())
      non_finite += std::string(non_finite.empty() ? "" : ", ") + "the objective" +
                    (out.conditions.size() > 1 ? " at condition '" + problem_.conditions[c].name + "'" : "");
  for (Eigen::Index i = 0; i < out.constraint_gradients.rows(); ++i)
    if (!out.constraint_gradients.row(i).allFinite())
      non_finite += (non_finite.empty() ? "" : ", ") + out.constraint_names[i];
  if (out.ok && gradients && !non_finite.empty()) {
    out.ok = false;
    out.failure = "non-finite gradient of " + non_finite +
                  " (its mode has no derivative here: a defective root, or an eigenvector range above the limit of "
                  "docs/models.md N-8; the method's notes say which)";
  }
  if (out.ok) previous_mode_vectors_ = std::move(tracked_vectors);
  return out;
}

}  // namespace rotorsens::design
