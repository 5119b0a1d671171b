// rotorsens: the command-line program. Thin: parse arguments, read the spec, call the library,
// write results. Exit codes: 0 success, 2 bad input, 1 a solver or run failure.

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <cstring>
#include <memory>
#include <optional>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "rotorsens/allocator_tuning.hpp"
#include "rotorsens/design/optimality.hpp"
#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/io/result_json.hpp"
#include "rotorsens/io/design_spec.hpp"
#include "rotorsens/io/optimization_history.hpp"
#include "rotorsens/io/optimization_result.hpp"
#include "rotorsens/io/spec.hpp"
#include "rotorsens/io/sweep_plots.hpp"
#include "rotorsens/io/sweep_study.hpp"
#include "rotorsens/io/sweep_spec.hpp"
#include "rotorsens/trim/trimmed_blade_system.hpp"

namespace {

using rotorsens::io::Json;

constexpr int kSuccess = 0;
constexpr int kRunFailure = 1;
constexpr int kBadInput = 2;

const char* kUsage = R"(usage: rotorsens <command> [SPEC.json] [options]

commands:
  analyze [SPEC.json] [-o RESULT.json] [--json]
      Floquet stability of a periodic model and the derivatives of its exponents by the
      requested methods (adjoint, chain_rule, finite_difference). Without SPEC, runs the
      embedded default problem (coupled rotor-body in hover, paper Table 1). With -o, the
      per-mode table goes to RESULT.modes.csv beside the JSON.
  trim SPEC.json [-o RESULT.json] [--json]
      Newton-Raphson trim of the flap_lag_torsion_rotor model: controls, inflow, loads,
      response harmonics and the convergence history.
  optimize [SPEC.json] [-o DIR] [--resume]
      Maximizes a mode's damping over design variables with NLopt or Ipopt, re-trimming at every
      design point, gradients by the chosen sensitivity method. Writes DIR/spec.json,
      DIR/history.jsonl (one line per evaluation, as it happens), DIR/result.json and
      DIR/convergence.png (DIR: rotorsens-optimize unless -o). Without SPEC, runs the embedded
      default problem (lag damping of the forward-flight rotor over precone, torque offset, cg
      offset and Lock number). --resume continues an interrupted run recorded in DIR: its
      evaluations are replayed, not redone.
  check-gradients [SPEC.json] [-o RESULT.json]
      Every objective and constraint derivative at the initial design: analytic beside finite
      differences (a sweep of steps; central, or one-sided where a bound leaves no room) and the
      chain rule; exits 1 if any check fails.
      Without SPEC, checks the embedded default optimize problem.
  sweep SPEC.json [-o DIR] [--resume] [--threads N] [--mode LABEL]
      A design-space study: at every point of a grid, explicit list or Latin hypercube over
      named parameters, trim (the forward-flight rotor), Floquet and the requested derivatives,
      in parallel (DIR: rotorsens-sweep unless -o; --threads N, 0 = all cores, overrides sweep.threads). Each
      finished point is appended to DIR/points.jsonl and DIR/points.csv as it
      completes; an interrupted study is finished by the same command with --resume (or
      'rotorsens sweep --resume -o DIR'). Modes are tracked across points (DIR/tracks.csv,
      DIR/sweep.json, frequency-locked regions marked) and plotted (DIR/plots/; --mode as for plot).
  plot RESULT [-o DIR] [--optimum OPTIMIZE_RESULT.json] [--mode LABEL]
      PNG figures of a study's sweep.json (or its directory): root locus, decay rate and
      frequency versus the parameter, and for two parameters a contour map of the LABEL mode's
      decay rate (default lag) with the optimizer's optimum marked. DIR: the study's plots/
      unless -o.
  help, COMMAND --help (or -h)
      This text.

Exit codes: 0 success, 2 bad input (spec, arguments), 1 a solver or run failure.
)";

struct Arguments {
  std::string command;
  std::string spec_path;
  std::string output_path;
  bool json_to_stdout = false;
  bool resume = false;          // sweep
  int threads = -1;             // sweep: -1 = the spec's; 0 = all cores
  std::string optimum_path;     // plot
  std::string mode_label;       // plot
  bool help = false;            // COMMAND --help: the usage, as `rotorsens help`
};

bool parseArguments(int argc, char** argv, Arguments* args, std::string* error) {
  if (argc < 2) {
    *error = "no command given";
    return false;
  }
  args->command = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-o" || a == "--output") {
      // An empty name (`-o ""`, an unset shell variable) is no output at all: analyze wrote
      // nothing and optimize its default directory, both with exit 0.
      if (i + 1 >= argc || argv[i + 1][0] == '\0') {
        *error = a + " needs a file name" + (i + 1 < argc ? " (got an empty one)" : "");
        return false;
      }
      args->output_path = argv[++i];
    } else if (a == "--json") {
      args->json_to_stdout = true;
    } else if (a == "--resume") {
      args->resume = true;
    } else if (a == "--help" || a == "-h") {
      // `rotorsens analyze --help` was "unknown option '--help'", exit 2
      args->help = true;
    } else if (a == "--threads" || a == "--optimum" || a == "--mode") {
      if (i + 1 >= argc || argv[i + 1][0] == '\0') {  // --optimum "" was ignored, --mode "" the default
        *error = a + " needs a value" + (i + 1 < argc ? " (got an empty one)" : "");
        return false;
      }
      const std::string value = argv[++i];
      if (a == "--optimum") args->optimum_path = value;
      else if (a == "--mode") args->mode_label = value;
      else {
        char* end = nullptr;
        const long n = std::strtol(value.c_str(), &end, 10);
        if (value.empty() || *end != '\0' || n < 0 || n > 256) {  // as sweep.threads: 0 = all cores
          *error = "--threads needs a whole number from 0 (all cores) to 256 (got '" + value + "')";
          return false;
        }
        args->threads = static_cast<int>(n);
      }
    } else if (!a.empty() && a[0] == '-') {
      *error = "unknown option '" + a + "'";
      return false;
    } else if (args->spec_path.empty()) {
      args->spec_path = a;
    } else {
      *error = "more than one spec given ('" + args->spec_path + "', '" + a + "')";
      return false;
    }
  }
  return true;
}

// An option the command does not take is bad input, not silently ignored (e.g. `optimize --json`
// printed no JSON, `analyze --threads 4` ran on one thread): the commands' options as in kUsage.
bool isCommand(const std::string& c) {
  return c == "analyze" || c == "trim" || c == "optimize" || c == "check-gradients" || c == "sweep" || c == "plot";
}

std::string inapplicableOption(const Arguments& args) {
  const std::string& c = args.command;
  if (!isCommand(c)) return {};  // reported as an unknown command
  const std::pair<bool, const char*> given[] = {{args.json_to_stdout, "--json"}, {args.resume, "--resume"},
                                                 {args.threads >= 0, "--threads"}, {!args.optimum_path.empty(), "--optimum"},
                                                 {!args.mode_label.empty(), "--mode"}};
  for (const auto& [present, option] : given) {
    if (!present) continue;
    const std::string o = option;
    const bool applies = (o == "--json" && (c == "analyze" || c == "trim")) ||
                         (o == "--resume" && (c == "optimize" || c == "sweep")) || (o == "--threads" && c == "sweep") ||
                         (o == "--optimum" && c == "plot") || (o == "--mode" && (c == "plot" || c == "sweep"));
    if (!applies) return "'" + c + "' takes no " + o + " option (see rotorsens help)";
  }
  return {};
}

