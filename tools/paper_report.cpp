// Regenerates results/: our numbers beside the paper's Tables 1, 4, 5, 6 and the data of Fig. 1.
// Usage: rotorsens_paper_report OUTPUT_DIR   (see scripts/regenerate_results.sh)

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>

#include "rotorsens/chain_rule.hpp"
#include "rotorsens/finite_difference.hpp"
#include "rotorsens/floquet_sensitivity.hpp"
#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/models/flapping_blade.hpp"
#include "rotorsens/models/rotor_body_hover.hpp"

using namespace rotorsens;

namespace {

std::string fixed(double x, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << x;
  return out.str();
}

std::string sci(double x) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(1) << x;
  return out.str();
}

FloquetOptions tight() {
  FloquetOptions options;
  options.integrator.relative_tolerance = 1e-13;
  options.integrator.absolute_tolerance = 1e-15;
  return options;
}

// ---- Table 1 ----
const double kPaperConstant[4][2] = {{-0.3125, 1.0547}, {-0.3057, 2.0549}, {-0.1674, 0.2207}, {-0.1519, 0.2942}};
const double kPaperPeriodic[4][2] = {{-0.3125, 1.0547}, {-0.3058, 2.0548}, {-0.1668, 0.2172}, {-0.1524, 0.2935}};

void table1(std::ostringstream& md, std::ostringstream& csv) {
  AutoDiffSystem<models::RotorBodyHoverMultiblade> constant;
  AutoDiffSystem<models::RotorBodyHover> periodic;
  Matrix A(10, 10);
  constant.systemMatrix(0.0, A);
  const ComplexVector lambda = Eigen::EigenSolver<Matrix>(A).eigenvalues();
  const FloquetAnalysis floquet = analyzeFloquet(periodic, tight());
  md << "## Table 1: coupled rotor-body in hover (γ = 5, ν_β = 1.1, I_p = 3, I_q = 4)\n\n"
        "| paper constant | ours constant (multiblade eig) | paper periodic | ours periodic (Floquet, mod i) | |ours periodic − ours constant| |\n"
        "|---|---|---|---|---|\n";
  csv << "root,paper_constant_re,paper_constant_im,ours_constant_re,ours_constant_im,paper_periodic_re,paper_periodic_im,ours_periodic_re,ours_periodic_im_mod_i\n";
  for (int r = 0; r < 4; ++r) {
    const Complex paper(kPaperConstant[r][0], kPaperConstant[r][1]);
    int best = 0;
    for (Eigen::Index k = 1; k < lambda.size(); ++k)
      if (std::abs(lambda(k) - paper) < std::abs(lambda(best) - paper)) best = k;
    int mode = 0;
    double distance = INFINITY;
    for (size_t k = 0; k < floquet.modes.size(); ++k) {
      const double d = distanceModuloHarmonics(floquet.modes[k].exponent, lambda(best), kTwoPi);
      if (d < distance) distance = d, mode = static_cast<int>(k);
    }
    int harmonic = 0;
    distanceModuloHarmonics(floquet.modes[mode].exponent, lambda(best), kTwoPi, &harmonic);
    const Complex shifted = floquet.modes[mode].exponent - Complex(0, harmonic);
    md << "| " << fixed(paper.real(), 4) << " ± " << fixed(paper.imag(), 4) << "i | " << fixed(lambda(best).real(), 6)
       << " ± " << fixed(lambda(best).imag(), 6) << "i | " << fixed(kPaperPeriodic[r][0], 4) << " ± "
       << fixed(kPaperPeriodic[r][1], 4) << "i | " << fixed(shifted.real(), 6) << " ± " << fixed(std::abs(shifted.imag()), 6)
       << "i | " << sci(distance) << " |\n";
    csv << r << ',' << paper.real() << ',' << paper.imag() << ',' << std::setprecision(12) << lambda(best).real() << ','
        << lambda(best).imag() << ',' << kPaperPeriodic[r][0] << ',' << kPaperPeriodic[r][1] << ',' << shifted.real() << ','
        << std::abs(shifted.imag()) << '\n';
  }
  md << "| (omitted) | 0 (double, rigid body) | (omitted) | 0 (multipliers 1, 1) | |\n\n"
        "Our constant column reproduces every printed digit; our Floquet exponents of the periodic system equal "
        "the constant-system eigenvalues modulo i to ~1e-13. The paper's periodic column differs from its own constant "
        "column by up to 3.5e-3: its own numerical error (ERRATA 4). The model uses ERRATA 1–3 (derived C(ψ), "
        "a = −ω_β²/I_p, −C_m in M) and cos ψ_m in the α_y row of K (the printed bS_m contradicts the printed K*(5,2) = 3b/2).\n\n";
}

