#include "rotorsens/io/sweep_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <stdexcept>

#include "rotorsens/io/atomic_file.hpp"

namespace rotorsens::io {
namespace {

namespace fs = std::filesystem;

struct TrackSeries {
  int track;
  std::string label;
  std::vector<int> points;  // with an exponent
  bool locked_only = false;  // the lower member of a pair: drawn only where locked (two decay rates)
};

double re(const Json& z) { return z[0].is_number() ? z[0].get<double>() : NAN; }
double im(const Json& z) { return z[1].is_number() ? z[1].get<double>() : NAN; }

std::string gnuplotString(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// A word for the shell (single quotes; a quote inside becomes '\'').
std::string shellWord(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.10g", x);
  return text;
}

void runGnuplot(const fs::path& script) {
  const std::string command = "gnuplot " + shellWord(script.string()) + " 2> " + shellWord(script.string() + ".log");
  const int status = std::system(command.c_str());
  if (status != 0) {
    if (std::system("command -v gnuplot > /dev/null 2>&1") != 0)
      throw std::runtime_error("gnuplot is not installed (Debian package gnuplot-nox): no figures written");
    throw std::runtime_error("gnuplot failed on " + script.string() + " (see " + script.string() + ".log)");
  }
}

// The decay rate that limits stability at point i of a track: where its pair has split into two
// real roots (locked), the least damped root of its label there (`least_damped_exponent`, as the
// optimizer measures it), else its own. A study written before that was recorded: its own.
double marginDecayRate(const Json& track, size_t i) {
  if (track.contains("least_damped_exponent") && !track.at("least_damped_exponent")[i].is_null())
    return -re(track.at("least_damped_exponent")[i]);
  return -re(track.at("exponent")[i]);
}

// The tracks drawn: the upper half-plane member of each pair at the tracking root; the lower
// member only where it is frequency-locked (there the pair has two real multipliers and two decay
// rates).
std::vector<TrackSeries> drawnTracks(const Json& summary) {
  std::vector<TrackSeries> out;
  const int tracking_root = summary.contains("tracking_root") ? summary.at("tracking_root").get<int>() : -1;
  for (const auto& t : summary.at("tracks")) {
    TrackSeries series{t.at("track").get<int>(), t.at("label").get<std::string>(), {}};
    int root = -1;
    const Json& exponent = t.at("exponent");
    for (size_t i = 0; i < exponent.size(); ++i)
      if (!exponent[i].is_null()) {
        series.points.push_back(static_cast<int>(i));
        if (root < 0) root = static_cast<int>(i);
      }
    if (root < 0) continue;
    if (tracking_root >= 0 && tracking_root < static_cast<int>(exponent.size()) && !exponent[tracking_root].is_null())
      root = tracking_root;
    const bool upper = im(exponent[root]) >= -1e-12;
    bool locked = false;
    for (int i : series.points) locked = locked || t.at("locked")[i].get<bool>();
    series.locked_only = !upper;
    if (upper || locked) out.push_back(series);
  }
  return out;
}

}  // namespace

std::vector<std::string> plotSweep(const Json& summary, const PlotOptions& options) {
  if (!summary.is_object() || !summary.contains("tracks") || !summary.contains("axes") ||
      !summary.contains("point_values"))
    throw SpecError({{"", "a JSON document without \"tracks\"/\"axes\"", "a sweep.json written by rotorsens sweep"}});
  const fs::path dir = options.directory;
  const Json& axes = summary.at("axes");
  const Json& values = summary.at("point_values");
  const double period = summary.value("period", 2 * M_PI);
  const std::vector<TrackSeries> tracks = drawnTracks(summary);
  std::vector<std::string> written;
  std::vector<std::string> names;
  for (const auto& a : axes) names.push_back(a.at("name").get<std::string>());
  // The optimum is drawn on the map of two swept parameters; elsewhere asking for it is a mistake
  // to name, not to ignore. Checked before any file is written: bad input leaves nothing behind.
  if (options.optimum && names.size() != 2)
    throw SpecError({{"--optimum", "a study of " + std::to_string(names.size()) + " swept parameter(s)",
                      "a sweep of exactly two parameters (the optimum is drawn on their map)"}});
  const Json* design = nullptr;
  if (options.optimum) {
    if (options.optimum->is_object() && options.optimum->contains("optimum") &&
        options.optimum->at("optimum").is_object() && options.optimum->at("optimum").contains("design"))
      design = &options.optimum->at("optimum").at("design");
    auto hasNumber = [&](const std::string& name) {
      return design->is_object() && design->contains(name) && design->at(name).is_number();
    };
    if (!design || !hasNumber(names[0]) || !hasNumber(names[1]))
      throw SpecError({{"/optimum/design", design ? design->dump().substr(0, 60) : "missing",
                        "an optimize result.json whose optimum has " + names[0] + " and " + names[1]}});
  }
  fs::create_directories(dir);

  // One data file per drawn track: axis values, Re λ, Im λ (per rev), decay rate, locked, and the
  // decay rate of the least damped root of the label where the pair has split (marginDecayRate).
  for (const auto& t : tracks) {
    std::vector<int> order = t.points;
    if (names.size() == 1)
      std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return values[a][0].get<double>() < values[b][0].get<double>(); });
    std::string data;
    const Json& track = summary.at("tracks")[t.track];
    for (int i : order) {
      const Json& z = track.at("exponent")[i];
      for (size_t a = 0; a < names.size(); ++a) data += number(values[i][a].get<double>()) + " ";
      char line[160];
      std::snprintf(line, sizeof line, "%.10g %.10g %.10g %d %.10g\n", re(z), im(z) * period / (2 * M_PI), -re(z),
                    track.at("locked")[i].get<bool>() ? 1 : 0, marginDecayRate(track, i));
      data += line;
    }
    writeFileAtomically((dir / ("track_" + std::to_string(t.track) + ".dat")).string(), data);
  }
  const std::string header = "set terminal pngcairo size 900,600 enhanced font 'DejaVu Sans,11'\nset grid\nset key outside right top noenhanced\n";
  const int n_axes = static_cast<int>(names.size());
  auto column = [&](int offset) { return std::to_string(n_axes + offset); };
  auto colour = [&](size_t k) {  // one colour per label: both members of a locked pair alike
    for (size_t j = 0; j <= k; ++j)
      if (tracks[j].label == tracks[k].label) return std::to_string(j + 1);
    return std::to_string(k + 1);
  };

