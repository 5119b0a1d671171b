// Spec validation at the edge: every problem named by its JSON path, all at once.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <sys/stat.h>
#include <unistd.h>

#include "rotorsens/damping_ratio.hpp"
#include "rotorsens/io/atomic_file.hpp"
#include "rotorsens/io/design_spec.hpp"
#include "rotorsens/io/result_json.hpp"
#include "rotorsens/io/spec.hpp"
#include "rotorsens/io/sweep_spec.hpp"

namespace rotorsens::io {
namespace {

std::vector<SpecIssue> issuesOf(const std::string& text) {
  try {
    parseAnalyzeSpec(parseJsonText(text, "test"));
  } catch (const SpecError& error) {
    return error.issues();
  }
  return {};
}

bool hasIssue(const std::vector<SpecIssue>& issues, const std::string& path, const std::string& fragment) {
  for (const auto& issue : issues)
    if (issue.path == path && (issue.expected + issue.found).find(fragment) != std::string::npos) return true;
  return false;
}

TEST(Spec, DefaultAndPaperSpecsAreValid) {
  const AnalyzeSpec spec = parseAnalyzeSpec(parseJsonText(defaultAnalyzeSpec(), "default"));
  EXPECT_EQ(spec.model_type, "rotor_body_hover");
  EXPECT_EQ(spec.request.methods.size(), 3u);
  EXPECT_DOUBLE_EQ(spec.system->parameter("lock_number"), 5.0);
}

TEST(Spec, ParameterValuesReachTheModel) {
  const AnalyzeSpec spec = parseAnalyzeSpec(parseJsonText(
      R"({"model": {"type": "flapping_blade", "parameters": {"advance_ratio": 0.17, "k_beta": 0.3}},
          "sensitivity": {"parameters": "all", "methods": ["chain_rule"]}})", "t"));
  EXPECT_DOUBLE_EQ(spec.system->parameter("advance_ratio"), 0.17);
  EXPECT_DOUBLE_EQ(spec.system->parameter("k_beta"), 0.3);
  EXPECT_DOUBLE_EQ(spec.system->parameter("lock_number"), 6.0);  // default kept
  EXPECT_EQ(spec.request.parameters.size(), 3u);
}

TEST(Spec, EveryProblemIsListedWithItsPath) {
  const auto issues = issuesOf(R"({
    "model": {"type": "flapping_blade", "parameters": {"lock_numbr": 6, "k_beta": "big", "advance_ratio": -0.1}},
    "floquet": {"azimuth_steps": 3, "integrator": {"relative_tolerance": 0}},
    "sensitivity": {"parameters": ["lock_number", "gamma"], "methods": ["ajoint"]},
    "extra": 1})");
  EXPECT_TRUE(hasIssue(issues, "/model/parameters/lock_numbr", "did you mean \"lock_number\""));
  EXPECT_TRUE(hasIssue(issues, "/model/parameters/k_beta", "a number"));
  EXPECT_TRUE(hasIssue(issues, "/model/parameters/advance_ratio", "in [0, 1]"));
  EXPECT_TRUE(hasIssue(issues, "/floquet/azimuth_steps", "an integer in [8"));
  EXPECT_TRUE(hasIssue(issues, "/floquet/integrator/relative_tolerance", "a number in"));
  EXPECT_TRUE(hasIssue(issues, "/sensitivity/parameters/1", "\"gamma\""));
  EXPECT_TRUE(hasIssue(issues, "/sensitivity/methods/0", "did you mean \"adjoint\""));
  EXPECT_TRUE(hasIssue(issues, "/extra", "no such key"));
  EXPECT_EQ(issues.size(), 8u);
}

TEST(Spec, TheBladeCountIsAWholeNumber) {
  const auto issues = issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"number_of_blades": 2.5}}})");
  EXPECT_TRUE(hasIssue(issues, "/model/parameters/number_of_blades", "an integer"));
  EXPECT_TRUE(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"number_of_blades": 3}}})").empty());
}

