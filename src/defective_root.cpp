#include "rotorsens/defective_root.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace rotorsens {

namespace {

// A singular value of Φ(T) − Λ₀ below this (relative to ‖Φ(T)‖) is a null direction: the
// integration's error leaves ε ≈ rtol·‖Φ‖ there, where a chain's top keeps O(|Λ₀|·T·‖N‖) (the
// hover rotor's free body: 2π; the critically damped blade: 2π·e^{−2π}).
constexpr double kNull = 1e-7;
// And the smallest singular value that is not null must clear it by this factor: no clear gap,
// no rank (a near-defective pair whose split is the model's is then left null).
constexpr double kGap = 1e3;
// W_c's Gram block Zᵀ[X T] more ill-conditioned than this: no dual basis.
constexpr double kDualCondition = 1e8;
// Of the block's X columns (Eq. D-6: they vanish when the starts persist), relative to its size.
constexpr double kVanishing = 1e-6;

// The right singular vectors of M for its `count` smallest singular values, and the check that
// exactly `count` of them are null (σ ≤ kNull·scale, the next above kGap·kNull·scale).
bool nullSpace(const ComplexMatrix& M, int count, double scale, ComplexMatrix* basis, int* null_count) {
  const Eigen::JacobiSVD<ComplexMatrix> svd(M, Eigen::ComputeFullV);
  const Vector& sigma = svd.singularValues();  // descending
  const int n = static_cast<int>(sigma.size());
  int small = 0;
  while (small < n && sigma(n - 1 - small) <= kNull * scale) ++small;
  if (null_count) *null_count = small;
  if (count < 0) count = small;
  if (small != count || count == 0) return false;
  if (count < n && sigma(n - 1 - count) < kGap * kNull * scale) return false;
  *basis = svd.matrixV().rightCols(count);
  return true;
}

std::string listModes(const std::vector<int>& cluster) {
  std::ostringstream list;
  for (int k : cluster) list << ' ' << k;
  return list.str();
}

}  // namespace

ComplexMatrix DefectiveJordanBasis::basis() const {
  ComplexMatrix B(starts.rows(), starts.cols() + tops.cols());
  B << starts, tops;
  return B;
}

DefectiveJordanBasis defectiveJordanBasis(const FloquetAnalysis& analysis, const std::vector<int>& cluster) {
  DefectiveJordanBasis out;
  const int n = analysis.dimension;
  const int m = static_cast<int>(cluster.size());
  if (analysis.diagnostics.segments != 1) {
    out.why = "the analysis is segmented (docs/models.md N-7): Φ(T) is not formed accurately enough for its Jordan basis";
    return out;
  }
  Complex mean = 0;
  for (int k : cluster) mean += analysis.modes[k].multiplier;
  out.multiplier = mean / double(m);
  const ComplexMatrix D = analysis.monodromy.cast<Complex>() - out.multiplier * ComplexMatrix::Identity(n, n);
  const double scale = std::max(1.0, analysis.monodromy.norm());
  int r = 0;
  ComplexMatrix X;
  if (!nullSpace(D, -1, scale, &X, &r)) {
    out.why = "Φ(T) − Λ₀ has no clearly separated null space";
    return out;
  }
  // Chains of length two or less: (Φ(T) − Λ₀)² vanishes on the whole cluster (Eq. D-2).
  ComplexMatrix Q, Z;
  int r2 = 0;
  const ComplexMatrix D2 = D * D;
  if (!nullSpace(D2, m, scale * scale, &Q, &r2) || r >= m) {
    out.why = r >= m ? "its eigenvectors do not coincide to Φ(T)'s accuracy"
                     : "(Φ(T) − Λ₀)² has " + std::to_string(r2) + " null directions for " + std::to_string(m) +
                           " roots: a Jordan chain longer than two, or another root at the same multiplier";
    return out;
  }
  if (!nullSpace(ComplexMatrix(D2.transpose()), m, scale * scale, &Z, nullptr)) {
    out.why = "the left invariant subspace is not separated";
    return out;
  }
  // T: the part of ker D² orthogonal to ker D.
  const ComplexMatrix rest = Q - X * (X.adjoint() * Q);
  const Eigen::JacobiSVD<ComplexMatrix> complement(rest, Eigen::ComputeThinU);
  out.starts = X;
  out.tops = complement.matrixU().leftCols(m - r);
  const ComplexMatrix B = out.basis();
  const ComplexMatrix gram = Z.transpose() * B;
  const Vector sigma = Eigen::JacobiSVD<ComplexMatrix>(gram).singularValues();
  if (!(sigma(m - 1) > 0) || sigma(0) / sigma(m - 1) > kDualCondition) {
    out.why = "its left and right invariant subspaces are too nearly orthogonal for a dual basis";
    return out;
  }
  out.dual = gram.inverse() * Z.transpose();
  out.usable = true;
  return out;
}