  {  // root locus
    const fs::path script = dir / "root_locus.gp";
    std::string gp = header + "set output " + gnuplotString((dir / "root_locus.png").string()) + "\n" +
                     "set title 'Root locus of the tracked modes over the study (open: frequency-locked)' noenhanced\n"
                     "set xlabel 'Re λ (per rev)'\nset ylabel 'Im λ (per rev)'\nplot ";
    for (size_t k = 0; k < tracks.size(); ++k) {
      const std::string file = gnuplotString((dir / ("track_" + std::to_string(tracks[k].track) + ".dat")).string());
      const std::string c = colour(k);
      if (!tracks[k].locked_only)
        gp += std::string(k ? ", " : "") + file + " using " + column(1) + ":(" + "$" + column(4) + " == 0 ? $" + column(2) +
              " : 1/0) with " + (n_axes == 1 ? "linespoints" : "points") + " pt 7 ps 0.7 lc " + c + " title " +
              gnuplotString(tracks[k].label + " (track " + std::to_string(tracks[k].track) + ")");
      gp += std::string(k || !tracks[k].locked_only ? ", " : "") + file + " using " +
            column(1) + ":($" + column(4) + " == 1 ? $" + column(2) + " : 1/0) with points pt 6 ps 1.2 lc " + c + " notitle";
    }
    writeFileAtomically(script.string(), gp + "\n");
    runGnuplot(script);
    written.push_back((dir / "root_locus.png").string());
  }