// The shaft angle enters only through λ = μ tan α (FF-23): 3.0 rad used to trim silently as
// 3.0 − π = −0.14 rad, and π/2 reached CVODES with an infinite inflow (exit 1, no name).
TEST(Spec, AShaftAngleBeyondAQuarterTurnIsNamed) {
  for (const char* angle : {"3.0", "1.5707963267948966", "-1.6", "100"}) {
    const auto issues = issuesOf(std::string(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"shaft_angle": )") +
                                 angle + "}}}");
    EXPECT_TRUE(hasIssue(issues, "/model/parameters/shaft_angle", "a number in (-1.5708, 1.5708)")) << angle;
  }
  EXPECT_TRUE(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"shaft_angle": -1.2}}})").empty());
  EXPECT_TRUE(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor", "parameters": {"shaft_angle": 0.1}}})").empty());
}

TEST(Spec, ParametersWithoutAnyMethodAreNamed) {
  const auto issues = issuesOf(R"({"model": {"type": "flapping_blade"},
    "sensitivity": {"parameters": ["lock_number"], "methods": []}})");
  EXPECT_TRUE(hasIssue(issues, "/sensitivity/methods", "at least one of"));
}

// The lift is integrated over [root_cutout, tip_loss]: a cutout at or beyond the tip loss is a
// bad spec, named like a cutout inboard of the hinge (it used to reach the trim and fail there).
TEST(Spec, ARootCutoutOutboardOfTheTipLossIsNamed) {
  const auto issues = issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor",
    "parameters": {"tip_loss": 0.3, "root_cutout": 0.4, "hinge_offset": 0.1}}})");
  EXPECT_TRUE(hasIssue(issues, "/model/parameters/root_cutout", "a root cutout < tip_loss"));
  EXPECT_EQ(issues.size(), 1u);
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor",
    "parameters": {"tip_loss": 0.3, "root_cutout": 0.3, "hinge_offset": 0.1}}})"), "/model/parameters/root_cutout", "tip_loss"));
  EXPECT_TRUE(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor",
    "parameters": {"tip_loss": 0.5, "root_cutout": 0.4, "hinge_offset": 0.1}}})").empty());
}

template <class Parse>
std::vector<SpecIssue> issuesOfParsing(Parse parse, const std::string& text) {
  try {
    parse(parseJsonText(text, "test"));
  } catch (const SpecError& error) {
    return error.issues();
  }
  return {};
}

// A sweep evaluates every one of its points: a span layout that is valid at the spec's base values
// but not at every point is bad input (exit 2) before any trim, not a failed point partway through.
TEST(Spec, ASpanLayoutInvalidAtASweepPointIsNamed) {
  // (The design box: Spec.EveryDesignListIsTypedAndTheWholeDesignSpaceIsAValidRotor, test_design.)
  auto sweep = [](const Json& json) { parseSweepSpec(json); };
  const std::string rotor = R"("model": {"type": "flap_lag_torsion_rotor", "parameters": {"root_cutout": 0.2, "tip_loss": 0.9}})";
  // A sweep names its first invalid point and how many there are.
  const auto swept = issuesOfParsing(sweep, "{" + rotor + R"(, "sweep": {"parameters": [
      {"name": "tip_loss", "values": [0.97, 0.15, 0.5, 0.1]}]}})");
  ASSERT_EQ(swept.size(), 1u);
  EXPECT_TRUE(hasIssue(swept, "/sweep/parameters", "2 point(s)"));
  EXPECT_TRUE(hasIssue(swept, "/sweep/parameters", "point 1 (tip_loss = 0.15)"));
  EXPECT_TRUE(issuesOfParsing(sweep, "{" + rotor + R"(, "sweep": {"parameters": [
      {"name": "tip_loss", "values": [0.97, 0.5]}]}})").empty());
}

