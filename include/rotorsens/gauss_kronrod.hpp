#pragma once
/// \file gauss_kronrod.hpp
/// The (2n+1)-point Kronrod extension of the n-point Gauss–Legendre rule on [−1, 1]: the n Gauss
/// nodes plus n+1 more, exact for polynomials of degree 3n+1, so that one set of evaluations gives
/// both a result (Kronrod) and an error estimate (its difference from the embedded Gauss rule).
/// Computed once in double: the n+1 new nodes are the zeros of the Stieltjes polynomial
/// E_{n+1} = Σ_k c_k P_k (orthogonal to every polynomial of degree ≤ n under the weight P_n), which
/// interlace with the Gauss nodes; the weights make the rule exact on P_0, …, P_2n.

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "rotorsens/gauss_legendre.hpp"

namespace rotorsens {

template <int N>
struct GaussKronrodRule {
  static constexpr int gauss_size = N;
  static constexpr int size = 2 * N + 1;
  double node[size];          ///< increasing
  double weight[size];        ///< of the Kronrod rule
  double gauss_weight[size];  ///< of the embedded N-point Gauss rule (0 on the Kronrod-only nodes)

  GaussKronrodRule() {
    const GaussLegendreRule<N>& gauss = gaussLegendre<N>();
    const GaussLegendreRule<2 * N + 2>& exact = gaussLegendre<2 * N + 2>();  // degree 4N+3 ≥ 3N+1
    // Stieltjes coefficients: c_{N+1} = 1; E_{N+1} has the parity of N+1, so only the c_k with
    // k ≡ N+1 (mod 2) are unknown, fixed by the odd j (the even-j conditions hold by parity).
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N + 2, N + 2);  // M(j, k) = ∫ P_N P_k P_j
    for (int q = 0; q < exact.size; ++q) {
      const Eigen::VectorXd P = legendre(exact.node[q], N + 1);
      for (int j = 0; j <= N + 1; ++j)
        for (int k = 0; k <= N + 1; ++k) M(j, k) += exact.weight[q] * P(N) * P(k) * P(j);
    }
    std::vector<int> rows, columns;
    for (int j = 1; j <= N; j += 2) rows.push_back(j);
    for (int k = (N + 1) % 2; k <= N; k += 2) columns.push_back(k);
    Eigen::MatrixXd system(rows.size(), columns.size());
    Eigen::VectorXd rhs(rows.size());
    for (size_t r = 0; r < rows.size(); ++r) {
      rhs(r) = -M(rows[r], N + 1);
      for (size_t c = 0; c < columns.size(); ++c) system(r, c) = M(rows[r], columns[c]);
    }
    const Eigen::VectorXd solved = system.fullPivLu().solve(rhs);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(N + 2);
    c(N + 1) = 1.0;
    for (size_t k = 0; k < columns.size(); ++k) c(columns[k]) = solved(k);
    auto stieltjes = [&](double x) { return legendre(x, N + 1).dot(c); };
    // One zero between consecutive Gauss nodes and in each end interval (interlacing).
    double bracket[N + 2];
    bracket[0] = -1.0;
    for (int i = 0; i < N; ++i) bracket[i + 1] = gauss.node[N - 1 - i];  // gauss nodes decrease
    bracket[N + 1] = 1.0;
    for (int i = 0; i <= N; ++i) {
      double a = bracket[i], b = bracket[i + 1], fa = stieltjes(a);
      for (int iteration = 0; iteration < 200 && b - a > 1e-17; ++iteration) {
        const double m = 0.5 * (a + b), fm = stieltjes(m);
        if ((fm < 0) == (fa < 0)) a = m, fa = fm;
        else b = m;
      }
      node[2 * i] = 0.5 * (a + b);
      if (i < N) node[2 * i + 1] = bracket[i + 1];
    }
    // Weights: exact on P_0 … P_2N (∫P_0 = 2, the others 0).
    Eigen::MatrixXd V(size, size);
    for (int i = 0; i < size; ++i) V.col(i) = legendre(node[i], 2 * N);
    Eigen::VectorXd moments = Eigen::VectorXd::Zero(size);
    moments(0) = 2.0;
    const Eigen::VectorXd w = V.fullPivLu().solve(moments);
    for (int i = 0; i < size; ++i) {
      weight[i] = w(i);
      gauss_weight[i] = i % 2 == 1 ? gauss.weight[N - 1 - (i - 1) / 2] : 0.0;
    }
  }

 private:
  static Eigen::VectorXd legendre(double x, int degree) {  // P_0(x) … P_degree(x)
    Eigen::VectorXd P(degree + 1);
    P(0) = 1.0;
    if (degree >= 1) P(1) = x;
    for (int k = 2; k <= degree; ++k) P(k) = ((2.0 * k - 1.0) * x * P(k - 1) - (k - 1.0) * P(k - 2)) / k;
    return P;
  }
};

/// Weights of ∫_{−1}^{t} of the polynomial (degree 2N) interpolating the rule's 2N+1 nodes:
/// w_g(t) = ∫_{−1}^{t} ℓ_g(τ) dτ with ℓ_g the Lagrange basis, so Σ_g w_g(t) f(x_g) integrates a
/// panel's function up to any t in [−1, 1] from the panel's own evaluations (the eigenvector
/// derivatives need the integral up to each sample, docs/models.md N-6). ℓ_g has degree 2N, which
/// the (N+1)-point Gauss rule on [−1, t] integrates exactly; w_g(1) are the Kronrod weights (the
/// rule is interpolatory).
template <int N>
void partialIntegralWeights(const GaussKronrodRule<N>& rule, double t, double* weights) {
  constexpr int size = GaussKronrodRule<N>::size;
  const GaussLegendreRule<N + 1>& gauss = gaussLegendre<N + 1>();
  const double middle = 0.5 * (t - 1.0), half = 0.5 * (t + 1.0);
  for (int g = 0; g < size; ++g) weights[g] = 0.0;
  for (int q = 0; q < N + 1; ++q) {
    const double tau = middle + half * gauss.node[q];
    for (int g = 0; g < size; ++g) {
      double basis = 1.0;
      for (int h = 0; h < size; ++h)
        if (h != g) basis *= (tau - rule.node[h]) / (rule.node[g] - rule.node[h]);
      weights[g] += half * gauss.weight[q] * basis;
    }
  }
}

template <int N>
const GaussKronrodRule<N>& gaussKronrod() {
  static const GaussKronrodRule<N> rule;
  return rule;
}

}  // namespace rotorsens