// ---- Fig. 1: dλ/dγ by each method ----
void figure1(const std::string& dir, std::ostringstream& md) {
  AutoDiffSystem<models::RotorBodyHover> periodic;
  AutoDiffSystem<models::RotorBodyHoverMultiblade> constant;
  const FloquetOptions options = tight();
  const FloquetAnalysis floquet = analyzeFloquet(periodic, options);
  const auto gamma = selectParameters(periodic, {"lock_number"});
  const auto adjoint = adjointExponentSensitivity(periodic, floquet, gamma);
  const auto chain = chainRuleExponentSensitivity(periodic, floquet, gamma, options.integrator);
  FiniteDifferenceOptions fd_options;
  fd_options.scheme = FiniteDifferenceOptions::Scheme::Richardson;
  const auto fd = finiteDifferenceExponentSensitivity(periodic, floquet, gamma, options, fd_options);
  const FloquetAnalysis constant_floquet = analyzeFloquet(constant, options);
  const auto constant_d = adjointExponentSensitivity(constant, constant_floquet, gamma);
  const auto match = matchModes(floquet, constant_floquet);

  std::ostringstream csv;
  csv << "mode,label,exponent_re,exponent_im,adjoint_re,adjoint_im,chain_rule_re,chain_rule_im,finite_difference_re,"
         "finite_difference_im,constant_system_re,constant_system_im\n";
  md << "## Fig. 1: dλ/dγ of the rotor-body system by four methods\n\n"
        "![Fig. 1 analog](fig1_dlambda_dgamma.png)\n\n"
        "| mode | λ (periodic, dominant branch) | adjoint (Eq. 24) | chain_rule | finite_difference | constant system | max difference |\n"
        "|---|---|---|---|---|---|---|\n";
  for (size_t k = 0; k < floquet.modes.size(); ++k) {
    const Complex a = adjoint.d_exponent(k, 0), c = chain.d_exponent(k, 0), f = fd.d_exponent(k, 0),
                  s = constant_d.d_exponent(match[k], 0);
    const double worst = std::max({std::abs(a - c), std::abs(a - f), std::abs(a - s)});
    auto z = [](Complex v) { return fixed(v.real(), 6) + (v.imag() < 0 ? " − " : " + ") + fixed(std::abs(v.imag()), 6) + "i"; };
    md << "| " << k << " " << floquet.modes[k].label << " | " << z(floquet.modes[k].exponent) << " | " << z(a) << " | " << z(c)
       << " | " << z(f) << " | " << z(s) << " | " << sci(worst) << " |\n";
    csv << k << ',' << floquet.modes[k].label << std::setprecision(12) << ',' << floquet.modes[k].exponent.real() << ','
        << floquet.modes[k].exponent.imag() << ',' << a.real() << ',' << a.imag() << ',' << c.real() << ',' << c.imag() << ','
        << f.real() << ',' << f.imag() << ',' << s.real() << ',' << s.imag() << '\n';
  }
  md << "\nFinite differences: Richardson-extrapolated central differences, h = ∛(1e-13)·max(|γ|, 1), tolerances 1e-13/1e-15. "
        "The constant-system column is Eq. 24 on the multiblade (constant) system, i.e. the classic left/right eigenvector "
        "formula. The paper printed no numbers for Fig. 1; ERRATA 5 reports agreement to ~1e-14.\n\n";
  io::writeFileAtomically(dir + "/fig1_dlambda_dgamma.csv", csv.str());
}

// ---- Tables 4-6 ----
const double kT4[2][2][5] = {{{0.31246, 0.28770, 0.37784, 0.15251, 0.36839}, {0.49625, 0.26737, 0.26203, 0.38446, 0.19917}},
                             {{0.54536, 0.50215, 0.65947, 0.26618, 0.64299}, {0.86615, 0.46667, 0.45734, 0.67102, 0.34762}}};
// Table 5 "present", [branch][parameter γ, k_β, μ][row U11, U21][ψ]; ERRATA 11 typo fixes applied.
const double kT5[2][3][2][5] = {
    {{{0.38410, 0.34667, 0.16259, 0.36068, 0.23840}, {0.26413, 0.45828, 0.31510, 0.14443, 0.46860}},
     {{12.8030, 12.0830, 5.32710, 12.4460, 7.60880}, {9.39850, 15.4260, 11.0920, 5.25630, 16.1360}},
     {{2.74580, 2.27490, 1.09720, 2.49480, 1.81930}, {1.74170, 3.28840, 2.21320, 1.02620, 3.19620}}},
    {{{0.62528, 0.36931, 0.49207, 0.46511, 0.35946}, {0.51050, 0.64083, 0.36826, 0.41762, 0.60144}},
     {{21.8990, 13.4700, 18.8120, 15.3610, 15.2200}, {20.3430, 22.2910, 12.6240, 17.7050, 20.1370}},
     {{4.58300, 2.59890, 3.99080, 3.10190, 3.18610}, {4.24090, 4.60600, 2.61990, 3.55210, 4.05280}}}};