// A truncated key gets a did-you-mean like a misspelt one; the description must be text.
TEST(Spec, TruncatedKeysGetADidYouMeanAndTheDescriptionIsText) {
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "flapping_blade"}, "floquet": {"integrator": {"relative_tol": 1e-8}}})"),
                       "/floquet/integrator/relative_tol", "did you mean \"relative_tolerance\""));
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "flap_lag_torsion_rotor"}, "trim": {"max_iter": 3}})"),
                       "/trim/max_iter", "did you mean \"max_iterations\""));
  EXPECT_EQ(didYouMean("abs", {"absolute_tolerance"}), "");  // too short to be a truncation
  EXPECT_TRUE(hasIssue(issuesOf(R"({"description": 5, "model": {"type": "flapping_blade"}})"), "/description", "a string"));
  EXPECT_TRUE(issuesOf(R"({"description": "text", "model": {"type": "flapping_blade"}})").empty());
}

// A design variable's bounds 2e308 apart overflowed their width, the default scale (the
// optimizer's unit), to infinity: every design the optimizer asked for was NaN and failed in
// CVODES (CV_FIRST_RHSFUNC_ERR, exit 1). A missing bound is one issue, not also "upper >= lower"
// against the fallback 0.
TEST(Spec, ADesignVariablesBoundsHaveAFiniteWidth) {
  auto optimize = [](const Json& json) { parseOptimizeSpec(json); };
  const std::string model = R"("model": {"type": "constant_oscillators"}, "design": {"variables": )";
  const auto wide = issuesOfParsing(optimize, "{" + model + R"([{"name": "coupling", "lower": -1e308, "upper": 1e308, "initial": 0}], "objective": {"mode": "oscillator 1"}}})");
  ASSERT_EQ(wide.size(), 1u);
  EXPECT_TRUE(hasIssue(wide, "/design/variables/0/upper", "a finite number"));
  EXPECT_TRUE(issuesOfParsing(optimize, "{" + model + R"([{"name": "coupling", "lower": -1e307, "upper": 1e307, "initial": 0}], "objective": {"mode": "oscillator 1"}}})").empty());
  const auto missing = issuesOfParsing(optimize, "{" + model + R"([{"name": "damping_1", "lower": 0.01, "initial": 0.05}], "objective": {"mode": "oscillator 1"}}})");
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_TRUE(hasIssue(missing, "/design/variables/0/upper", "a number"));
}

TEST(Spec, UnknownModelAndMissingModel) {
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "flaping_blade"}})"), "/model/type",
                       "did you mean \"flapping_blade\""));
  EXPECT_TRUE(hasIssue(issuesOf(R"({"floquet": {}})"), "/model", "an object"));
  EXPECT_TRUE(hasIssue(issuesOf(R"([1, 2])"), "", "a JSON object"));
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "rotor_body_hover", "parameters": {"roll_inertia": 0}}})"),
                       "/model/parameters/roll_inertia", "> 0"));
}

TEST(Spec, SyntaxErrorIsASpecError) {
  EXPECT_THROW(parseJsonText("{\"model\": ", "broken.json"), SpecError);
  EXPECT_THROW(readJsonFile("/nonexistent/spec.json"), SpecError);
  // A directory reads as an empty stream: it was "not valid JSON (unexpected end of input)".
  try {
    readJsonFile(testing::TempDir());
    ADD_FAILURE() << "a directory was read as a spec";
  } catch (const SpecError& error) {
    EXPECT_NE(error.issues().front().found.find("which is a directory"), std::string::npos) << error.what();
  }
  // Found by the fuzzer: a number beyond double range is a bad spec, not a crash.
  EXPECT_THROW(parseJsonText(R"({"model": {"parameters": {"pretwist": -0.039269E081698724}}})", "overflow"), SpecError);
}