std::string formatComplex(rotorsens::Complex z) {
  std::ostringstream out;
  if (!std::isfinite(z.real()) || !std::isfinite(z.imag())) {
    out << std::setw(21) << "undefined";  // a defective root (see the method's notes)
    return out.str();
  }
  out << std::fixed << std::setprecision(6) << std::setw(10) << z.real() << (z.imag() < 0 ? " - " : " + ")
      << std::setw(8) << std::abs(z.imag()) << "i";
  return out.str();
}

void printSummary(const rotorsens::AnalysisReport& report, const rotorsens::AnalysisRequest& request,
                  std::ostream& out) {
  const auto& floquet = report.floquet;
  out << "Floquet exponents (per rev), " << floquet.modes.size() << " modes, "
      << floquet.diagnostics.rhs_evaluations << " RHS evaluations, max condition number "
      << std::setprecision(3) << floquet.diagnostics.max_condition_number << "\n";
  for (size_t k = 0; k < floquet.modes.size(); ++k) {
    const auto& mode = floquet.modes[k];
    out << "  " << std::setw(2) << k << "  " << formatComplex(mode.exponent) << "   |Lambda| "
        << std::fixed << std::setprecision(6) << std::abs(mode.multiplier) << "   " << mode.label << "\n";
  }
  for (const auto& note : floquet.notes) out << "  note: " << note << "\n";
  // What happened to the derivatives, in words: none requested, or per method refused (adjoint,
  // chain_rule: every mode) or written null for this mode (finite differences).
  std::string refused, nulled;
  for (const auto& outcome : report.methods) {
    const std::string name = rotorsens::methodName(outcome.method);
    if (!outcome.ok && outcome.error.find("derivatives refused") != std::string::npos)
      refused += (refused.empty() ? "" : " and ") + name;
    else if (outcome.ok)
      nulled += (nulled.empty() ? "" : " and ") + name;
  }
  std::string derivatives;
  if (request.parameters.empty()) {
    derivatives = "no derivatives were requested (adjoint and chain_rule would refuse them for every mode)";
  } else {
    if (!nulled.empty()) derivatives = "its " + nulled + " derivatives are written null";
    if (!refused.empty())
      derivatives += (derivatives.empty() ? "" : "; ") + refused + " derivatives are refused for every mode";
    if (derivatives.empty()) derivatives = "no method gave derivatives";
  }
  for (int k : rotorsens::illConditionedModes(floquet))
    out << "  warning: mode " << k << " has eigenvector range " << std::scientific << std::setprecision(2)
          << floquet.modes[k].eigenvector_range << std::fixed
          << " (docs/models.md N-8): its exponent is accurate to about 1e-16 of that; " << derivatives << "\n";
  for (const auto& outcome : report.methods) {
    out << "\nd(exponent)/dp by " << rotorsens::methodName(outcome.method);
    if (!outcome.ok) {
      out << ": FAILED: " << outcome.error << "\n";
      continue;
    }
    out << " (" << std::scientific << std::setprecision(2) << outcome.exponents.wall_seconds << " s, "
        << outcome.exponents.rhs_evaluations << " RHS evaluations)\n";
    for (size_t k = 0; k < floquet.modes.size(); ++k) {
      out << "  " << std::setw(2) << k;
      for (size_t i = 0; i < request.parameters.size(); ++i)
        out << "  " << request.parameters[i] << ": " << formatComplex(outcome.exponents.d_exponent(k, i));
      out << "\n";
    }
    for (const auto& note : outcome.exponents.notes) out << "  note: " << note << "\n";
  }
}

void writeResult(const Arguments& args, const Json& result) {
  if (!args.output_path.empty()) rotorsens::io::writeFileAtomically(args.output_path, result.dump(2) + "\n");
  if (args.json_to_stdout) std::cout << result.dump(2) << "\n";
}

void printTrimSummary(const rotorsens::trim::TrimResult& trim, std::ostream& out) {
  constexpr double kDeg = 180.0 / rotorsens::kPi;
  out << "Trim " << (trim.converged ? "converged" : "FAILED (" + trim.reason + ")") << " in "
      << (trim.history.empty() ? 0 : trim.history.back().iteration) << " Newton iterations, "
      << trim.rhs_evaluations << " RHS evaluations\n";
  if (!trim.start.empty()) out << "  (" << trim.start << "; the iterations below are the last trim's)\n";
  for (const auto& it : trim.history)
    out << "  iteration " << std::setw(2) << it.iteration << "  |R| = " << std::scientific << std::setprecision(3)
        << it.residual_norm << "  step fraction " << std::fixed << std::setprecision(3) << it.step_fraction << "\n";
  if (!trim.unknowns.allFinite() || !trim.rotor_loads.allFinite()) {
    // A trim whose first blade integration failed has no controls or loads to show.
    out << "controls and loads: not computed\n";
    return;
  }
  out << std::fixed << std::setprecision(4) << "controls (deg): collective " << trim.unknowns(0) * kDeg
      << ", cosine cyclic " << trim.unknowns(1) * kDeg << ", sine cyclic " << trim.unknowns(2) * kDeg << "\n"
      << std::setprecision(6) << "inflow ratio " << trim.inflow_ratio << ", C_T " << trim.rotor_loads(0)
      << ", C_Mx " << std::scientific << trim.rotor_loads(1) << ", C_My " << trim.rotor_loads(2) << "\n"
      << std::fixed;
}

// Trims the spec's rotor; a failed trim is written (nothing lost) and reported with exit code 1.
bool trimSpecRotor(const Arguments& args, const rotorsens::io::RotorSpec& rotor,
                   rotorsens::trim::TrimResult* trim) {
  *trim = rotorsens::trim::trimRotor(rotor.parameters, rotor.trim);
  if (trim->converged) return true;
  writeResult(args, rotorsens::io::trimRunJson(args.command, rotor.parameters, *trim, rotor.trim));
  printTrimSummary(*trim, std::cerr);
  std::cerr << "rotorsens: trim did not converge: " << trim->reason << "\n";
  return false;
}

Json readSpec(const Arguments& args) {
  return args.spec_path.empty()
             ? rotorsens::io::parseJsonText(rotorsens::io::defaultAnalyzeSpec(), "the default spec")
             : rotorsens::io::readJsonFile(args.spec_path);
}

int runTrim(const Arguments& args) {
  if (args.spec_path.empty()) throw rotorsens::io::SpecError({{"", "no spec", "a spec file: rotorsens trim SPEC.json"}});
  rotorsens::io::AnalyzeSpec spec = rotorsens::io::parseAnalyzeSpec(readSpec(args));
  if (!spec.rotor)
    throw rotorsens::io::SpecError({{"/model/type", "\"" + spec.model_type + "\"",
                                     std::string("\"") + rotorsens::io::kRotorModel + "\" (only it is trimmed)"}});
  rotorsens::trim::TrimResult trim;
  if (!trimSpecRotor(args, *spec.rotor, &trim)) return kRunFailure;
  writeResult(args, rotorsens::io::trimRunJson("trim", spec.rotor->parameters, trim, spec.rotor->trim));
  if (!args.json_to_stdout) {
    printTrimSummary(trim, std::cout);
    for (const auto& note : rotorsens::trim::rotorModelNotes(spec.rotor->parameters)) std::cout << "  note: " << note << "\n";
  }
  return kSuccess;
}