double chainStartResidual(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                          const DefectiveJordanBasis& basis, const ParameterSelection& parameters, int parameter) {
  const std::string& name = parameters.names[parameter];
  const double value = system.parameter(name);
  const double h = 1e-3 * std::max(std::abs(value), system.parameterScale(name));
  std::unique_ptr<PeriodicSystem> shifted[2] = {system.clone(), system.clone()};
  shifted[0]->setParameter(name, value + h);
  shifted[1]->setParameter(name, value - h);
  const int n = analysis.dimension;
  const int N = static_cast<int>(analysis.azimuths.size());
  double worst = 0;
  auto residual = [&](const Matrix& E, const ComplexMatrix& x) {
    const double size = E.norm() * x.norm();
    if (size == 0) return;  // the parameter does not enter here
    worst = std::max(worst, (E.cast<Complex>() * x).norm() / size);
  };
  Matrix A, A_shifted(n, n);
  std::vector<Matrix> dA;
  for (int j = 0; j < N; ++j) {
    const double psi = analysis.azimuths[j];
    const ComplexMatrix x = analysis.phi[j].cast<Complex>() * basis.starts;  // e^{λ₀ψ} u_x(ψ)
    system.systemMatrixDerivatives(psi, parameters.indices, A, dA);  // the adjoint's selection: memoized nodes recur
    residual(dA[parameter], x);
    for (const auto& other : shifted) {
      other->systemMatrix(psi, A_shifted);
      residual(A_shifted - A, x);
    }
    if (system.isTimeInvariant()) break;  // every azimuth the same
  }
  return worst;
}

DefectiveBlock adjointDefectiveBlock(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                                     const DefectiveJordanBasis& basis, const ParameterSelection& parameters,
                                     int parameter) {
  DefectiveBlock out;
  if (!system.azimuthallySmooth()) {
    out.unavailable = "not azimuthally smooth: the trapezoid rule on the analysis's azimuths does not resolve its block";
    return out;
  }
  const int N = static_cast<int>(analysis.azimuths.size());
  const int m = static_cast<int>(basis.dual.rows());
  const int r = basis.rank();
  const ComplexMatrix B = basis.basis();
  ComplexMatrix all = ComplexMatrix::Zero(m, m), even = ComplexMatrix::Zero(m, m);
  double size = 0;  // Σ ‖W_cΦ⁻¹‖‖A′‖‖ΦB‖
  Matrix A;
  std::vector<Matrix> dA;
  for (int j = 0; j < N; ++j) {
    system.systemMatrixDerivatives(analysis.azimuths[j], parameters.indices, A, dA);  // as chainStartResidual
    const ComplexMatrix phi = analysis.phi[j].cast<Complex>();
    // W_c Φ(ψ)⁻¹ A′ Φ(ψ) B: the rows W_c Φ⁻¹ solve Φᵀ y = w (no inverse formed).
    const ComplexMatrix left = phi.transpose().partialPivLu().solve(basis.dual.transpose()).transpose();
    const ComplexMatrix right = phi * B;
    const ComplexMatrix value = left * dA[parameter].cast<Complex>() * right;
    size += left.norm() * dA[parameter].norm() * right.norm();
    all += value;
    if (j % 2 == 0) even += value;
  }
  out.evaluations = N;
  all /= double(N);
  even /= double((N + 1) / 2);
  out.G = all;
  out.scale = size / N;
  // The rule on every other azimuth, relative to the block's size: the T×X block is periodic
  // whatever the parameter, the X×X and T×T blocks only where the starts persist (Eq. D-8); the
  // X×T block carries secular terms and is not used.
  const double reference = std::max(out.scale, all.cwiseAbs().maxCoeff());
  const Matrix difference = (all - even).cwiseAbs();
  auto relative = [&](double d) { return N % 2 != 0 ? NAN : (reference == 0 ? d : d / reference); };
  out.coupling_error = relative(difference.bottomLeftCorner(m - r, r).maxCoeff());
  out.rest_error = relative(std::max(difference.topLeftCorner(r, r).maxCoeff(),
                                     difference.bottomRightCorner(m - r, m - r).maxCoeff()));
  return out;
}

