// Regenerates results/sweeps.md from the two studies kept in results/: the Table 3 sweep over
// advance ratio (tracked roots beside the paper's, and beside the separate single analyses of
// results/table3_forward_flight.csv) and the precone × torque-offset map of the default
// lag-damping problem with the two-variable optimizer's optimum.
// Usage: rotorsens_sweep_report RESULTS_DIR

#include <algorithm>
#include <cmath>
#include <map>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "paper_table3.hpp"
#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/io/json_reader.hpp"

using rotorsens::io::Json;

namespace {

std::string fixed(double x, int d) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(d) << x;
  return o.str();
}

std::string root(double re, double im) { return fixed(re, 4) + " ± " + fixed(std::abs(im), 4) + "i"; }

// The track with `label` that starts in the upper half-plane.
int upperTrack(const Json& summary, const std::string& label) {
  for (const auto& t : summary["tracks"]) {
    if (t["label"] != label) continue;
    for (const auto& z : t["exponent"])
      if (!z.is_null()) {
        if (z[1].get<double>() > 0) return t["track"].get<int>();
        break;
      }
  }
  return -1;
}

// Every track with the label (a conjugate pair has two).
std::vector<int> tracksWithLabel(const Json& summary, const std::string& label) {
  std::vector<int> found;
  for (const auto& t : summary["tracks"])
    if (t["label"] == label) found.push_back(t["track"].get<int>());
  return found;
}