// Whether files can be created in `directory`: a probe file is created and removed at once (the
// result is written as a temporary beside the target and renamed, so this is what it needs). The
// permission bits alone do not tell (root, read-only mounts, /proc), and the directory is not
// created here: a spec found bad afterwards leaves nothing behind.
void probeWritable(const std::filesystem::path& directory, const std::string& option, const std::string& expected) {
  const std::filesystem::path probe = directory / (".rotorsens-probe." + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) {
    const std::string why = std::strerror(errno);
    throw rotorsens::io::SpecError(
        {{option, "'" + directory.string() + "', where no file can be created (" + why + ")", expected}});
  }
  ::close(fd);
  ::unlink(probe.c_str());
}

// -o is checked before any work: a result that cannot be written is bad input (exit 2), found
// in a millisecond rather than after the whole computation.
void checkOutputPath(const Arguments& args) {
  namespace fs = std::filesystem;
  if (args.output_path.empty()) return;
  const bool writes_directory = args.command == "optimize" || args.command == "sweep" || args.command == "plot";
  const fs::path path(args.output_path);
  const std::string option = "-o " + args.output_path;
  std::error_code ec;
  if (writes_directory) {
    if (fs::exists(path, ec) && !fs::is_directory(path, ec))
      throw rotorsens::io::SpecError({{option, "an existing file", "a directory for the results (it is created if missing)"}});
    // The nearest existing ancestor must be a directory: create_directories makes the rest. A
    // trailing separator ("run/") names the directory itself, and a relative path whose first
    // component is missing too ("new/sub") is created under the working directory.
    const fs::path directory = path.has_filename() ? path : path.parent_path();
    fs::path ancestor = directory.parent_path();
    while (!ancestor.empty() && !fs::exists(ancestor, ec) && ancestor != ancestor.parent_path())
      ancestor = ancestor.parent_path();
    if (ancestor.empty()) ancestor = ".";
    if (fs::exists(ancestor, ec) && !fs::is_directory(ancestor, ec))
      throw rotorsens::io::SpecError({{option, "'" + ancestor.string() + "', which is a file",
                                       "a directory for the results (it is created if missing)"}});
    // Where the directory exists its files go in it; else it is created under the ancestor.
    probeWritable(fs::is_directory(directory, ec) ? directory : ancestor, option,
                  "a directory for the results in a writable place");
    return;
  }
  if (fs::is_directory(path, ec))
    throw rotorsens::io::SpecError({{option, "an existing directory", "a file name for the JSON result"}});
  // Every file the result is written to (analyze: also its per-mode table beside it).
  std::vector<fs::path> written = {path};
  if (args.command == "analyze") written.push_back(rotorsens::io::modesCsvPath(args.output_path));
  for (const auto& file : written) {
    // A result replaces its file by a rename: a device (`-o /dev/null`), FIFO or socket would be
    // replaced by a regular file (as root, /dev/null itself). Its JSON goes to stdout with --json.
    const fs::file_status status = fs::status(file, ec);  // through a symbolic link
    if (fs::exists(status) && !fs::is_regular_file(status))
      throw rotorsens::io::SpecError({{option, "'" + file.string() + "', which exists and is not a regular file (" +
                                                   (fs::is_character_file(status) || fs::is_block_file(status) ? "a device"
                                                    : fs::is_fifo(status) ? "a FIFO" : "not a file") + ")",
                                       "a regular file name for the JSON result (--json writes it to stdout)"}});
    // The result must not replace the spec it comes from (`analyze run.json -o run.json` overwrote
    // the spec, exit 0).
    if (!args.spec_path.empty() && fs::equivalent(args.spec_path, file, ec))
      throw rotorsens::io::SpecError({{option, "the spec file itself ('" + args.spec_path + "'" +
                                                   (file == path ? "" : ", as " + file.string()) + ")",
                                       "another file name: the result would replace the spec"}});
  }
  // The directory each file lands in: through a symbolic link, the directory of the file it names
  // (a dangling link into a missing directory ran the whole analysis, then failed to write, exit 1).
  for (const auto& file : written) {
    const fs::path landing = rotorsens::io::writtenPath(file.string());
    const fs::path parent = landing.has_parent_path() ? landing.parent_path() : fs::path(".");
    const std::string via = landing == file ? "" : " ('" + file.string() + "' links to '" + landing.string() + "')";
    if (!fs::is_directory(parent, ec))
      throw rotorsens::io::SpecError({{option,
                                       (fs::exists(parent, ec) ? "'" + parent.string() + "', which is not a directory"
                                                               : "a missing directory '" + parent.string() + "'") + via,
                                       "a file name in an existing directory"}});
    probeWritable(parent, option, "a file name in a writable directory");
  }
}

// analyze -o RESULT.json also writes the per-mode table RESULT.modes.csv; a result without modes
// (a failed trim or Floquet analysis) removes the table a previous run left there.
void writeModesCsv(const Arguments& args, const rotorsens::AnalysisReport* report,
                   const rotorsens::AnalysisRequest& request) {
  if (args.output_path.empty()) return;
  const std::string path = rotorsens::io::modesCsvPath(args.output_path);
  if (report) {
    rotorsens::io::writeFileAtomically(path, rotorsens::io::modesCsv(*report, request));
  } else {
    std::error_code ignored;  // none there, or not removable: the JSON says the run failed either way
    std::filesystem::remove(path, ignored);
  }
}

int runAnalyze(const Arguments& args) {
  rotorsens::io::AnalyzeSpec spec = rotorsens::io::parseAnalyzeSpec(readSpec(args));
  rotorsens::trim::TrimResult trim;
  if (spec.rotor) {
    if (!trimSpecRotor(args, *spec.rotor, &trim)) {
      writeModesCsv(args, nullptr, spec.request);
      return kRunFailure;
    }
    spec.system = std::make_unique<rotorsens::trim::TrimmedBladeSystem>(spec.rotor->parameters, spec.rotor->trim, trim);
  }
  rotorsens::AnalysisReport report;
  try {
    report = rotorsens::runAnalysis(*spec.system, spec.request);
  } catch (const std::exception& failure) {
    // The Floquet analysis itself failed (e.g. CVODES): what was computed before it, the trim, is
    // still written, with the failure as data.
    Json result = rotorsens::io::failedAnalysisJson(spec.model_type, *spec.system, failure.what());
    if (spec.rotor) result["trim"] = rotorsens::io::trimResultJson(trim, spec.rotor->trim);
    writeResult(args, result);
    writeModesCsv(args, nullptr, spec.request);
    if (spec.rotor && !args.json_to_stdout) printTrimSummary(trim, std::cout);
    std::cerr << "rotorsens: run failed: " << failure.what() << "\n";
    return kRunFailure;
  }
  Json result = rotorsens::io::analysisResultJson(spec.model_type, *spec.system, report, spec.request,
                                                  spec.include_eigenvectors);
  if (spec.rotor) result["trim"] = rotorsens::io::trimResultJson(trim, spec.rotor->trim);
  writeResult(args, result);
  writeModesCsv(args, &report, spec.request);
  if (!args.json_to_stdout) {
    if (spec.rotor) printTrimSummary(trim, std::cout);
    printSummary(report, spec.request, std::cout);
  }
  bool all_ok = true;
  for (const auto& outcome : report.methods) {
    // Eq. 24's quadrature reaches its tolerance unless the adaptive panels ran out (a feature
    // narrower than 2048 panels resolve, docs/models.md N-5): say so where its own estimate is large.
    constexpr double kQuadratureNote = 1e-6;
    if (outcome.ok && outcome.method == rotorsens::SensitivityMethod::Adjoint &&
        outcome.exponents.quadrature_error > kQuadratureNote)
      std::cerr << "rotorsens: note: the adjoint derivatives' quadrature error estimate is "
                << outcome.exponents.quadrature_error << " (relative, Eq. 24 with " << outcome.exponents.quadrature_nodes
                << " nodes on " << outcome.exponents.quadrature_panels << " panels): use chain_rule where that matters\n";
    // The eigenvector derivatives' estimate is the forcing's: du/dp can be ~100× worse (N-6).
    if (outcome.ok && outcome.has_eigenvectors && outcome.method == rotorsens::SensitivityMethod::Adjoint &&
        outcome.eigenvectors.quadrature_error > 1e-2 * kQuadratureNote)
      std::cerr << "rotorsens: note: the eigenvector derivatives' quadrature error estimate is "
                << outcome.eigenvectors.quadrature_error << " (relative, for the forcing of Eq. 27a, on "
                << outcome.eigenvectors.quadrature_panels << " panels; du/dp may be up to ~100x worse, docs/models.md N-6)\n";
    if (!outcome.ok) {
      all_ok = false;
      std::cerr << "rotorsens: " << rotorsens::methodName(outcome.method) << " failed: " << outcome.error << "\n";
    }
  }
  return all_ok ? kSuccess : kRunFailure;
}