DefectiveBlock chainRuleDefectiveBlock(const FloquetAnalysis& analysis, const DefectiveJordanBasis& basis,
                                       const Matrix& dphi_dp_end) {
  DefectiveBlock out;
  const double factor = analysis.period * std::abs(basis.multiplier);
  out.scale = basis.dual.norm() * dphi_dp_end.norm() * basis.basis().norm() / factor;
  out.G = basis.dual * dphi_dp_end.cast<Complex>() * basis.basis() / (analysis.period * basis.multiplier);
  return out;
}

CloseDistinctRoots closeDistinctRoots(const FloquetAnalysis& analysis, const std::vector<int>& group) {
  CloseDistinctRoots out;
  const int n = analysis.dimension;
  const int m = static_cast<int>(group.size());
  out.relative_tolerance = std::max(analysis.integrator.relative_tolerance, 1e-16);
  const double repeated = FloquetOptions().lock_tolerance;  // one repeated multiplier (repeatedMultiplierClusters)
  Complex mean = 0;
  for (int k : group) mean += analysis.modes[k].multiplier;
  // The condition numbers of the simple roots: a repeated root's depend on the basis of its
  // eigenspace the eigensolver chose (the free body's two zeros: 6e5 to 8e5 for 3.9e5 of the pair
  // beside them at ν_β = 1 + 1e-6); all of them where every root is repeated.
  std::vector<bool> repeats(m, false);
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b) {
      const Complex lambda = analysis.modes[group[a]].exponent;
      const double distance = distanceModuloHarmonics(analysis.modes[group[b]].exponent, lambda, analysis.period);
      out.spread = std::max(out.spread, distance);
      if (distance > repeated * (1.0 + std::abs(lambda))) {
        if (!(distance >= out.closest)) out.closest = distance;
      } else {
        repeats[a] = repeats[b] = true;
      }
    }
  const bool any_simple = std::find(repeats.begin(), repeats.end(), false) != repeats.end();
  for (int a = 0; a < m; ++a)
    if (!repeats[a] || !any_simple) out.condition = std::max(out.condition, analysis.modes[group[a]].condition_number);
  // Φ(T) is the analysis's own only unsegmented (as for the Jordan basis).
  if (analysis.diagnostics.segments != 1 || m == 0 || m > n) return out;
  const ComplexMatrix D = analysis.monodromy.cast<Complex>() - (mean / double(m)) * ComplexMatrix::Identity(n, n);
  const Vector sigma = Eigen::JacobiSVD<ComplexMatrix>(ComplexMatrix(D * D)).singularValues();  // descending
  const double scale = std::max(1.0, analysis.monodromy.norm());
  out.sigma = sigma(n - m);
  out.floor = kDistinctRootMargin * out.relative_tolerance * scale * scale;
  // The group's invariant subspace must stand apart (the next singular value kGap above): a chain
  // longer than two, or another root at the multiplier, leaves no such gap (m = n: nothing else).
  out.distinct = out.sigma > out.floor && (m == n || sigma(n - m - 1) >= kGap * out.sigma);
  return out;
}