// A value nested 200 000 levels deep (of a known key, of an unknown one, or the whole spec) is a
// problem like any other: describing it with Json::dump recursed once per level and overflowed the
// stack (SIGSEGV, exit 139, from 70 000 levels).
TEST(Spec, ADeeplyNestedValueIsDescribedNotACrash) {
  const int depth = 200000;
  const std::string nested = std::string(depth, '[') + std::string(depth, ']');
  const auto known = issuesOf(R"({"model": {"type": "flapping_blade", "parameters": {"lock_number": )" + nested + "}}}");
  ASSERT_EQ(known.size(), 1u);
  EXPECT_EQ(known[0].path, "/model/parameters/lock_number");
  EXPECT_EQ(known[0].found.size(), 60u);  // cut at 60 characters, as any long value
  EXPECT_EQ(known[0].found.substr(0, 32), std::string(32, '['));
  EXPECT_TRUE(hasIssue(issuesOf(R"({"model": {"type": "flapping_blade"}, "extra": {"a": )" + nested + "}}"), "/extra", "no such key"));
  EXPECT_TRUE(hasIssue(issuesOf(nested), "", "a JSON object"));
  // Short values are written as before (the JSON text, cut at 60 characters).
  EXPECT_EQ(describeValue(Json::parse(R"({"x": [1, "a", null, {"y": true}]})")), R"({"x":[1,"a",null,{"y":true}]})");
  EXPECT_EQ(describeValue(Json(std::vector<int>(40, 7))), "[7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,7,...");
}

// A repeated key is not a JSON syntax error, and the JSON library keeps the last value: the spec
// below ran with γ = 12 and exit 0. Every repetition is a problem at its own path.
TEST(Spec, ARepeatedKeyIsReportedAtItsPathNotSilentlyReplaced) {
  const std::string text = R"({"model": {"type": "flapping_blade",
                                          "parameters": {"lock_number": 6, "k_beta": 0.2, "lock_number": 12}},
                                "sweep": {"parameters": [{"name": "k_beta", "values": [0.1]},
                                                         {"name": "advance_ratio", "from": 0, "name": "lock_number"}]},
                                "floquet": {}, "floquet": {"azimuth_steps": 64}})";
  try {
    parseJsonText(text, "repeated.json");
    FAIL() << "a spec with repeated keys was accepted";
  } catch (const SpecError& error) {
    ASSERT_EQ(error.issues().size(), 3u) << error.what();
    EXPECT_EQ(error.issues()[0].path, "/model/parameters/lock_number");
    EXPECT_EQ(error.issues()[1].path, "/sweep/parameters/1/name");
    EXPECT_EQ(error.issues()[2].path, "/floquet");
    EXPECT_NE(std::string(error.what()).find("a second time"), std::string::npos) << error.what();
  }
  // The same key in different objects, and arrays of objects, are fine and parse as without the check.
  const std::string fine = R"({"a": {"x": 1, "y": [{"x": 2}, {"x": 3}, [4, {"x": 5}]]}, "x": {"a": null}})";
  EXPECT_EQ(parseJsonText(fine, "fine.json"), Json::parse(fine));
}

// dU/dp asked for where no method gives it: the chain rule gives dλ/dp alone (its result had an
// empty d_eigenvector {} and no word why); without parameters no method runs at all.
TEST(Spec, EigenvectorDerivativesNeedAMethodThatGivesThem) {
  const std::string model = R"({"model": {"type": "flapping_blade"}, )";
  auto issues = issuesOf(model + R"("sensitivity": {"parameters": ["lock_number"], "methods": ["chain_rule"], "eigenvectors": true}})");
  EXPECT_TRUE(hasIssue(issues, "/sensitivity/eigenvectors", "the chain rule gives no eigenvector derivatives"));
  EXPECT_EQ(issues.size(), 1u);
  issues = issuesOf(model + R"("sensitivity": {"eigenvectors": true}})");
  EXPECT_TRUE(hasIssue(issues, "/sensitivity/eigenvectors", "needs parameters"));
  EXPECT_EQ(issues.size(), 1u);
  // a method that gives them, beside the chain rule or alone; U(ψ) alone needs no method
  for (const char* methods : {R"(["adjoint", "chain_rule"])", R"(["chain_rule", "finite_difference"])", R"(["adjoint"])"})
    EXPECT_TRUE(issuesOf(model + R"("sensitivity": {"parameters": ["lock_number"], "methods": )" + methods +
                         R"(, "eigenvectors": true}})").empty()) << methods;
  EXPECT_TRUE(issuesOf(model + R"("sensitivity": {"parameters": ["lock_number"], "methods": ["chain_rule"]},
                                  "output": {"eigenvectors": true}})").empty());
}