using rotorsens::io::designJson;

rotorsens::io::OptimizeSpec readOptimizeSpec(const Arguments& args) {
  return rotorsens::io::parseOptimizeSpec(
      args.spec_path.empty() ? rotorsens::io::parseJsonText(rotorsens::io::defaultOptimizeSpec(), "the default spec")
                             : rotorsens::io::readJsonFile(args.spec_path));
}

// The script names its files relative to DIR and runs there, so a run moved into DIR/previous.N
// (keepPreviousRun) keeps a script that redraws its own plot.
void plotConvergence(const std::filesystem::path& dir) {
  std::ofstream gp(dir / "convergence.gp");
  gp << "set terminal pngcairo size 800,500\nset output 'convergence.png'\n"
     << "set xlabel 'evaluation'\nset ylabel 'objective (damping measure)'\nset grid\n"
     << "plot 'convergence.dat' using 1:2 with linespoints pt 7 title 'objective', "
     << "'' using 1:($3 > 0 ? $2 : 1/0) with points pt 6 ps 2 title 'feasible'\n";
  gp.close();
  const std::string command = "cd '" + dir.string() + "' && gnuplot convergence.gp > /dev/null 2>&1";
  if (std::system(command.c_str()) != 0) std::cerr << "rotorsens: gnuplot not available: no convergence.png\n";
}

// A fresh optimization in a directory that holds another run: that run, its spec, history and
// result (and convergence data), is moved whole into DIR/previous.N, the first N not taken, where
// `rotorsens optimize --resume -o DIR/previous.N` can still continue it. Moving history.jsonl
// alone to history.previous.jsonl lost the run before it at the third start, and every start
// replaced the spec and result that the kept history belonged to. A directory whose spec equals
// this one and whose history is empty holds nothing to keep.
void keepPreviousRun(const std::filesystem::path& dir, const Json& spec_json) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool has_history = fs::exists(dir / "history.jsonl") && fs::file_size(dir / "history.jsonl", ec) > 0;
  bool other_spec = false;
  if (fs::exists(dir / "spec.json")) {
    try {
      other_spec = !rotorsens::io::firstDifference(rotorsens::io::readJsonFile((dir / "spec.json").string()), spec_json).empty();
    } catch (const rotorsens::io::SpecError&) {
      other_spec = true;  // unreadable: not this spec, and kept
    }
  }
  if (!has_history && !other_spec) return;
  fs::path kept;
  for (int n = 1;; ++n)
    if (!fs::exists(kept = dir / ("previous." + std::to_string(n)))) break;
  fs::create_directory(kept);
  for (const char* file : {"spec.json", "history.jsonl", "result.json", "convergence.dat", "convergence.gp", "convergence.png"})
    if (fs::exists(dir / file)) fs::rename(dir / file, kept / file);
  std::cout << "starting afresh in " << dir.string() << "; the previous run (its spec.json, history.jsonl and "
            << "result.json) is kept in " << kept.string() << " (rotorsens optimize --resume -o " << dir.string()
            << " continues a recorded run instead)\n";
}

