cmake_minimum_required(VERSION 3.18)
project(rotorsens VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROTORSENS_BUILD_TESTS "Build the test suite" ON)
option(ROTORSENS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

if(ROTORSENS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# One library: the program, the tests, the benchmarks and the report tool all link it.
# CVODES is a superset of CVODE (same symbols), so only CVODES is linked.
add_library(rotorsens
  src/periodic_system.cpp
  src/memoized_system.cpp
  src/allocator_tuning.cpp
  src/transition_interpolant.cpp
  src/transition_matrix.cpp
  src/serial_vector_kernels.cpp
  src/floquet.cpp
  src/damping_ratio.cpp
  src/sensitivity.cpp
  src/defective_root.cpp
  src/floquet_sensitivity.cpp
  src/chain_rule.cpp
  src/finite_difference.cpp
  src/model_registry.cpp
  src/io/json_reader.cpp
  src/io/spec.cpp
  src/io/result_json.cpp
  src/io/csv.cpp
  src/io/atomic_file.cpp
  src/io/design_spec.cpp
  src/analysis.cpp
  src/periodic_interpolant.cpp
  src/panel_map.cpp
  src/trim/trim.cpp
  src/trim/trimmed_blade_system.cpp
  src/design/design_problem.cpp
  src/design/design_evaluator.cpp
  src/design/optimizer.cpp
  src/design/optimality.cpp
  src/study/sweep_plan.cpp
  src/study/sweep.cpp
  src/study/mode_tracking.cpp
  src/io/sweep_spec.cpp
  src/io/sweep_json.cpp
  src/io/sweep_journal.cpp
  src/io/sweep_plots.cpp
  src/io/sweep_study.cpp
  src/io/optimization_history.cpp
  src/io/optimization_result.cpp
)
target_include_directories(rotorsens PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(rotorsens PUBLIC
  Eigen3::Eigen
  SUNDIALS::cvodes_shared
  SUNDIALS::nvecserial_shared
  SUNDIALS::sunnonlinsolfixedpoint_shared
  nlohmann_json::nlohmann_json
  NLopt::nlopt
  PkgConfig::IPOPT
  Threads::Threads)
target_compile_options(rotorsens PRIVATE -Wall -Wextra)
# The version every result file names (io::programJson), from project() above.
target_compile_definitions(rotorsens PRIVATE ROTORSENS_VERSION="${PROJECT_VERSION}")
# The blade equations in fixed-size (and nested) AD scalars are one large function of thousands
# of small scalar operations; with GCC's default inlining budget the scalar operations of the
# larger gradient sizes stay out-of-line calls, which made them 3-4x slower (docs/models.md, N-4).
# (Not for the sanitizer build: there it only multiplies the compile time and memory.)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT ROTORSENS_SANITIZE)
  set_source_files_properties(src/trim/trimmed_blade_system.cpp src/trim/trim.cpp PROPERTIES COMPILE_OPTIONS
    "--param=max-inline-insns-auto=400;--param=inline-unit-growth=400;--param=large-function-growth=1000")
endif()

add_executable(rotorsens_cli apps/rotorsens.cpp)
set_target_properties(rotorsens_cli PROPERTIES OUTPUT_NAME rotorsens)
target_link_libraries(rotorsens_cli PRIVATE rotorsens)

add_executable(rotorsens_paper_report tools/paper_report.cpp)
target_link_libraries(rotorsens_paper_report PRIVATE rotorsens)
add_executable(rotorsens_optimizer_comparison tools/optimizer_comparison.cpp)
target_link_libraries(rotorsens_optimizer_comparison PRIVATE rotorsens)
add_executable(rotorsens_sweep_report tools/sweep_report.cpp)
target_link_libraries(rotorsens_sweep_report PRIVATE rotorsens)
add_executable(rotorsens_forward_flight_report tools/forward_flight_report.cpp)
target_link_libraries(rotorsens_forward_flight_report PRIVATE rotorsens)

option(ROTORSENS_FUZZ "Build the libFuzzer target over the spec reader (needs clang)" OFF)
if(ROTORSENS_FUZZ)
  add_executable(rotorsens_spec_fuzzer fuzz/spec_fuzzer.cpp)
  target_compile_options(rotorsens_spec_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(rotorsens_spec_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(rotorsens_spec_fuzzer PRIVATE rotorsens)
endif()

option(ROTORSENS_BUILD_BENCHMARKS "Build the benchmarks (Google Benchmark)" ON)
if(ROTORSENS_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

if(ROTORSENS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