  if (n_axes == 1) {  // decay rate and frequency versus the parameter
    const fs::path script = dir / "modes_vs_parameter.gp";
    const std::string png = (dir / ("modes_vs_" + names[0] + ".png")).string();
    std::string gp = "set terminal pngcairo size 900,900 enhanced font 'DejaVu Sans,11'\nset grid\nset key outside right top noenhanced\n"
                     "set output " + gnuplotString(png) + "\nset multiplot layout 2,1\n";
    for (int panel = 0; panel < 2; ++panel) {
      // Two lines (gnuplot's "\n" between the quoted parts): one did not fit the plot's width.
      gp += std::string("set title ") +
            (panel == 0 ? gnuplotString("Decay rate −Re λ of the tracked modes") + ".\"\\n\"." +
                              gnuplotString("(lines: where locked, the least damped root of the label; open: each locked root)")
                        : gnuplotString("Frequency Im λ on the tracked (continuous) branch")) +
            " noenhanced\n" +
            "set xlabel " + gnuplotString(names[0]) + " noenhanced\nset ylabel " +
            gnuplotString(panel == 0 ? "−Re λ (per rev)" : "Im λ (per rev)") + "\nplot ";
      // The line of the decay rate is the stability margin (the least damped root of a split pair);
      // the open circles are each locked root's own, so both roots of a split pair are seen.
      const std::string y = column(panel == 0 ? 3 : 2), line_y = column(panel == 0 ? 5 : 2);
      for (size_t k = 0; k < tracks.size(); ++k) {
        const std::string file = gnuplotString((dir / ("track_" + std::to_string(tracks[k].track) + ".dat")).string());
        const std::string c = colour(k);
        if (!tracks[k].locked_only)
          gp += std::string(k ? ", " : "") + file + " using 1:" + line_y + " with lines lw 2 lc " + c + " title " +
                gnuplotString(tracks[k].label + " (track " + std::to_string(tracks[k].track) + ")");
        gp += std::string(k || !tracks[k].locked_only ? ", " : "") + file +
              " using 1:($" + column(4) + " == 1 ? $" + y + " : 1/0) with points pt 6 ps 1.3 lc " + c + " notitle";
      }
      gp += "\n";
    }
    writeFileAtomically(script.string(), gp + "unset multiplot\n");
    runGnuplot(script);
    written.push_back(png);
  }