int runOptimize(const Arguments& args) {
  const std::filesystem::path dir = args.output_path.empty() ? "rotorsens-optimize" : args.output_path;
  const std::string history_path = (dir / "history.jsonl").string();
  Json spec_json;
  if (!args.spec_path.empty()) spec_json = rotorsens::io::readJsonFile(args.spec_path);
  else if (args.resume) spec_json = rotorsens::io::readJsonFile((dir / "spec.json").string());
  else spec_json = rotorsens::io::parseJsonText(rotorsens::io::defaultOptimizeSpec(), "the default spec");
  rotorsens::io::OptimizeSpec spec = rotorsens::io::parseOptimizeSpec(spec_json);
  rotorsens::design::DesignEvaluator evaluator(spec.problem);

  // --resume: the recorded evaluations are replayed (no trims, no Floquet) until the optimizer
  // goes beyond them; the history file keeps its lines and grows from there.
  std::vector<Json> kept_lines;
  if (args.resume) {
    if (!std::filesystem::exists(dir / "spec.json") || !std::filesystem::exists(history_path))
      throw rotorsens::io::SpecError({{"-o " + dir.string(), "no spec.json and history.jsonl there",
                                       "the directory of an optimization started by rotorsens optimize"}});
    const std::string difference = rotorsens::io::firstDifference(rotorsens::io::readJsonFile((dir / "spec.json").string()), spec_json);
    if (!difference.empty())
      throw rotorsens::io::SpecError({{difference, "a spec that differs from " + (dir / "spec.json").string() + " at this path",
                                       "the spec the optimization was started with (or no spec: --resume alone reads it)"}});
    int dropped = 0;
    kept_lines = rotorsens::io::readHistoryLines(history_path, &dropped);
    std::vector<rotorsens::design::PointEvaluation> record;
    for (const auto& line : kept_lines) {
      try {
        record.push_back(rotorsens::io::historyLineEvaluation(spec.problem, line));
      } catch (const std::exception& mismatch) {
        throw rotorsens::io::SpecError({{history_path, mismatch.what(), "a history written by this spec's optimization"}});
      }
    }
    std::cout << "resuming " << dir.string() << ": " << record.size() << " recorded evaluation(s) to replay"
              << (dropped ? ", " + std::to_string(dropped) + " unreadable line(s) dropped" : "") << "\n";
    evaluator.replay(std::move(record));
  } else if (std::filesystem::exists(dir / "points.jsonl")) {
    // A study's directory: its spec.json would be replaced by this one, and `sweep --resume` could
    // no longer finish it (exit 0, the study's spec lost). Refused as sweep refuses an optimization's.
    throw rotorsens::io::SpecError({{"-o " + dir.string(), "a directory that holds a study (points.jsonl)",
                                     "another output directory for the optimization"}});
  }
  auto writeKeptLines = [&] {
    std::string text;
    for (const auto& line : kept_lines) text += line.dump() + "\n";
    rotorsens::io::writeFileAtomically(history_path, text);
  };
  // Nothing is written before the initial design has been evaluated: a mode label the model does
  // not have is found there (bad input, exit 2, UnknownModeError below) and left the directory,
  // its spec.json and a history line behind. A resumed run's directory holds its record already.
  std::unique_ptr<std::ofstream> history;
  bool prepared = false;
  auto prepare = [&] {
    if (prepared) return;
    prepared = true;
    if (!args.resume) {
      std::filesystem::create_directories(dir);
      keepPreviousRun(dir, spec_json);
      rotorsens::io::writeFileAtomically((dir / "spec.json").string(), spec_json.dump(2) + "\n");
    }
    writeKeptLines();  // drops a torn tail before anything is appended after it
    history = std::make_unique<std::ofstream>(history_path, std::ios::app);
  };
  if (args.resume) prepare();
  std::cout << "optimizing with " << rotorsens::design::algorithmName(spec.optimizer.algorithm) << ", gradients by "
            << rotorsens::methodName(spec.problem.gradient) << "\n";
  auto result = rotorsens::design::optimize(evaluator, spec.optimizer, [&](const rotorsens::design::HistoryEntry& h) {
    if (!prepared && !h.ok && !evaluator.lastEvaluation().unknown_mode_path.empty()) return;  // thrown after this
    prepare();
    if (!h.replayed) {
      if (h.evaluation <= static_cast<int>(kept_lines.size())) {  // the optimizer left the record early
        kept_lines.resize(h.evaluation - 1);
        history.reset();
        writeKeptLines();
        history = std::make_unique<std::ofstream>(history_path, std::ios::app);
      }
      *history << rotorsens::io::historyLineJson(spec.problem, h).dump() << "\n" << std::flush;  // nothing lost if killed
    }
    std::cout << "  evaluation " << std::setw(3) << h.evaluation << "  objective " << std::setprecision(8)
              << (h.ok ? std::to_string(h.objective) : "failed: " + h.failure) << (h.feasible ? "" : "  (infeasible)")
              << (h.replayed ? "  (replayed)" : "") << "\n" << std::flush;
  });
  prepare();  // (every run evaluates its initial design; this is for safety)
  history.reset();
  int plotted = 0;
  {
    std::ofstream convergence(dir / "convergence.dat", std::ios::trunc);
    for (const auto& h : result.history)
      if (h.ok) {
        convergence << h.evaluation << ' ' << std::setprecision(12) << h.objective << ' ' << (h.feasible ? 1 : 0) << "\n";
        ++plotted;
      }
  }
  // Without a single evaluated design gnuplot has nothing to draw and fails: that said "gnuplot
  // not available" and left an empty convergence.png (a failed initial design).
  if (plotted > 0) {
    plotConvergence(dir);
  } else {
    std::error_code ignored;
    std::filesystem::remove(dir / "convergence.png", ignored);
    std::cerr << "rotorsens: no design was evaluated successfully: no convergence.png\n";
  }
  const auto optimality = rotorsens::design::checkOptimality(spec.problem, result, spec.optimizer.constraint_tolerance);
  rotorsens::design::rejectUnconfirmedConvergence(optimality, result);  // not converged where the check says so
  std::optional<rotorsens::io::ResumedRun> resumed;
  if (args.resume) resumed = rotorsens::io::ResumedRun{evaluator.replayed(), evaluator.replayDiverged()};
  const Json out = rotorsens::io::optimizationResultJson(spec, result, optimality, resumed);
  rotorsens::io::writeFileAtomically((dir / "result.json").string(), out.dump(2) + "\n");
  std::cout << "\n" << (result.success ? "converged" : "NOT converged") << ": " << result.message << " (" << result.status
            << ")\n" << result.evaluations << " evaluations, " << result.trims << " trims, " << result.floquet_analyses
            << " Floquet analyses, " << std::fixed << std::setprecision(1) << result.wall_seconds << " s\n";
  if (result.x.size() > 0) {
    std::cout << (result.feasible ? "optimum" : "least violating design (infeasible)") << ": objective "
              << std::setprecision(8) << result.objective << " at";
    for (size_t i = 0; i < spec.problem.variables.size(); ++i)
      std::cout << " " << spec.problem.variables[i].name << " = " << result.x(i);
    std::cout << "\n";
    if (optimality.available) {
      std::cout << "first-order optimality (KKT): stationarity " << std::scientific << std::setprecision(2)
                << optimality.stationarity << (optimality.first_order_optimal ? " (optimal)" : " (NOT first-order optimal)");
      if (optimality.constraint_violation > spec.optimizer.constraint_tolerance)
        std::cout << ", at a design that violates a constraint by " << optimality.constraint_violation;
      std::cout
                << "\n";
      for (const auto& a : optimality.active)
        std::cout << "  active: " << a.name << ", multiplier " << a.multiplier << "\n";
      std::cout << std::defaultfloat;
    } else {
      std::cout << "first-order optimality not checked: " << optimality.reason << "\n";
    }
    std::cout << "results in " << dir.string() << "/\n";
  }
  return result.success ? kSuccess : kRunFailure;
}

