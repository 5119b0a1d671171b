// libFuzzer target over the spec reader and validator (analyze, trim, optimize and sweep specs): any
// input must end in a parsed spec or a SpecError / UnknownParameterError, never a crash, a
// sanitizer report or another exception. Run: bash scripts/run_fuzzer.sh [SECONDS].

#include <cstddef>
#include <cstdint>
#include <string>

#include "rotorsens/io/design_spec.hpp"
#include "rotorsens/io/spec.hpp"
#include "rotorsens/io/sweep_spec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  rotorsens::io::Json json;
  try {
    json = rotorsens::io::parseJsonText(text, "fuzz input");
  } catch (const rotorsens::io::SpecError&) {
    return 0;
  }
  try {
    rotorsens::io::parseAnalyzeSpec(json);
  } catch (const rotorsens::io::SpecError&) {
  } catch (const rotorsens::UnknownParameterError&) {
  }
  try {
    rotorsens::io::parseOptimizeSpec(json);
  } catch (const rotorsens::io::SpecError&) {
  } catch (const rotorsens::UnknownParameterError&) {
  }
  try {
    rotorsens::io::parseSweepSpec(json);
  } catch (const rotorsens::io::SpecError&) {
  } catch (const rotorsens::UnknownParameterError&) {
  }
  return 0;
}
