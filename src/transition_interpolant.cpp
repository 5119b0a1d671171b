#include "rotorsens/transition_interpolant.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rotorsens {

void TransitionInterpolant::appendStep(double step_end, double step_size,
                                       const std::vector<Matrix>& derivatives, int segment) {
  if (!(step_size > 0) || derivatives.empty())
    throw std::invalid_argument("TransitionInterpolant::appendStep: a step needs a positive size and a value");
  if (!steps_.empty() && !(step_end > steps_.back().end))
    throw std::invalid_argument("TransitionInterpolant::appendStep: steps must be appended in increasing psi");
  Step step{step_end, step_size, segment, Matrix(static_cast<Eigen::Index>(n_) * n_, static_cast<Eigen::Index>(derivatives.size()))};
  // Scaled so that Φ(t_n + s h) = Σ_k c_k s^k with s in [−1, 0]: Horner's rule needs no powers of h.
  double scale = 1.0;
  for (size_t k = 0; k < derivatives.size(); ++k) {
    if (derivatives[k].rows() != n_ || derivatives[k].cols() != n_)
      throw std::invalid_argument("TransitionInterpolant::appendStep: derivative of the wrong size");
    if (k > 0) scale *= step_size / static_cast<double>(k);
    step.coefficients.col(k) = scale * Eigen::Map<const Vector>(derivatives[k].data(), step.coefficients.rows());
  }
  steps_.push_back(std::move(step));
}

Matrix TransitionInterpolant::operator()(double psi, int* segment) const {
  const double resolution = 1e-13 * std::max(1.0, std::abs(end()));
  if (steps_.empty() || !(psi >= start() - resolution && psi <= end() + resolution)) {
    std::ostringstream message;
    message << "TransitionInterpolant: psi = " << psi << " is outside the integrated span [" << start() << ", "
            << end() << "]";
    throw std::out_of_range(message.str());
  }
  // The first step whose end is at or after ψ.
  const auto found = std::lower_bound(steps_.begin(), steps_.end(), psi,
                                      [](const Step& step, double value) { return step.end < value; });
  const Step& step = found == steps_.end() ? steps_.back() : *found;
  if (segment) *segment = step.segment;
  const double s = (psi - step.end) / step.size;
  const Matrix& c = step.coefficients;
  Vector phi = c.col(c.cols() - 1);
  for (Eigen::Index k = c.cols() - 2; k >= 0; --k) phi = s * phi + c.col(k);
  return Eigen::Map<const Matrix>(phi.data(), n_, n_);
}

}  // namespace rotorsens