std::vector<std::vector<int>> defectiveMultiplierGroups(const FloquetAnalysis& analysis) {
  // The eigensolver may return the four eigenvectors of two chains at one multiplier as two
  // coinciding pairs (two defective clusters): one Jordan analysis takes them together, with any
  // other mode at that multiplier. The computed roots of a chain are O(√ε) apart.
  const double rtol = std::max(analysis.integrator.relative_tolerance, 1e-16);
  const double near = 100 * std::max(1e-6, 10 * std::sqrt(rtol));
  std::vector<std::vector<int>> groups;
  for (const auto& cluster : defectiveClusters(analysis)) {
    Complex mean = 0;
    for (int k : cluster) mean += analysis.modes[k].multiplier;
    mean /= double(cluster.size());
    bool merged = false;
    for (auto& group : groups)
      if (std::abs(analysis.modes[group.front()].multiplier - mean) <= near * (1 + std::abs(mean))) {
        group.insert(group.end(), cluster.begin(), cluster.end());
        merged = true;
        break;
      }
    if (!merged) groups.push_back(cluster);
  }
  for (auto& group : groups) {
    const Complex anchor = analysis.modes[group.front()].multiplier;
    for (size_t k = 0; k < analysis.modes.size(); ++k)
      if (std::abs(analysis.modes[k].multiplier - anchor) <= near * (1 + std::abs(anchor)) &&
          std::find(group.begin(), group.end(), static_cast<int>(k)) == group.end())
        group.push_back(static_cast<int>(k));
    std::sort(group.begin(), group.end());
  }
  return groups;
}

void orderDefectiveRates(std::vector<Complex>& rates) {
  double largest = 0;
  for (const Complex& rate : rates) largest = std::max(largest, std::abs(rate));
  const double tie = kDefectiveRateTie * largest;
  // One key after another, each sorting only within the runs the previous keys left tied (a
  // comparison with a tolerance is not transitive, so the runs are formed from sorted values).
  using Key = double (*)(const Complex&);
  const Key keys[] = {[](const Complex& z) { return std::abs(z); }, [](const Complex& z) { return z.imag(); },
                      [](const Complex& z) { return z.real(); }};
  std::vector<std::pair<size_t, size_t>> runs{{0, rates.size()}};
  for (const Key key : keys) {
    std::vector<std::pair<size_t, size_t>> tied;
    for (const auto& [first, last] : runs) {
      std::stable_sort(rates.begin() + first, rates.begin() + last,
                       [key](const Complex& a, const Complex& b) { return key(a) > key(b); });
      for (size_t start = first; start < last;) {
        size_t end = start + 1;
        while (end < last && key(rates[start]) - key(rates[end]) <= tie) ++end;
        if (end - start > 1) tied.emplace_back(start, end);
        start = end;
      }
    }
    runs = std::move(tied);
  }
}