// The free body of the hover rotor-body has two zero roots (no stiffness on the body rates):
// their exponents are round-off, 1.4e-16 or 0, and the damping ratio written was −1, +1 or null
// by its sign. A root within the integration's accuracy of zero has none: null. Every other
// mode keeps −Re λ/|λ|, the closed form ζ for the constant oscillators (O-1).
// A result is renamed over its file: over a FIFO or a device (root's `-o /dev/null`) that replaced
// the node by a regular file, and over a symbolic link the link itself, the file it named left stale.
TEST(AtomicFile, NeverReplacesWhatIsNotARegularFileAndWritesThroughALink) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rotorsens_test_atomic_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(writeFileAtomically(fifo.string(), "{}\n"), std::runtime_error);
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
  std::ofstream(dir / "target.json") << "old\n";
  fs::create_symlink(dir / "target.json", dir / "link.json");
  writeFileAtomically((dir / "link.json").string(), "new\n");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link.json")));
  std::ifstream in(dir / "target.json");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "new");
  // A link to a file that does not exist yet (relative, from the link's directory): the file is
  // created and the link kept (it was replaced by a regular file).
  fs::create_symlink("later.json", dir / "dangling.json");
  writeFileAtomically((dir / "dangling.json").string(), "first\n");
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "dangling.json")));
  std::ifstream later(dir / "later.json");
  std::getline(later, line);
  EXPECT_EQ(line, "first");
  fs::remove_all(dir);
}

TEST(ResultJson, ARootThatIsZeroToTheIntegrationsAccuracyHasNoDampingRatio) {
  AnalyzeSpec spec = parseAnalyzeSpec(parseJsonText(defaultAnalyzeSpec(), "default"));
  spec.request.parameters.clear();
  const AnalysisReport report = runAnalysis(*spec.system, spec.request);
  const Json result = analysisResultJson(spec.model_type, *spec.system, report, spec.request, false);
  int zero_roots = 0;
  for (size_t k = 0; k < report.floquet.modes.size(); ++k) {
    const Complex lambda = report.floquet.modes[k].exponent;
    const Json& ratio = result["modes"][k]["damping_ratio"];
    // rtol 1e-12 times the exponent scale (1.3 per rev), κ_k ≈ 4 and ‖Φ(T)‖/|Λ_k|: 4e-11 for the
    // zero roots, 1.3e-10 at most; far below every physical root, far above the zero ones' round-off
    const double resolution = exponentResolution(report.floquet, static_cast<int>(k));
    if (std::abs(lambda) < 1e-10) {
      ++zero_roots;
      EXPECT_GT(resolution, 1e-12) << k;
      EXPECT_LT(resolution, 1e-10) << k;
      EXPECT_TRUE(ratio.is_null()) << k << " " << lambda << " " << ratio;
      EXPECT_EQ(result["modes"][k]["label"].get<std::string>().rfind("body", 0), 0u);
    } else {
      EXPECT_LT(resolution, 1e-8 * std::abs(lambda)) << k;
      ASSERT_TRUE(ratio.is_number()) << k;
      EXPECT_DOUBLE_EQ(ratio.get<double>(), -lambda.real() / std::abs(lambda)) << k;
    }
  }
  EXPECT_EQ(zero_roots, 2);

  AnalyzeSpec oscillators = parseAnalyzeSpec(parseJsonText(R"({"model": {"type": "constant_oscillators"}})", "t"));
  const AnalysisReport closed = runAnalysis(*oscillators.system, oscillators.request);
  for (size_t k = 0; k < closed.floquet.modes.size(); ++k) {
    const double zeta = closed.floquet.modes[k].label == "oscillator 1" ? 0.05 : 0.1;
    EXPECT_NEAR(dampingRatio(closed.floquet, static_cast<int>(k)), zeta, 1e-10) << k;
  }
}

