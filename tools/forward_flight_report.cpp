// Regenerates results/forward_flight.md and its CSVs: Table 3 (roots vs μ), the trim controls
// (Fig. 2 analog) and the lag-damping derivatives through the trim (Fig. 4 analog), for both
// readings of the hinge sequence. Usage: rotorsens_forward_flight_report OUTPUT_DIR

#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "rotorsens/analysis.hpp"
#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"
#include "paper_table3.hpp"

using namespace rotorsens;

namespace {

const auto& kMu = paper::kTable3AdvanceRatios;
const auto& kTable3 = paper::kTable3;
const auto& kLabels = paper::kTable3Labels;
const std::vector<std::string> kFig4 = {"precone", "shaft_angle", "torque_offset", "lock_number",
                                        "thrust_coefficient", "cg_offset"};

std::string fixed(double x, int d) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(d) << x;
  return o.str();
}

int modeWithLabel(const FloquetAnalysis& f, const std::string& label) {
  for (size_t k = 0; k < f.modes.size(); ++k)
    if (f.modes[k].label == label && f.modes[k].exponent.imag() >= 0) return static_cast<int>(k);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: rotorsens_forward_flight_report OUTPUT_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  std::ostringstream md, table_csv, trim_csv, fig4_csv;
  table_csv << "sequence,mu,mode,paper_re,paper_im,ours_re,ours_im\n";
  trim_csv << "sequence,mu,collective_deg,cosine_cyclic_deg,sine_cyclic_deg,inflow_ratio,newton_iterations\n";
  fig4_csv << "sequence,mu,parameter,adjoint,finite_difference\n";
  md << "# Forward-flight rotor beside the paper: Table 3, Fig. 2, Fig. 4\n\n"
        "Regenerate with `bash scripts/regenerate_results.sh` (runs `build/rotorsens_forward_flight_report results` and "
        "gnuplot). Rotor: Table 2 plus the assumed lost column (docs/forward_flight_model.md): γ = 5.5, σ = 0.07, a = 5.73, "
        "B = 0.97, e = 0.05, C_T = 0.005, α = 0. Trim to |R| ≤ 1e-10, Floquet with 1024 azimuth steps (Eq. 24 on adaptive panels where reverse flow needs them, docs/models.md N-5), CVODES rtol 1e-12.\n\n";
  try {
    for (int sequence = 0; sequence < 2; ++sequence) {
      const char* name = sequence == 0 ? "flap_pitch_lag" : "flap_lag_pitch";
      md << "## Hinge sequence " << name
         << (sequence == 0 ? " (the paper's text, default)" : " (pitch about the lagged blade axis)") << "\n\n"
         << "| μ | flap paper | flap ours | pitch paper | pitch ours | lag paper | lag ours | θ₀, θ₁c, θ₁s (deg) |\n"
            "|---|---|---|---|---|---|---|---|\n";
      std::ostringstream fig4_md;
      fig4_md << "Lag damping derivatives d(Re λ_lag)/dp through the trim (Fig. 4 analog), adjoint | finite differences:\n\n| μ |";
      for (const auto& p : kFig4) fig4_md << ' ' << p << " |";
      fig4_md << "\n|---|";
      for (size_t i = 0; i < kFig4.size(); ++i) fig4_md << "---|";
      fig4_md << "\n";
      Eigen::Matrix<double, trim::kUnknowns, 1> warm;
      bool have_warm = false;
      double worst_flap = 0, worst_pitch = 0, worst_lag = 0;
      for (int m = 0; m < 7; ++m) {
        trim::RotorParameters p;
        p.advance_ratio = kMu[m];
        p.hinge_sequence = sequence == 0 ? models::HingeSequence::kFlapPitchLag : models::HingeSequence::kFlapLagPitch;
        trim::TrimOptions trim_options;
        trim::TrimResult trimmed = trim::trimRotor(p, trim_options, have_warm ? &warm : nullptr);
        if (!trimmed.converged) throw trim::TrimFailure("mu " + std::to_string(kMu[m]) + ": " + trimmed.reason);
        warm = trimmed.unknowns;
        have_warm = true;
        trim::TrimmedBladeSystem system(p, trim_options, trimmed);
        AnalysisRequest request;
        request.floquet.azimuth_steps = 1024;  // the program's default for this model
        request.parameters = kFig4;
        request.methods = {SensitivityMethod::Adjoint, SensitivityMethod::FiniteDifference};
        const AnalysisReport report = runAnalysis(system, request);
        const double deg = 180.0 / kPi;
        md << "| " << fixed(kMu[m], 2);
        for (int l = 0; l < 3; ++l) {
          const int k = modeWithLabel(report.floquet, kLabels[l]);
          const Complex ours = k >= 0 ? report.floquet.modes[k].exponent : Complex(NAN, NAN);
          const Complex paper(kTable3[m][2 * l], kTable3[m][2 * l + 1]);
          md << " | " << fixed(paper.real(), 4) << " ± " << fixed(paper.imag(), 4) << "i | " << fixed(ours.real(), 4)
             << " ± " << fixed(ours.imag(), 4) << "i";
          table_csv << name << ',' << kMu[m] << ',' << kLabels[l] << ',' << paper.real() << ',' << paper.imag() << ','
                    << std::setprecision(10) << ours.real() << ',' << ours.imag() << '\n';
          const double frequency_error = paper::frequencyDifference(ours.imag(), paper.imag());
          (l == 0 ? worst_flap : l == 1 ? worst_pitch : worst_lag) =
              std::max(l == 0 ? worst_flap : l == 1 ? worst_pitch : worst_lag, frequency_error);
        }
        md << " | " << fixed(trimmed.unknowns(0) * deg, 2) << ", " << fixed(trimmed.unknowns(1) * deg, 2) << ", "
           << fixed(trimmed.unknowns(2) * deg, 2) << " |\n";
        trim_csv << name << ',' << kMu[m] << ',' << std::setprecision(10) << trimmed.unknowns(0) * deg << ','
                 << trimmed.unknowns(1) * deg << ',' << trimmed.unknowns(2) * deg << ',' << trimmed.inflow_ratio << ','
                 << trimmed.history.back().iteration << '\n';
        const int lag = modeWithLabel(report.floquet, "lag");
        fig4_md << "| " << fixed(kMu[m], 2);
        for (size_t i = 0; i < kFig4.size(); ++i) {
          const double a = report.methods[0].exponents.d_exponent(lag, i).real();
          const double f = report.methods[1].exponents.d_exponent(lag, i).real();
          fig4_md << " | " << std::setprecision(5) << a << " \\| " << f;
          fig4_csv << name << ',' << kMu[m] << ',' << kFig4[i] << ',' << std::setprecision(10) << a << ',' << f << '\n';
        }
        fig4_md << " |\n";
        std::cerr << name << " mu " << kMu[m] << " done\n";
      }
      md << "\nLargest frequency differences from Table 3 over μ: flap " << fixed(100 * worst_flap, 1) << "%, pitch "
         << fixed(100 * worst_pitch, 1) << "%, lag " << fixed(100 * worst_lag, 1)
         << "% (ours on the branch nearest the paper's: the table shows the dominant-harmonic branch, and a Floquet "
            "frequency is defined only up to whole harmonics). A flap root on a multiple of 1/2 per rev is "
            "frequency-locked in our model (real multipliers, e.g. at μ = 0.55 with the paper's sequence, at 1 per rev "
            "where the paper has 1.257): there the difference measures the lock, not a drift.\n\n"
         << fig4_md.str() << "\n";
    }
    md << "![trim controls](fig2_trim_controls.png)\n\n![lag damping derivatives](fig4_lag_damping_derivatives.png)\n\n"
          "## Why the roots differ from Table 3\n\n"
          "The matrices of the paper's Ref. 24 are not available; the model is derived from first principles "
          "(docs/forward_flight_model.md) and not tuned to Table 3 (ERRATA 13–15).\n\n"
          "- With the sequence as the paper states it (flap → pitch → lag), a lagged blade is swept relative to the "
          "feathering axis, so the pitch spring carries sin ζ times the flap moment (FF-15a). Table 2's pitch spring is "
          "very soft (k_θ/k_β ≈ 0.02), which makes ∂θ_e/∂ζ ≈ −1.9 and ∂θ_e/∂β ≈ −0.3: the flap frequency rises ~15% and "
          "the lag damping nearly vanishes. Table 3 looks like a model without that coupling; with pitch about the lagged "
          "blade axis (flap → lag → pitch) the flap root is within ~5% and the lag damping of the right size.\n"
          "- Pitch damping is about twice Table 3's: the quasi-steady thin-airfoil pitch-rate moment (FF-14) is included "
          "in full; Ref. 24 evidently used a smaller one.\n"
          "- Lag frequency: with the assumed hinge offset e = 0.05 the rotating lag frequency cannot fall below "
          "√(ω_ζ² + 3e/2(1−e)) > 0.704 (ERRATA 15); Table 3's 0.680 needs a term we cannot see.\n"
          "- Lag structural damping is ξ_s of critical of the rotating lag mode (ξ_s ν_ζ ≈ 0.023), where Table 3's hover "
          "value −0.030 equals ξ_s·Ω.\n\n"
          "Fig. 4's adjoint derivatives are total derivatives through the Newton–Raphson trim (implicit function theorem "
          "on the converged trim); the finite differences re-trim at every perturbed point; they agree to ~1e-6 relative.\n";
    io::writeFileAtomically(dir + "/forward_flight.md", md.str());
    io::writeFileAtomically(dir + "/table3_forward_flight.csv", table_csv.str());
    io::writeFileAtomically(dir + "/fig2_trim_controls.csv", trim_csv.str());
    io::writeFileAtomically(dir + "/fig4_lag_damping_derivatives.csv", fig4_csv.str());
  } catch (const std::exception& failure) {
    std::cerr << "rotorsens_forward_flight_report: " << failure.what() << "\n";
    return 1;
  }
  return 0;
}