long resolveDefectiveRoots(const PeriodicSystem& system, const FloquetAnalysis& analysis,
                           const ParameterSelection& parameters, const DefectiveBlockFunction& block,
                           ExponentSensitivity& sensitivity) {
  long evaluations = 0;
  const auto defective = defectiveClusters(analysis);
  const auto clusters = defectiveMultiplierGroups(analysis);
  for (size_t c = 0; c < clusters.size(); ++c) {
    const std::vector<int>& cluster = clusters[c];
    const int m = static_cast<int>(cluster.size());
    const DefectiveJordanBasis basis = defectiveJordanBasis(analysis, cluster);
    std::vector<std::string> linear, branch, second_order, other;
    if (basis.usable) {  // else every derivative of the group stays null
      const int r = basis.rank();
      for (int i = 0; i < parameters.size(); ++i) {
        const std::string& name = parameters.names[i];
        const DefectiveBlock value = block(basis, i);
        evaluations += value.evaluations;
        const ComplexMatrix& G = value.G;
        if (!value.unavailable.empty()) {
          other.push_back(name + " (" + value.unavailable + ")");
          continue;
        }
        if (!G.allFinite()) {
          other.push_back(name + " (its block is not finite)");
          continue;
        }
        auto unresolved = [&](double error) {
          std::ostringstream text;
          text << name << " (the trapezoid rule on the N and N/2 azimuths differs by " << std::setprecision(3) << error
               << " in its block)";
          other.push_back(text.str());
        };
        if (!(value.coupling_error <= kDefectiveQuadratureTolerance)) {
          unresolved(value.coupling_error);
          continue;
        }
        // Relative to the block's natural size (its factors' norms): a block that vanishes by
        // structure (the hover rotor's for γ at ν_β = 1) holds round-off only.
        const double size = std::max(value.scale, G.cwiseAbs().maxCoeff());
        // Eq. D-4: the tops' left vectors on the starts, the √ε term's coefficient.
        const double coupling = G.bottomLeftCorner(m - r, r).cwiseAbs().maxCoeff();
        const double starts_column = G.leftCols(r).cwiseAbs().maxCoeff();
        if (coupling > kVanishing * size) {
          branch.push_back(name);
          continue;
        }
        double residual = NAN;
        try {  // a trimmed model re-trims at p ± h, which may fail: then there is no check, and no number
          residual = chainStartResidual(system, analysis, basis, parameters, i);
        } catch (const std::exception& failure) {
          other.push_back(name + " (the model at p ± h for the check of Eq. D-6: " + failure.what() + ")");
          continue;
        }
        evaluations += 3L * (system.isTimeInvariant() ? 1 : static_cast<long>(analysis.azimuths.size()));
        if (!(residual <= kDefectivePersistenceTolerance) || starts_column > kVanishing * size) {
          second_order.push_back(name);
          continue;
        }
        if (!(value.rest_error <= kDefectiveQuadratureTolerance)) {
          unresolved(value.rest_error);
          continue;
        }
        // Eq. D-7: r roots stay at λ₀, the others leave at the eigenvalues of the T×T block.
        const Eigen::ComplexEigenSolver<ComplexMatrix> tops(G.bottomRightCorner(m - r, m - r), false);
        if (tops.info() != Eigen::Success) {
          other.push_back(name + " (the eigenvalues of its block did not converge)");
          continue;
        }
        std::vector<Complex> values(tops.eigenvalues().data(), tops.eigenvalues().data() + (m - r));
        values.resize(m, Complex(0, 0));  // the starts' roots stay
        orderDefectiveRates(values);
        for (int a = 0; a < m; ++a) sensitivity.d_exponent(cluster[a], i) = values[a];
        linear.push_back(name);
      }
    }
    // markDefectiveRoots wrote one note per defective cluster of this group: they become one.
    std::vector<std::string> prefixes;
    for (const auto& part : defective)
      if (std::find(cluster.begin(), cluster.end(), part.front()) != cluster.end())
        prefixes.push_back("modes" + listModes(part) + " are a defective repeated root");
    auto& notes = sensitivity.notes;
    auto position = std::find_if(notes.begin(), notes.end(), [&](const std::string& note) {
      return std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) { return note.rfind(p, 0) == 0; });
    });
    const size_t at = static_cast<size_t>(position - notes.begin());
    notes.erase(std::remove_if(notes.begin(), notes.end(), [&](const std::string& note) {
      return std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) { return note.rfind(p, 0) == 0; });
    }), notes.end());
    auto place = [&](const std::string& note) { notes.insert(notes.begin() + std::min(at, notes.size()), note); };
    auto join = [](const std::vector<std::string>& names) {
      std::string text;
      for (const auto& name : names) text += (text.empty() ? "" : ", ") + name;
      return text;
    };
    // Distinct roots taken for one defective root (D-11): the Jordan analysis's verdicts (a chain
    // longer than two, starts that do not persist) describe a structure they do not have. Their
    // own derivatives exist (Eq. 24), but at a sensitivity this method cannot vouch for.
    const CloseDistinctRoots close = closeDistinctRoots(analysis, cluster);
    if (close.distinct && linear.size() < static_cast<size_t>(parameters.size())) {
      std::vector<std::string> unwritten;
      for (int i = 0; i < parameters.size(); ++i)
        if (std::find(linear.begin(), linear.end(), parameters.names[i]) == linear.end())
          unwritten.push_back(parameters.names[i]);
      std::ostringstream note;
      note << std::setprecision(2) << "modes" << listModes(cluster)
           << " are distinct roots closer than the analysis resolves (docs/models.md D-11): their eigenvectors "
              "nearly coincide (condition numbers up to "
           << close.condition << ") and their exponents lie within " << close.spread << " of one another";
      if (std::isfinite(close.closest)) note << " (the closest two " << close.closest << " apart)";
      note << ", yet (Φ(T) − Λ₀)² does not vanish on their invariant subspace (singular value " << close.sigma
           << ", above the " << close.floor << " the integration's error leaves at a defective root): no Jordan block. "
              "Eq. 24 holds for distinct roots, but so close its value moves by κ² = "
           << close.condition * close.condition << " times Φ(T)'s relative error, which the integration bounds only "
              "by its tolerance "
           << close.relative_tolerance << " (up to " << close.sensitivity() << " relative)";
      if (!linear.empty())
        note << "; with " << join(linear) << " the roots move at the linear rates of the Jordan point they are "
                "that near (Eq. D-7): written";
      note << "; with " << join(unwritten) << ": null (finite differences, which difference the roots themselves, "
              "give them)";
      place(note.str());
      continue;
    }
    if (!basis.usable) {
      std::ostringstream note;
      note << "modes" << listModes(cluster) << " are a defective repeated root (their eigenvectors coincide: "
              "critically damped, at the edge of a frequency lock, or a free body without stiffness): at a "
              "square-root branch point dλ/dp does not exist, and no Jordan basis was formed to tell whether "
              "the roots move linearly ("
           << basis.why << "; docs/models.md D-2); written null";
      place(note.str());
      continue;
    }
    const bool all = linear.size() == static_cast<size_t>(parameters.size());
    if (all) {
      auto& undefined = sensitivity.undefined_modes;
      for (int k : cluster) undefined.erase(std::remove(undefined.begin(), undefined.end(), k), undefined.end());
    }
    std::ostringstream note;
    note << "modes" << listModes(cluster) << " are a defective repeated root (their eigenvectors coincide: "
         << m << " roots with " << basis.rank() << " eigenvectors, Jordan chains of length ≤ 2, docs/models.md D-1 to D-9)";
    if (!linear.empty())
      note << "; with " << join(linear) << " its chains' starts stay eigenvectors of the perturbed system, so "
           << basis.rank() << " roots stay and the others move linearly, at the eigenvalues of the tops' block "
              "(Eq. D-7): written";
    if (!branch.empty())
      note << "; with " << join(branch) << " the coupling of the chains' tops to their starts does not vanish "
              "(Eq. D-4): a square-root branch point, where dλ/dp does not exist: null";
    if (!second_order.empty())
      note << "; with " << join(second_order) << " that coupling vanishes but the starts do not stay "
              "eigenvectors (Eq. D-6): the roots may move linearly, at a rate the second-order perturbation "
              "decides, which this method does not compute (finite differences do): null";
    if (!other.empty()) note << "; with " << join(other) << ": null";
    place(note.str());
  }
  return evaluations;
}