// A heavily damped root that the segments resolve (N-7) is not zero: the hover blade at γ = 50,
// k_β = 0.21 has the real roots −γ/16 ± √(γ²/256 − 1 − k_β) = −0.2 and −6.05 (Λ = 3e-17 beside
// 0.28), both exactly, and damping ratio 1. The resolution took ‖Φ(T)‖/|Λ_k| ≈ 1e16 of one
// unsegmented pass and called −6.05 zero to the integration's accuracy: null.
TEST(ResultJson, AHeavilyDampedRootResolvedBySegmentsHasItsDampingRatio) {
  AnalyzeSpec spec = parseAnalyzeSpec(parseJsonText(
      R"({"model": {"type": "flapping_blade", "parameters": {"lock_number": 50, "k_beta": 0.21, "advance_ratio": 0}}})",
      "t"));
  const AnalysisReport report = runAnalysis(*spec.system, spec.request);
  ASSERT_GT(report.floquet.diagnostics.segments, 1);
  const Json result = analysisResultJson(spec.model_type, *spec.system, report, spec.request, false);
  const double root = std::sqrt(50.0 * 50.0 / 256.0 - 1.21);
  const double exact[2] = {-50.0 / 16.0 + root, -50.0 / 16.0 - root};
  ASSERT_EQ(report.floquet.modes.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const Complex lambda = report.floquet.modes[k].exponent;
    const double nearest = std::abs(lambda - exact[0]) < std::abs(lambda - exact[1]) ? exact[0] : exact[1];
    EXPECT_NEAR(std::abs(lambda - nearest), 0.0, 1e-9) << k << " " << lambda;
    EXPECT_LT(exponentResolution(report.floquet, k), 1e-8 * std::abs(lambda)) << k;
    EXPECT_NEAR(dampingRatio(report.floquet, k), 1.0, 1e-12) << k;
    ASSERT_TRUE(result["modes"][k]["damping_ratio"].is_number()) << k;
  }
  EXPECT_NE(std::abs(report.floquet.modes[0].exponent - report.floquet.modes[1].exponent), 0.0);
}

// A failed trim has no system, but its result still names the model it ran: the rotor's
// parameters as the spec gave them (C_T = 0.05 does not trim), its hinge sequence and states.
TEST(ResultJson, AFailedTrimsResultNamesTheModelAndItsParameters) {
  const AnalyzeSpec spec = parseAnalyzeSpec(parseJsonText(R"({"model": {"type": "flap_lag_torsion_rotor",
      "parameters": {"thrust_coefficient": 0.05, "hinge_sequence": "flap_lag_pitch"}}, "trim": {"max_iterations": 3}})", "t"));
  const trim::TrimResult trim = trim::trimRotor(spec.rotor->parameters, spec.rotor->trim);
  ASSERT_FALSE(trim.converged);
  const Json result = trimRunJson("analyze", spec.rotor->parameters, trim, spec.rotor->trim);
  EXPECT_EQ(result["rotorsens"]["command"], "analyze");
  EXPECT_EQ(result["model"]["type"], kRotorModel);
  EXPECT_EQ(result["model"]["parameters"]["thrust_coefficient"].get<double>(), 0.05);
  EXPECT_EQ(result["model"]["parameters"]["lock_number"].get<double>(), spec.rotor->parameters.lock_number);
  EXPECT_EQ(result["model"]["parameters"].size(), trim::rotorParameterNames().size());
  EXPECT_EQ(result["model"]["hinge_sequence"], "flap_lag_pitch");
  EXPECT_EQ(result["model"]["states"].size(), 6u);
  EXPECT_FALSE(result["trim"]["converged"].get<bool>());
}

TEST(ResultJson, TheModesTableIsNamedAfterTheResult) {
  EXPECT_EQ(modesCsvPath("out/r.json"), "out/r.modes.csv");
  EXPECT_EQ(modesCsvPath("r"), "r.modes.csv");
  EXPECT_EQ(modesCsvPath(".json"), ".json.modes.csv");
}

TEST(ResultJson, ComplexNumbersAsPairsAndNonFiniteAsNull) {
  EXPECT_EQ(complexJson(Complex(1.5, -2.0)).dump(), "[1.5,-2.0]");
  EXPECT_EQ(complexJson(Complex(NAN, 1.0)).dump(), "[null,1.0]");
}

}  // namespace
}  // namespace rotorsens::io