int runCheckGradients(const Arguments& args) {
  rotorsens::io::OptimizeSpec spec = readOptimizeSpec(args);
  rotorsens::design::DesignEvaluator evaluator(spec.problem);
  const rotorsens::Vector x0 = evaluator.initialPoint();
  const auto analytic = evaluator.evaluateWith(x0, spec.problem.gradient, true);
  if (!analytic.ok && !analytic.unknown_mode_path.empty())
    throw rotorsens::design::UnknownModeError(analytic.unknown_mode_path, analytic.failure);
  if (!analytic.ok) throw std::runtime_error("the initial design cannot be evaluated: " + analytic.failure);
  // The chain rule is the check's second reference. Where it cannot be evaluated (refused where a
  // mode's eigenvector range is too large, docs/models.md N-8) the analytic gradient is still
  // checked against the finite differences and written, with the chain rule's column null and why:
  // the run fails (exit 1), but what was computed is kept.
  const auto chain = evaluator.evaluateWith(x0, rotorsens::SensitivityMethod::ChainRule, true);
  if (!chain.ok)
    std::cerr << "rotorsens: the chain rule cannot be evaluated at the initial design (its column is null, and "
                 "every check fails): " << chain.failure << "\n";
  // The functions: objective measure per condition, then the constraints.
  auto values = [&](const rotorsens::design::PointEvaluation& e) {
    std::vector<double> v;
    for (const auto& c : e.conditions) v.push_back(c.measure);
    for (Eigen::Index i = 0; i < e.constraints.size(); ++i) v.push_back(e.constraints(i));
    return v;
  };
  auto gradients = [&](const rotorsens::design::PointEvaluation& e) {
    std::vector<rotorsens::Vector> g;
    for (const auto& c : e.conditions) g.push_back(c.measure_gradient);
    for (Eigen::Index i = 0; i < e.constraints.size(); ++i) g.push_back(e.constraint_gradients.row(i).transpose());
    return g;
  };
  std::vector<std::string> function_names;
  for (size_t c = 0; c < analytic.conditions.size(); ++c)
    function_names.push_back("objective" + (analytic.conditions.size() > 1 ? "@" + spec.problem.conditions[c].name : ""));
  for (const auto& n : analytic.constraint_names) function_names.push_back(n);
  const auto g_analytic = gradients(analytic);
  auto g_chain = g_analytic;
  std::string chain_failure = chain.ok ? "" : chain.failure;
  if (chain.ok && gradients(chain).size() != g_analytic.size()) chain_failure = "the set of constraints changed";
  if (chain_failure.empty()) g_chain = gradients(chain);
  else for (auto& g : g_chain) g.setConstant(NAN);
  const auto f_analytic = values(analytic);
  const int F = static_cast<int>(g_analytic.size()), P = evaluator.dimension();
  // The designs x ± h are trimmed tighter than the spec's trim.tolerance (to what the trim's
  // integration resolves, trim::differencingTrimOptions): a difference divides their residuals by
  // h, and with a tolerance of 1e-3 that was the size of the derivatives, every check passing on
  // a noise floor of that size.
  spec.problem.model->buildForDifferencing();
  // diff[s][i] = the differences of every function at step s along variable i. The steps stay in
  // the design's bounds (the spec guarantees a valid rotor only there: a Lock number of −0.15 was
  // evaluated): central where x ± h fit, else one-sided of second order, (∓3f(x) ± 4f(x ± h) ∓
  // f(x ± 2h))/(2h), towards the side with room, with h halved to fit if x ± 2h does not. A step
  // whose designs cannot be evaluated (e.g. the trim fails beyond the largest trimmable thrust) is
  // recorded with its failure and left out of the best difference; the other steps still count.
  std::vector<std::vector<std::vector<double>>> central(spec.check_steps.size(), std::vector<std::vector<double>>(P));
  std::vector<std::vector<std::string>> step_failure(spec.check_steps.size(), std::vector<std::string>(P));
  std::vector<std::vector<std::string>> step_scheme(spec.check_steps.size(), std::vector<std::string>(P, "central"));
  std::vector<std::vector<double>> step_size(spec.check_steps.size(), std::vector<double>(P, NAN));
  // f(x) for the one-sided differences, evaluated like the perturbed designs (polished trims).
  std::optional<std::vector<double>> f_at_x0;
  std::string f_at_x0_failure;
  for (size_t s = 0; s < spec.check_steps.size(); ++s)
    for (int i = 0; i < P; ++i) {
      const auto& v = spec.problem.variables[i];
      // A fixed variable (lower = upper) has no step within its bounds: none is listed (its sweep
      // and its schemes are empty), and its checks are the chain rule's alone.
      if (v.fixed()) continue;
      double h = spec.check_steps[s] * std::max(std::abs(x0(i)), v.scale);
      const double room_up = v.upper - x0(i), room_down = x0(i) - v.lower;
      int direction = 0;  // 0 central, +1 forward, −1 backward
      if (h > room_up || h > room_down) {
        if (2 * h <= room_up) direction = 1;
        else if (2 * h <= room_down) direction = -1;
        else if (room_up >= room_down) direction = 1, h = room_up / 2;
        else direction = -1, h = room_down / 2;
      }  // h > 0: lower < upper, so the larger room is positive
      step_scheme[s][i] = direction == 0 ? "central" : direction > 0 ? "forward" : "backward";
      step_size[s][i] = h;
      auto leaveOut = [&](const std::string& why) {
        step_failure[s][i] = why;
        central[s][i].assign(F, NAN);
        std::cerr << "rotorsens: finite-difference step " << spec.check_steps[s] << " of " << v.name
                  << " left out: " << why << "\n";
      };
      rotorsens::Vector first = x0, second = x0;
      if (direction == 0) first(i) += h, second(i) -= h;
      else first(i) += direction * h, second(i) += 2 * direction * h;
      const auto a_eval = evaluator.evaluateWith(first, spec.problem.gradient, false);
      const auto b_eval = evaluator.evaluateWith(second, spec.problem.gradient, false);
      auto usable = [&](const rotorsens::design::PointEvaluation& e) {
        return e.ok && values(e).size() == static_cast<size_t>(F);
      };
      if (!usable(a_eval) || !usable(b_eval)) {
        const auto& bad = usable(a_eval) ? b_eval : a_eval;
        std::ostringstream why;
        why << "the design " << v.name << " = " << std::setprecision(10) << (usable(a_eval) ? second(i) : first(i)) << ": "
            << (!bad.ok ? bad.failure : "the set of constraints changed");
        leaveOut(why.str());
        continue;
      }
      const auto a = values(a_eval), b = values(b_eval);
      if (direction == 0) {
        for (int f = 0; f < F; ++f) central[s][i].push_back((a[f] - b[f]) / (2 * h));
        continue;
      }
      if (!f_at_x0 && f_at_x0_failure.empty()) {
        const auto at = evaluator.evaluateWith(x0, spec.problem.gradient, false);
        if (usable(at)) f_at_x0 = values(at);
        else f_at_x0_failure = at.ok ? "the set of constraints changed" : at.failure;
      }
      if (!f_at_x0) {
        leaveOut("the initial design, evaluated for a one-sided difference: " + f_at_x0_failure);
        continue;
      }
      for (int f = 0; f < F; ++f)
        central[s][i].push_back(direction * (-3 * (*f_at_x0)[f] + 4 * a[f] - b[f]) / (2 * h));
    }
  Json rows = Json::array();
  bool all_pass = true;
  std::cout << std::left << std::setw(34) << "function" << std::setw(16) << "variable" << std::right << std::setw(15)
            << rotorsens::methodName(spec.problem.gradient) << std::setw(15) << "chain_rule" << std::setw(15) << "best FD"
            << std::setw(11) << "rel.err FD" << std::setw(11) << "rel.err CR" << "  pass\n"
            << "(relative errors: |difference| × variable scale / largest |derivative × scale| of the function, at least\n"
            << " the finite differences' rounding noise over the tolerance: a zero derivative is checked to that noise)\n";
  for (int f = 0; f < F; ++f) {
    // Errors are measured in the design variables' own units (derivative × scale, the change of
    // the function over a variable's scale) relative to the largest such entry of the function's
    // gradient: a derivative that is tiny beside the others is checked against the gradient's size,
    // not against itself.
    // A fixed variable's scale is no design range (max(|initial|, 1), design_spec.cpp): its entry
    // would set the size the others are checked against (a fixed cg_offset's 71 made a 10% error
    // in the torque offset's derivative pass), so it counts only where every variable is fixed,
    // and it is checked against the larger of that size and its own entry.
    bool all_fixed = true;
    for (const auto& v : spec.problem.variables) all_fixed = all_fixed && v.fixed();
    double gradient_size = 1e-12;
    for (int i = 0; i < P; ++i)
      if (all_fixed || !spec.problem.variables[i].fixed())
        gradient_size = std::max(gradient_size, std::abs(g_analytic[f](i)) * spec.problem.variables[i].scale);
    // A gradient that is zero (or round-off) has no size to be relative to: the floor is the
    // finite differences' own rounding noise at the largest step, accuracy · |f| / step, so that an
    // analytic zero passes when the differences agree with it to that noise. The function is
    // accurate to the integrator's relative tolerance (or the trim's, if larger) of its magnitude,
    // at least 1: the exponents are per rev, of order one, and their noise is relative to |λ|,
    // not to a small decay rate or a constraint near its bound.
    double accuracy = spec.problem.floquet.integrator.relative_tolerance;
    if (spec.base.rotor) {
      // The differenced designs' trims are polished (buildForDifferencing) to this, or met the
      // spec's tolerance if that is tighter.
      const auto trimmed = rotorsens::trim::differencingTrimOptions(spec.base.rotor->trim);
      accuracy = std::max(accuracy, trimmed.polish_tolerance > 0 ? trimmed.polish_tolerance : trimmed.tolerance);
    }
    const double largest_step = *std::max_element(spec.check_steps.begin(), spec.check_steps.end());
    const double noise = accuracy * std::max(std::abs(f_analytic[f]), 1.0) / largest_step;
    gradient_size = std::max(gradient_size, noise / spec.check_tolerance);
    for (int i = 0; i < P; ++i) {
      const double a = g_analytic[f](i), c = g_chain[f](i);
      const double unit = spec.problem.variables[i].scale;
      const double scale =
          (spec.problem.variables[i].fixed() ? std::max(gradient_size, std::abs(a) * unit) : gradient_size) / unit;
      Json sweep = Json::array();
      double best = INFINITY, best_value = NAN;
      for (size_t s = 0; s < spec.check_steps.size() && !spec.problem.variables[i].fixed(); ++s) {
        Json entry = {{"relative_step", spec.check_steps[s]}, {"step", step_size[s][i]}, {"scheme", step_scheme[s][i]}};
        if (!step_failure[s][i].empty()) {
          entry["finite_difference"] = nullptr;
          entry["relative_error"] = nullptr;
          entry["failure"] = step_failure[s][i];
          sweep.push_back(entry);
          continue;
        }
        const double d = central[s][i][f];
        const double error = std::abs(d - a) / scale;
        entry["finite_difference"] = d;
        entry["relative_error"] = error;
        sweep.push_back(entry);
        if (error < best) best = error, best_value = d;
      }
      const double chain_error = std::abs(c - a) / scale;
      // A fixed variable (lower = upper) has no room for a difference within its bounds, where the
      // spec guarantees a valid model: its derivative is checked against the chain rule alone.
      const bool fixed = spec.problem.variables[i].fixed();
      const bool pass = (fixed || best <= spec.check_tolerance) && chain_error <= spec.check_tolerance;
      all_pass = all_pass && pass;
      Json row = {{"function", function_names[f]}, {"variable", spec.problem.variables[i].name}, {"analytic", a},
                  {"chain_rule", c}, {"best_finite_difference", best_value}, {"relative_error_fd", best},
                  {"relative_error_chain_rule", chain_error}, {"pass", pass}, {"sweep", sweep}};
      if (fixed) row["fixed"] = true;
      rows.push_back(row);
      std::cout << std::left << std::setw(34) << function_names[f].substr(0, 33) << std::setw(16)
                << spec.problem.variables[i].name << std::right << std::scientific << std::setprecision(6) << std::setw(15)
                << a << std::setw(15) << c;
      if (fixed) std::cout << std::setw(15) << "fixed" << std::setw(11) << "-";
      else std::cout << std::setw(15) << best_value << std::setprecision(1) << std::setw(11) << best;
      std::cout << std::setprecision(1) << std::setw(11) << chain_error << "  " << (pass ? "ok" : "FAIL") << "\n";
    }
  }
  // Which difference each variable's steps took (one-sided near a bound: the row's sweep says per step).
  Json schemes = Json::array();
  for (int i = 0; i < P; ++i) {
    Json per_step = Json::array();
    std::ostringstream one_sided;
    for (size_t s = 0; s < spec.check_steps.size() && !spec.problem.variables[i].fixed(); ++s) {
      per_step.push_back({{"relative_step", spec.check_steps[s]}, {"step", step_size[s][i]}, {"scheme", step_scheme[s][i]}});
      if (step_scheme[s][i] != "central")
        one_sided << (one_sided.tellp() > 0 ? ", " : "") << spec.check_steps[s] << " " << step_scheme[s][i]
                  << (step_size[s][i] < spec.check_steps[s] * std::max(std::abs(x0(i)), spec.problem.variables[i].scale)
                          ? " (h halved to fit)" : "");
    }
    schemes.push_back({{"variable", spec.problem.variables[i].name}, {"steps", per_step}});
    if (spec.problem.variables[i].fixed())
      std::cout << spec.problem.variables[i].name << " is fixed (lower = upper = " << std::setprecision(6)
                << std::defaultfloat << x0(i) << "): no finite difference fits within its bounds, so its "
                << "derivatives are checked against the chain rule alone\n";
    else if (one_sided.tellp() > 0)
      std::cout << spec.problem.variables[i].name << " = " << std::setprecision(6) << std::defaultfloat << x0(i)
                << " lies within a step of its bounds [" << spec.problem.variables[i].lower << ", "
                << spec.problem.variables[i].upper << "]: one-sided second-order differences at relative steps "
                << one_sided.str() << " (central at the others)\n";
  }
  Json out = {{"rotorsens", rotorsens::io::programJson("check-gradients")},
              {"method", rotorsens::methodName(spec.problem.gradient)},
              {"schemes", schemes},
              {"tolerance", spec.check_tolerance},
              {"design", designJson(spec.problem, x0)},
              {"pass", all_pass},
              {"checks", rows}};
  if (!chain_failure.empty()) out["chain_rule_failure"] = chain_failure;
  if (!args.output_path.empty()) rotorsens::io::writeFileAtomically(args.output_path, out.dump(2) + "\n");
  std::cout << (all_pass ? "all gradient checks passed" : "GRADIENT CHECK FAILED") << "\n";
  return all_pass ? kSuccess : kRunFailure;
}