AdaptedLeftEigenvectors adaptedLeftEigenvectors(const FloquetAnalysis& analysis) {
  AdaptedLeftEigenvectors out;
  const ComplexMatrix& S = analysis.eigenvectors;
  const int n = static_cast<int>(S.cols());
  out.rows = S.inverse();
  out.condition = analysis.diagnostics.modal_matrix_condition;
  if (defectiveClusters(analysis).empty()) return out;
  // The other modes' left eigenvectors vanish on the cluster's invariant subspace, and S⁻¹ makes
  // them vanish on the span of its computed columns instead, which tilts from that subspace by
  // O(√ε) (the coalescing eigenvectors' error): the multiblade hover rotor at ν_β = 1, γ = 8,
  // I_p = 2, I_q = 6, rtol 1e-12 (cond S = 1.1e17) had its cyclic root −0.5 + 0.134i's dλ/dν_β at
  // 1.865196 (adjoint) and 1.863414 (chain rule) in the real part, for 1 + √3/2. The Jordan basis
  // spans the subspace to O(ε) and is orthonormal (cond S_c = 6.4 there: both to 1e-11).
  ComplexMatrix adapted = S;
  for (const auto& group : defectiveMultiplierGroups(analysis)) {
    const DefectiveJordanBasis basis = defectiveJordanBasis(analysis, group);
    if (!basis.usable) continue;  // its columns stay, and so does their conditioning (the note says)
    const ComplexMatrix B = basis.basis();
    for (size_t c = 0; c < group.size(); ++c) adapted.col(group[c]) = B.col(c);
    out.replaced.insert(out.replaced.end(), group.begin(), group.end());
  }
  if (out.replaced.empty()) return out;
  std::sort(out.replaced.begin(), out.replaced.end());
  const ComplexMatrix inverse = adapted.inverse();
  for (int k = 0; k < n; ++k)
    if (!std::binary_search(out.replaced.begin(), out.replaced.end(), k)) out.rows.row(k) = inverse.row(k);
  const Vector sigma = Eigen::JacobiSVD<ComplexMatrix>(adapted).singularValues();
  out.condition = sigma(n - 1) > 0 ? sigma(0) / sigma(n - 1) : INFINITY;
  return out;
}