  if (n_axes == 2) {  // contour map of one mode's decay rate
    const TrackSeries* mapped = nullptr;
    for (const auto& t : tracks)
      if (t.label == options.contour_mode && !mapped) mapped = &t;
    if (!mapped) throw SpecError({{"/tracks", "no track labelled \"" + options.contour_mode + "\"", "a mode label of the study (--mode)"}});
    const Json& track = summary.at("tracks")[mapped->track];
    const bool grid = summary.value("design", "") == "grid";
    std::string data, locked;
    if (grid) {  // gnuplot's grid format: rows separated by blank lines
      const size_t n0 = axes[0].at("values").size(), n1 = axes[1].at("values").size();
      for (size_t a = 0; a < n0; ++a) {
        for (size_t b = 0; b < n1; ++b) {
          const size_t i = a * n1 + b;
          const Json& z = track.at("exponent")[i];
          char line[160];
          std::snprintf(line, sizeof line, "%.10g %.10g %s\n", values[i][0].get<double>(), values[i][1].get<double>(),
                        z.is_null() || !z[0].is_number() ? "NaN" : number(marginDecayRate(track, i)).c_str());
          data += line;
        }
        data += "\n";
      }
    } else {
      for (int i : mapped->points) {
        char line[160];
        std::snprintf(line, sizeof line, "%.10g %.10g %.10g\n", values[i][0].get<double>(), values[i][1].get<double>(),
                      marginDecayRate(track, i));
        data += line;
      }
    }
    for (int i : mapped->points)
      if (track.at("locked")[i].get<bool>())
        locked += number(values[i][0].get<double>()) + " " + number(values[i][1].get<double>()) + " 0\n";
    const std::string gridded_file = (dir / "contour_grid.dat").string();
    const std::string map_file = (dir / "contour.dat").string(), locked_file = (dir / "contour_locked.dat").string();
    writeFileAtomically(map_file, data);
    writeFileAtomically(locked_file, locked.empty() ? "NaN NaN 0\n" : locked);
    std::string optimum_plot;
    if (design) {
      const std::string opt_file = (dir / "contour_optimum.dat").string();
      writeFileAtomically(opt_file, number((*design)[names[0]].get<double>()) + " " +
                                        number((*design)[names[1]].get<double>()) + " 0\n");
      optimum_plot = ", " + gnuplotString(opt_file) + " using 1:2:(TOP) with points pt 3 ps 3 lw 3 lc rgb 'red' nocontours title 'optimum (optimize)'";
    }
    const std::string png = (dir / ("contour_" + options.contour_mode + "_decay_rate.png")).string();
    const fs::path script = dir / "contour.gp";
    double low = INFINITY, high = -INFINITY;
    for (int i : mapped->points) {
      const double decay = marginDecayRate(track, i);
      if (std::isfinite(decay)) low = std::min(low, decay), high = std::max(high, decay);
    }
    // A decay rate constant over the map (the flapping blade's −γ/16 wherever its pair is complex,
    // Liouville) varies only by round-off: printed with 10 digits, both ends were the same number
    // and gnuplot refused the empty range, so the study had no map. Below 1e-6 of its size the
    // range is widened to that.
    if (!std::isfinite(low) || !std::isfinite(high)) low = high = 0.0;
    if (!(high - low > 1e-6 * (1 + std::abs(high) + std::abs(low)))) {
      const double middle = 0.5 * (low + high), half = 1e-6 * (1 + std::abs(middle));
      low = middle - half, high = middle + half;
    }
    // Markers sit at the top of the colour range so they do not widen it.
    const std::string top = number(high), range = "[" + number(low) + ":" + top + "]";
    const std::string surface = gnuplotString(grid ? map_file : gridded_file);
    std::string gp = "set terminal pngcairo size 900,650 enhanced font 'DejaVu Sans,11'\nset key at screen 0.45,0.1 center horizontal maxrows 1 noenhanced\n" +
                     ("set output " + gnuplotString(png)) + "\n" +
                     "set title " + gnuplotString("Decay rate −Re λ of the " + options.contour_mode + " mode (per rev); x: frequency-locked, there its least damped root") + " noenhanced\n" +
                     "set xlabel " + gnuplotString(names[0]) + " noenhanced\nset ylabel " + gnuplotString(names[1]) + " noenhanced\n" +
                     "set view map\nset contour base\nset cntrparam levels 12\nunset clabel\nset bmargin 6\nset pm3d interpolate 4,4\n" +
                     "set palette rgbformulae 33,13,10\nset cbrange " + range + "\nset zrange " + range + "\n" +
                     "splot " + surface + " using 1:2:3 with pm3d notitle, " + surface +
                     " using 1:2:3 with lines nosurface lc rgb 'black' title 'contours', " + gnuplotString(map_file) +
                     " using 1:2:(" + top + ") with points pt 7 ps 0.4 lc rgb 'gray30' nocontours title 'study points', " +
                     gnuplotString(locked_file) + " using 1:2:(" + top + ") with points pt 2 ps 1.5 lw 2 lc rgb 'black' nocontours title 'frequency-locked'" +
                     optimum_plot + "\n";
    // Scattered points (Latin hypercube, lists) are first interpolated onto a grid.
    if (!grid)
      gp = "set dgrid3d 40,40 splines\nset table " + gnuplotString(gridded_file) + "\nsplot " + gnuplotString(map_file) +
           " using 1:2:3\nunset table\nunset dgrid3d\n" + gp;
    for (size_t at; (at = gp.find("TOP")) != std::string::npos;) gp.replace(at, 3, top);
    writeFileAtomically(script.string(), gp);
    runGnuplot(script);
    written.push_back(png);
  }
  return written;
}

}  // namespace rotorsens::io