const double kT6Fd[2][5] = {{0.62351, 0.41766, 0.50142, 0.47716, 0.39875}, {0.59080, 0.59740, 0.39344, 0.46911, 0.58951}};

void tables456(const std::string& dir, std::ostringstream& md) {
  AutoDiffSystem<models::FlappingBlade> blade;
  const char* psi_text[5] = {"0.00000", "1.25660", "2.51330", "3.76990", "5.02650"};
  std::ostringstream csv4, csv5, csv6;
  csv4 << "branch,psi,row,paper_abs_U,ours_abs_U,ours_over_paper\n";
  csv5 << "branch,parameter,psi,row,paper_present,ours_paper_variant,ours_exact,ours_finite_difference\n";
  csv6 << "psi,row,paper_present,paper_finite_difference,ours_exact,ours_finite_difference\n";
  md << "## Table 4: |U(ψ)| of the isolated flapping blade (γ = 6, k_β = 0.21, μ = 0.3)\n\n"
        "Rows (β, β̇) (ERRATA 7); U normalized by Eq. 28 with the plain transpose; 100 azimuth steps.\n\n"
        "| branch | ψ | paper \\|U11\\| | ours | ratio | paper \\|U21\\| | ours | ratio |\n|---|---|---|---|---|---|---|---|\n";
  const char* parameter[3] = {"lock_number", "k_beta", "advance_ratio"};
  const char* symbol[3] = {"γ", "k_β", "μ"};
  FloquetOptions options = tight();
  options.azimuth_steps = 100;
  options.normalization = NormalizationRule::Equation28;
  FiniteDifferenceOptions fd_options;
  fd_options.scheme = FiniteDifferenceOptions::Scheme::Richardson;
  std::ostringstream md5;
  md5 << "## Table 5: |dU/dp| (column 1) by the paper's variant, ours exact, and finite differences\n\n"
         "| branch | p | ψ | row | paper \"present\" | ours, dη_kk constant (paper's variant) | ours exact | finite differences |\n"
         "|---|---|---|---|---|---|---|---|\n";
  std::ostringstream md6;
  double variant_low = 1e300, variant_high = 0;  // the paper's variant against finite differences, |v − f|/f
  for (int b = 0; b < 2; ++b) {
    options.branch = b == 0 ? BranchRule::Principal : BranchRule::Dominant;
    const FloquetAnalysis floquet = analyzeFloquet(blade, options);
    const auto all = selectParameters(blade, {parameter[0], parameter[1], parameter[2]});
    const auto exact = adjointEigenvectorSensitivity(blade, floquet, all);
    const auto variant = adjointEigenvectorSensitivity(blade, floquet, all, EigenvectorDiagonal::PaperConstant);
    EigenvectorSensitivity fd;
    finiteDifferenceExponentSensitivity(blade, floquet, all, options, fd_options, &fd);
    const char* name = b == 0 ? "λ1 (principal)" : "λ2 (dominant)";
    for (int m = 0; m < 5; ++m) {
      const double u11 = std::abs(floquet.U[20 * m](0, 0)), u21 = std::abs(floquet.U[20 * m](1, 0));
      md << "| " << name << " | " << psi_text[m] << " | " << fixed(kT4[b][0][m], 5) << " | " << fixed(u11, 5) << " | "
         << fixed(u11 / kT4[b][0][m], 5) << " | " << fixed(kT4[b][1][m], 5) << " | " << fixed(u21, 5) << " | "
         << fixed(u21 / kT4[b][1][m], 5) << " |\n";
      for (int r = 0; r < 2; ++r)
        csv4 << b + 1 << ',' << psi_text[m] << ',' << r + 1 << ',' << kT4[b][r][m] << ',' << std::setprecision(10)
             << std::abs(floquet.U[20 * m](r, 0)) << ',' << std::abs(floquet.U[20 * m](r, 0)) / kT4[b][r][m] << '\n';
    }
    for (int i = 0; i < 3; ++i)
      for (int m = 0; m < 5; ++m)
        for (int r = 0; r < 2; ++r) {
          const double v = std::abs(variant.dU[i][20 * m](r, 0)), e = std::abs(exact.dU[i][20 * m](r, 0)),
                       f = std::abs(fd.dU[i][20 * m](r, 0));
          variant_low = std::min(variant_low, std::abs(v - f) / f);
          variant_high = std::max(variant_high, std::abs(v - f) / f);
          md5 << "| " << name << " | " << symbol[i] << " | " << psi_text[m] << " | U" << r + 1 << "1 | " << fixed(kT5[b][i][r][m], 5)
              << " | " << fixed(v, 5) << " | " << fixed(e, 5) << " | " << fixed(f, 5) << " |\n";
          csv5 << b + 1 << ',' << parameter[i] << ',' << psi_text[m] << ',' << r + 1 << ',' << kT5[b][i][r][m] << ','
               << std::setprecision(10) << v << ',' << e << ',' << f << '\n';
        }
    if (b == 1) {
      md6 << "## Table 6: |dU/dγ| of λ2 — the paper's two columns beside ours\n\n"
             "| ψ | row | paper present | paper finite difference | ours exact | ours finite difference |\n|---|---|---|---|---|---|\n";
      for (int m = 0; m < 5; ++m)
        for (int r = 0; r < 2; ++r) {
          const double e = std::abs(exact.dU[0][20 * m](r, 0)), f = std::abs(fd.dU[0][20 * m](r, 0));
          md6 << "| " << psi_text[m] << " | U" << r + 1 << "1 | " << fixed(kT5[1][0][r][m], 5) << " | " << fixed(kT6Fd[r][m], 5)
              << " | " << fixed(e, 5) << " | " << fixed(f, 5) << " |\n";
          csv6 << psi_text[m] << ',' << r + 1 << ',' << kT5[1][0][r][m] << ',' << kT6Fd[r][m] << ',' << std::setprecision(10) << e
               << ',' << f << '\n';
        }
    }
  }
  md << "\nThe shape |U(ψ)|/|U(0)| matches to 5 digits on both branches; the absolute scale does not: ours/paper is a "
        "constant 0.9841 for λ1 and 0.9381 for λ2 (ERRATA 8: the paper used some unstated variant of Eq. 28; we use Eq. 28 "
        "as printed, with the plain transpose). λ1 and λ2 eigenvectors are proportional in modulus, as the paper says.\n\n";
  md5 << "\nOurs exact (dη_kk(ψ) = c + ∫(v_kᵀA′u_k − λ′_k), ERRATA 10) equals finite differences of the normalized U to "
         "~1e-8. The paper's \"present\" column held dη_kk constant; our implementation of that variant "
         "(`eigenvector_diagonal: paper_constant`) misses finite differences by "
      << fixed(100 * variant_low, 1) << "–" << fixed(100 * variant_high, 0)
      << "% (ERRATA 10 reports 2–12% for the paper's own numbers). Neither of ours "
         "reproduces the paper's absolute numbers, because of the normalization scale of Table 4 (ERRATA 8), which enters "
         "dU/dp non-uniformly. Two entries of the printed k_β/μ block are typos (ERRATA 11: at μ, ψ = 3.7699, 2.49840 → "
         "2.49480 and 1.06620 → 1.02620) and are used corrected here; the printed k_β block fits d/dν_β (a factor "
         "2ν_β = 2.2 from d/dk_β) in the paper's scale.\n\n";
  md6 << "\nThe paper's own finite-difference column differs from its \"present\" column by up to 14% (ERRATA 10); our exact "
         "derivative and our finite differences agree with each other to ~1e-8. The absolute level differs from the paper's "
         "finite differences through the normalization scale of Table 4.\n\n";
  md << md5.str() << md6.str();
  io::writeFileAtomically(dir + "/table4_eigenvectors.csv", csv4.str());
  io::writeFileAtomically(dir + "/table5_eigenvector_derivatives.csv", csv5.str());
  io::writeFileAtomically(dir + "/table6_eigenvector_derivatives.csv", csv6.str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: rotorsens_paper_report OUTPUT_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  try {
    std::ostringstream md, csv1;
    md << "# rotorsens beside the paper: Tables 1, 4, 5, 6 and Fig. 1\n\n"
          "Regenerate with `bash scripts/regenerate_results.sh` (runs `build/rotorsens_paper_report results` "
          "and gnuplot). All numbers: Ω = 1, T = 2π, CVODES Adams, relative tolerance 1e-13, absolute 1e-15.\n\n";
    table1(md, csv1);
    figure1(dir, md);
    tables456(dir, md);
    io::writeFileAtomically(dir + "/table1_rotor_body.csv", csv1.str());
    io::writeFileAtomically(dir + "/paper_comparison.md", md.str());
  } catch (const std::exception& failure) {
    std::cerr << "rotorsens_paper_report: " << failure.what() << "\n";
    return 1;
  }
  return 0;
}