FloquetAnalysis withAdaptedLeftEigenvectors(const FloquetAnalysis& analysis, const AdaptedLeftEigenvectors& left) {
  FloquetAnalysis out = analysis;
  if (left.replaced.empty() || analysis.V.empty()) return out;
  const int n = analysis.dimension;
  std::vector<int> kept;
  for (int k = 0; k < n; ++k)
    if (!std::binary_search(left.replaced.begin(), left.replaced.end(), k)) kept.push_back(k);
  const int K = static_cast<int>(kept.size());
  Matrix rows_re(n, K), rows_im(n, K);  // w_kᵀ as columns
  for (int c = 0; c < K; ++c) {
    rows_re.col(c) = left.rows.row(kept[c]).transpose().real();
    rows_im.col(c) = left.rows.row(kept[c]).transpose().imag();
  }
  // Unsegmented (a basis exists only then): Φ(ψ_j) is the analysis's own, and v_k(ψ_j) is
  // Φ(ψ_j)⁻ᵀw_kᵀ over c_k e^{−λ_kψ_j}, the scale of u_k(ψ_j) = Φ(ψ_j)s_k c_k e^{−λ_kψ_j}, that is
  // over yᵀu_k(ψ_j) with y = Φ(ψ_j)⁻ᵀw_kᵀ (w_k s_k = 1).
  for (size_t j = 0; j < analysis.V.size(); ++j) {
    const Eigen::PartialPivLU<Matrix> lu(Matrix(analysis.phi[j].transpose()));
    ComplexMatrix y(n, K);
    y.real() = lu.solve(rows_re);
    y.imag() = lu.solve(rows_im);
    for (int c = 0; c < K; ++c) {
      const int k = kept[c];
      out.V[j].col(k) = y.col(c) / y.col(c).cwiseProduct(analysis.U[j].col(k)).sum();
    }
  }
  return out;
}

void noteLeftEigenvectorAccuracy(const FloquetAnalysis& analysis, const AdaptedLeftEigenvectors& left,
                                 ExponentSensitivity& sensitivity) {
  constexpr double kConditionNoted = 1e8;  // the rows' relative error cond·ε above 1e-8
  if (defectiveClusters(analysis).empty() || !(left.condition > kConditionNoted)) return;
  std::ostringstream note;
  note << std::setprecision(2) << "the eigenvector matrix S has condition number " << left.condition
       << (left.replaced.empty() ? "" : " with the defective clusters' Jordan bases in it")
       << " (a defective cluster's coinciding eigenvectors, without a Jordan basis: docs/models.md D-10): the other "
          "modes' derivatives, formed with its inverse, may be off by up to that times 1e-16 relative; finite "
          "differences do not use it";
  sensitivity.notes.push_back(note.str());
}

}  // namespace rotorsens