// Ctrl-C / SIGTERM during a sweep: finish the points already running, then write what is done.
// A second signal kills at once (the default action is restored); the journal is still valid.
std::atomic<bool> g_stop_requested{false};
extern "C" void requestStop(int signal) {
  g_stop_requested = true;
  std::signal(signal, SIG_DFL);
}

std::string minutesAndSeconds(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  std::ostringstream out;
  out << s / 60 << ":" << std::setw(2) << std::setfill('0') << s % 60;
  return out.str();
}

std::string pickContourMode(const Json& summary, const std::string& wanted) {
  std::string first, listed;
  for (const auto& t : summary.at("tracks")) {
    const std::string label = t.at("label").get<std::string>();
    if (label == wanted) return label;
    if (listed.find("'" + label + "'") == std::string::npos) listed += (listed.empty() ? "'" : ", '") + label + "'";
    if (first.empty() || (wanted.empty() && label == "lag")) first = label;
  }
  if (!wanted.empty())
    throw rotorsens::io::SpecError({{"--mode " + wanted, "no track with this label", "one of " + listed}});
  return first;
}

int runSweep(const Arguments& args) {
  rotorsens::io::SweepStudyOptions options;
  if (!args.output_path.empty()) options.directory = args.output_path;
  options.resume = args.resume;
  options.threads = args.threads;
  options.plot_mode = args.mode_label;
  Json spec;
  if (!args.spec_path.empty()) spec = rotorsens::io::readJsonFile(args.spec_path);
  else if (args.resume) spec = rotorsens::io::readJsonFile((std::filesystem::path(options.directory) / "spec.json").string());
  else throw rotorsens::io::SpecError({{"", "no spec", "a spec file: rotorsens sweep SPEC.json [-o DIR]"}});
  const bool terminal = ::isatty(STDERR_FILENO);
  const auto start = std::chrono::steady_clock::now();
  int done_now = 0;  // points finished in this run (the rate behind "time left")
  auto progress = [&](int done, int total, int failed, const rotorsens::study::SweepPointResult& point) {
    ++done_now;
    if (!point.ok) {
      if (terminal) std::cerr << "\n";
      std::cerr << "rotorsens: point " << point.index << " failed: " << point.failure << "\n";
    }
    // A method that failed at a point that was otherwise analysed leaves its derivatives empty in
    // points.csv (its error only in points.jsonl): say so, as `analyze` does.
    for (const auto& method : point.methods)
      if (point.ok && !method.ok) {
        if (terminal) std::cerr << "\n";
        std::cerr << "rotorsens: point " << point.index << ": " << rotorsens::methodName(method.method)
                  << " failed (its derivatives are empty there): " << method.error << "\n";
      }
    if (!terminal) return;  // quiet when not a terminal
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double left = elapsed / done_now * (total - done);
    const int width = 30, filled = total ? width * done / total : width;
    std::cerr << "\r  " << done << "/" << total << " points [" << std::string(filled, '#')
              << std::string(width - filled, '.') << "] " << failed << " failed, elapsed " << minutesAndSeconds(elapsed)
              << ", left ~" << minutesAndSeconds(left) << "   " << std::flush;
  };
  g_stop_requested = false;
  std::signal(SIGINT, requestStop);
  std::signal(SIGTERM, requestStop);
  const auto outcome = rotorsens::io::runSweepStudy(spec, options, progress, &g_stop_requested);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (terminal && outcome.finished_now > 0) std::cerr << "\n";

  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.resume)
    std::cout << "resumed: " << outcome.resumed << " points were already done"
              << (outcome.dropped_journal_lines ? ", " + std::to_string(outcome.dropped_journal_lines) + " torn journal line(s) dropped" : "")
              << "\n";
  std::cout << outcome.finished << " of " << outcome.points << " points done (" << outcome.finished_now << " in this run, "
            << std::fixed << std::setprecision(1) << elapsed << " s), " << outcome.failed << " failed, "
            << outcome.locked_regions << " frequency-locked region(s); results in " << options.directory << "/\n";
  for (const auto& note : outcome.common_notes) std::cerr << "rotorsens: note (at every point): " << note << "\n";
  if (outcome.floquet_note_points > 0)
    std::cerr << "rotorsens: note: the Floquet analysis has notes at " << outcome.floquet_note_points
              << " point(s) (floquet_notes in points.jsonl and sweep.json); the first, at point "
              << outcome.first_floquet_note_point << ": " << outcome.first_floquet_note << "\n";
  if (!outcome.complete) {
    std::cerr << "rotorsens: the sweep was interrupted; finish it with: rotorsens sweep --resume -o " << options.directory << "\n";
    return kRunFailure;
  }
  if (outcome.failed == outcome.points) {
    std::cerr << "rotorsens: no point of the study could be analysed (the reasons are in " << options.directory
              << "/points.csv)\n";
    return kRunFailure;
  }
  try {
    rotorsens::io::PlotOptions plot;
    plot.directory = (std::filesystem::path(options.directory) / "plots").string();
    plot.contour_mode = pickContourMode(outcome.summary, args.mode_label);
    for (const auto& png : rotorsens::io::plotSweep(outcome.summary, plot)) std::cout << "  " << png << "\n";
  } catch (const std::exception& no_plots) {
    std::cerr << "rotorsens: no figures: " << no_plots.what() << "\n";  // the study itself is complete
  }
  return kSuccess;
}

