#pragma once
/// \file transition_interpolant.hpp
/// Φ(ψ) anywhere in one period, from the integration that produced the analysis's samples: CVODES
/// carries, over each step [t_{n−1}, t_n], the interpolating polynomial of its method (the
/// Nordsieck history, y(t) = Σ_k y⁽ᵏ⁾(t_n)(t − t_n)ᵏ/k!, k ≤ the step's order). It is the
/// polynomial CVODES itself samples the output azimuths from, so Φ between the samples is as
/// accurate as at them and costs a polynomial evaluation instead of a new integration (the
/// adaptive panels of Eq. 24 place their nodes there, docs/models.md N-5).

#include <vector>

#include "rotorsens/types.hpp"

namespace rotorsens {

class TransitionInterpolant {
 public:
  explicit TransitionInterpolant(int dimension = 0) : n_(dimension) {}

  /// Appends the step ending at `step_end` of size `step_size` > 0, whose polynomial has the
  /// Taylor coefficients `derivatives[k]` = d^kΦ/dψ^k at the step's end (k = 0..order, n×n each).
  /// Steps are appended in increasing ψ, each starting where the previous one ended.
  /// `segment`: of an integration restarted from Φ = I at segment starts (transition_matrix.hpp),
  /// the segment the step belongs to; its polynomial is then Φ(ψ, σ_segment).
  void appendStep(double step_end, double step_size, const std::vector<Matrix>& derivatives, int segment = 0);

  /// Φ(ψ) for ψ in [start(), end()] (std::out_of_range outside, up to round-off); of a segmented
  /// integration Φ(ψ, σ_s), with s written to `segment`.
  Matrix operator()(double psi, int* segment = nullptr) const;

  double start() const { return steps_.empty() ? 0.0 : steps_.front().end - steps_.front().size; }
  double end() const { return steps_.empty() ? 0.0 : steps_.back().end; }
  int steps() const { return static_cast<int>(steps_.size()); }
  int dimension() const { return n_; }

 private:
  struct Step {
    double end, size;
    int segment;
    Matrix coefficients;  // n² × (order + 1): column k is h^k/k! d^kΦ/dψ^k (column-major Φ)
  };
  int n_;
  std::vector<Step> steps_;
};

}  // namespace rotorsens