int pointAt(const Json& summary, double value) {
  const Json& values = summary["point_values"];
  for (size_t i = 0; i < values.size(); ++i)
    if (std::abs(values[i][0].get<double>() - value) < 1e-9) return static_cast<int>(i);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: rotorsens_sweep_report RESULTS_DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  const Json mu_sweep = rotorsens::io::readJsonFile(dir + "/sweep_advance_ratio/sweep.json");
  const Json map = rotorsens::io::readJsonFile(dir + "/sweep_precone_torque_offset/sweep.json");
  const Json optimum = rotorsens::io::readJsonFile(dir + "/optimize_precone_torque_offset/result.json");

  // The separate single analyses (warm-started trims, rotorsens_forward_flight_report).
  std::map<std::pair<std::string, std::string>, std::pair<double, double>> single;
  {
    std::ifstream csv(dir + "/table3_forward_flight.csv");
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::stringstream row(line);
      std::string sequence, mu, mode, pre, pim, re, im;
      std::getline(row, sequence, ','), std::getline(row, mu, ','), std::getline(row, mode, ',');
      std::getline(row, pre, ','), std::getline(row, pim, ','), std::getline(row, re, ','), std::getline(row, im, ',');
      if (sequence == "flap_pitch_lag") single[{fixed(std::stod(mu), 2), mode}] = {std::stod(re), std::stod(im)};
    }
  }

  const int mu_sweep_steps =
      rotorsens::io::readJsonFile(dir + "/sweep_advance_ratio/spec.json").at("floquet").at("azimuth_steps").get<int>();
  std::ostringstream md;
  md << "# Design-space studies: the Table 3 sweep and a precone × torque-offset map\n\n"
     << "Regenerate with `bash scripts/regenerate_results.sh`, which runs\n\n```sh\n"
     << "./build/rotorsens sweep problems/sweep_advance_ratio.json -o results/sweep_advance_ratio\n"
     << "./build/rotorsens optimize problems/optimize_precone_torque_offset.json -o results/optimize_precone_torque_offset\n"
     << "./build/rotorsens sweep problems/sweep_precone_torque_offset.json -o results/sweep_precone_torque_offset\n"
     << "./build/rotorsens plot results/sweep_precone_torque_offset --optimum results/optimize_precone_torque_offset/result.json\n"
     << "./build/rotorsens_sweep_report results\n```\n\n"
     << "Each study directory holds `spec.json`, `points.jsonl` / `points.csv` (every point as analysed there), "
     << "`tracks.csv` (the modes tracked across the study, exponents on the continuous branch), `sweep.json` "
     << "(the summary `rotorsens plot` reads) and `plots/`.\n\n";

  md << "## Table 3 sweep: advance ratio 0 to 0.55 (paper's flap-pitch-lag sequence)\n\n"
     << "Twelve points, μ = 0, 0.05, …, 0.55, each trimmed cold and analysed with " << mu_sweep_steps
     << " azimuth steps; roots tracked "
     << "along μ by first-order prediction from the adjoint dλ/dμ and eigenvector overlap. Ours are the tracked roots; "
     << "the \"single\" column is the separate warm-started analysis of `results/forward_flight.md` (a second code path: "
     << "the largest difference is given below the table).\n\n"
     << "| μ | flap paper | flap ours | pitch paper | pitch ours | lag paper | lag ours |\n|---|---|---|---|---|---|---|\n";
  double worst_single = 0;
  for (int r = 0; r < rotorsens::paper::kTable3Rows; ++r) {
    const double mu = rotorsens::paper::kTable3AdvanceRatios[r];
    const int i = pointAt(mu_sweep, mu);
    md << "| " << fixed(mu, 2);
    for (int l = 0; l < 3; ++l) {
      const std::string label = rotorsens::paper::kTable3Labels[l];
      md << " | " << root(rotorsens::paper::kTable3[r][2 * l], rotorsens::paper::kTable3[r][2 * l + 1]) << " | ";
      const int t = upperTrack(mu_sweep, label);
      if (i < 0 || t < 0 || mu_sweep["tracks"][t]["exponent"][i].is_null()) {
        md << "—";
        continue;
      }
      const Json& z = mu_sweep["tracks"][t]["exponent"][i];
      const double re = z[0].get<double>(), im = z[1].get<double>();
      const bool locked = mu_sweep["tracks"][t]["locked"][i].get<bool>();
      // A frequency-locked pair has two real-part roots on the same frequency; after the pair's
      // roots collide no continuity tells which track carries which, so both are shown and the
      // single analysis is compared with the nearer.
      std::vector<std::pair<double, double>> roots;
      for (int other : tracksWithLabel(mu_sweep, label)) {
        const Json& w = mu_sweep["tracks"][other]["exponent"][i];
        if (!w.is_null()) roots.push_back({w[0].get<double>(), w[1].get<double>()});
      }
      md << root(re, im);
      if (locked)
        for (const auto& [other_re, other_im] : roots)
          if (other_re != re) md << " and " << fixed(other_re, 4);
      md << (locked ? " (locked)" : "");
      const auto s = single.find({fixed(mu, 2), label});
      if (s != single.end()) {
        // The single analysis reports the dominant branch; compare modulo whole harmonics.
        double nearest = INFINITY;
        for (const auto& [track_re, track_im] : locked ? roots : std::vector<std::pair<double, double>>{{re, im}}) {
          const double dim = s->second.second - track_im;
          nearest = std::min(nearest, std::max(std::abs(s->second.first - track_re), std::abs(dim - std::round(dim))));
        }
        worst_single = std::max(worst_single, nearest);
      }
    }
    md << " |\n";
  }
  md << "\nLargest difference from the single analyses (Re, and Im modulo 1 per rev): " << std::scientific
     << std::setprecision(1) << worst_single << std::fixed
     << ". The tracked flap root at μ = 0.55 sits on 1 per rev, as does the single analysis's dominant-harmonic "
        "branch (the branch is an integer choice; the tracking keeps it continuous along μ). At a "
        "frequency lock both real parts of the pair are shown: its two roots have collided on the frequency, and "
        "which track carries which root after the collision is not defined by continuity.\n\n";
  md << "Frequency-locked regions found:";
  if (mu_sweep["locked_regions"].empty()) md << " none.";
  for (const auto& region : mu_sweep["locked_regions"])
    md << " track " << region["track"] << " (" << region["label"].get<std::string>() << ") at μ ∈ ["
       << fixed(region["lower"][0].get<double>(), 2) << ", " << fixed(region["upper"][0].get<double>(), 2) << "];";
  md << "\nThe differences from the paper's roots are the model-fidelity gap discussed in `forward_flight.md` "
        "(flap frequency high, lag damping low with this hinge sequence); the sweep reproduces our own single analyses.\n\n"
     << "![roots vs advance ratio](sweep_advance_ratio/plots/modes_vs_advance_ratio.png)\n\n"
     << "![root locus over advance ratio](sweep_advance_ratio/plots/root_locus.png)\n\n";

  // The map: best grid point of the lag decay rate beside the constrained two-variable optimum.
  const int lag = upperTrack(map, "lag");
  double best = -INFINITY, map_low = INFINITY;
  int best_point = -1;
  for (size_t i = 0; lag >= 0 && i < map["point_values"].size(); ++i) {
    const Json& z = map["tracks"][lag]["exponent"][i];
    if (z.is_null()) continue;
    map_low = std::min(map_low, -z[0].get<double>());
    if (-z[0].get<double>() > best) best = -z[0].get<double>(), best_point = static_cast<int>(i);
  }
  md << "## Precone × torque-offset map of the default lag-damping problem\n\n"
     << "The default optimization's rotor (μ = 0.3, C_T = 0.005, flap-lag-pitch sequence, cg offset and Lock number at "
        "their initial values) on a 9 × 9 grid over the optimizer's bounds: " << map["points"].get<int>()
     << " trimmed points, " << map["failed"].size() << " failed, " << map["locked_regions"].size()
     << " frequency-locked region(s).\n\n";
  if (best_point >= 0) {
    const Json& v = map["point_values"][best_point];
    md << "| | precone (rad) | torque offset (/R) | lag decay rate (per rev) |\n|---|---|---|---|\n"
       << "| best grid point (unconstrained) | " << fixed(v[0].get<double>(), 4) << " | " << fixed(v[1].get<double>(), 4)
       << " | " << fixed(best, 6) << " |\n";
  }
  if (optimum.contains("optimum")) {
    const double p = optimum["optimum"]["design"]["precone"].get<double>();
    const double q = optimum["optimum"]["design"]["torque_offset"].get<double>();
    md << "| optimizer (`optimize_precone_torque_offset.json`, constrained) | " << fixed(p, 4) << " | " << fixed(q, 4)
       << " | " << fixed(optimum["optimum"]["objective"].get<double>(), 6) << " |\n\n";
    const Json& axes = map["axes"];
    const double step0 = (axes[0]["upper"].get<double>() - axes[0]["lower"].get<double>()) / 8;
    const double step1 = (axes[1]["upper"].get<double>() - axes[1]["lower"].get<double>()) / 8;
    const bool same = best_point >= 0 && std::abs(map["point_values"][best_point][0].get<double>() - p) <= step0 / 2 &&
                      std::abs(map["point_values"][best_point][1].get<double>() - q) <= step1 / 2;
    md << "The optimizer (" << optimum["optimizer"]["algorithm"].get<std::string>() << ", "
       << optimum["optimizer"]["evaluations"].get<int>() << " evaluations) "
       << (same ? "ends within half a grid step of the map's best point."
                : "does NOT end at the map's best point: its constraints (decay margin, frequency placement, collective "
                  "limit) or a local optimum keep it elsewhere.")
       << " Over this box the lag decay rate changes by only " << fixed(100 * (best - map_low) / best, 1)
       << "% from its smallest to its largest value.\n\n";
  }
  md << "![lag decay rate map](sweep_precone_torque_offset/plots/contour_lag_decay_rate.png)\n";
  rotorsens::io::writeFileAtomically(dir + "/sweeps.md", md.str());
  std::cout << "wrote " << dir << "/sweeps.md\n";
  return 0;
}