int runPlot(const Arguments& args) {
  if (args.spec_path.empty())
    throw rotorsens::io::SpecError({{"", "no result", "a sweep result: rotorsens plot DIR/sweep.json"}});
  std::filesystem::path result = args.spec_path;
  if (std::filesystem::is_directory(result)) result /= "sweep.json";
  // A study interrupted before it finished has its journal but no sweep.json yet: say how to finish it.
  if (!std::filesystem::exists(result) && std::filesystem::exists(result.parent_path() / "points.jsonl"))
    throw rotorsens::io::SpecError({{"", "no " + result.string() + ": the study there did not finish",
                                     "a finished study: rotorsens sweep --resume -o " + result.parent_path().string() +
                                         " completes it and writes sweep.json"}});
  const Json summary = rotorsens::io::readJsonFile(result.string());
  Json optimum;
  rotorsens::io::PlotOptions plot;
  plot.directory = args.output_path.empty() ? (result.parent_path() / "plots").string() : args.output_path;
  if (!args.optimum_path.empty()) {
    optimum = rotorsens::io::readJsonFile(args.optimum_path);
    plot.optimum = &optimum;
  }
  if (!summary.is_object() || !summary.contains("tracks"))
    throw rotorsens::io::SpecError({{"", "a JSON document without \"tracks\"", "a sweep.json written by rotorsens sweep"}});
  // A document with "tracks" but not of the study's shape (a track that is no object, a label that
  // is no string) threw the JSON library's type error: "run failed: [json.exception.type_error.304]
  // cannot use at() with number", exit 1. It is a result that is not a sweep.json: bad input.
  try {
    plot.contour_mode = pickContourMode(summary, args.mode_label);
    for (const auto& png : rotorsens::io::plotSweep(summary, plot)) std::cout << png << "\n";
  } catch (const Json::exception& malformed) {
    throw rotorsens::io::SpecError({{"", "'" + result.string() + "', a JSON document not of a study's shape (" +
                                             malformed.what() + ")",
                                     "a sweep.json written by rotorsens sweep"}});
  }
  return kSuccess;
}

// The spec a message is about: the file given, else the one `--resume` reads from the directory.
std::string specLabel(const Arguments& args) {
  if (!args.spec_path.empty()) return args.spec_path;
  if (args.resume && (args.command == "optimize" || args.command == "sweep")) {
    const std::string dir = !args.output_path.empty() ? args.output_path
                            : args.command == "optimize" ? "rotorsens-optimize"
                                                         : rotorsens::io::SweepStudyOptions().directory;
    return (std::filesystem::path(dir) / "spec.json").string();
  }
  return "default spec";
}

}  // namespace

int main(int argc, char** argv) {
  rotorsens::retainFreedMemory();  // many analyses per run: keep their memory (allocator_tuning.hpp)
  Arguments args;
  std::string error;
  if (!parseArguments(argc, argv, &args, &error)) {
    std::cerr << "rotorsens: " << error << "\n\n" << kUsage;
    return kBadInput;
  }
  if (args.command == "help" || args.command == "--help" || args.command == "-h" ||
      (args.help && isCommand(args.command))) {
    std::cout << kUsage;
    return kSuccess;
  }
  if (const std::string wrong = inapplicableOption(args); !wrong.empty()) {
    std::cerr << "rotorsens: " << wrong << "\n";
    return kBadInput;
  }
  try {
    checkOutputPath(args);
    if (args.command == "analyze") return runAnalyze(args);
    if (args.command == "trim") return runTrim(args);
    if (args.command == "optimize") return runOptimize(args);
    if (args.command == "check-gradients") return runCheckGradients(args);
    if (args.command == "sweep") return runSweep(args);
    if (args.command == "plot") return runPlot(args);
    std::cerr << "rotorsens: unknown command '" << args.command << "'\n\n" << kUsage;
    return kBadInput;
  } catch (const rotorsens::io::SpecError& bad) {
    std::cerr << "rotorsens: " << specLabel(args) << ": "
              << bad.what() << "\n";
    return kBadInput;
  } catch (const rotorsens::UnknownParameterError& bad) {
    std::cerr << "rotorsens: " << bad.what() << "\n";
    return kBadInput;
  } catch (const rotorsens::design::UnknownModeError& bad) {
    std::cerr << "rotorsens: " << specLabel(args) << ": " << bad.path
              << ": " << bad.what() << "\n";
    return kBadInput;
  } catch (const std::exception& failure) {
    std::cerr << "rotorsens: run failed: " << failure.what() << "\n";
    return kRunFailure;
  }
}
