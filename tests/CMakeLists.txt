find_package(GTest REQUIRED)
include(GoogleTest)

# Per-test limit: a hung test fails instead of stalling the suite. The sanitized build (-O1 with
# ASan + UBSan, scripts/run_sanitizers.sh) runs the nested AD of the trimmed-rotor optimizations
# many times slower than Release, so it gets a longer one.
if(ROTORSENS_SANITIZE)
  set(ROTORSENS_TEST_TIMEOUT 2400)
else()
  set(ROTORSENS_TEST_TIMEOUT 600)
endif()

function(rotorsens_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rotorsens GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ROTORSENS_TEST_TIMEOUT})
endfunction()

rotorsens_add_test(test_floquet)
rotorsens_add_test(test_vector_kernels)
# The kernels are internal to the library (src/): the test compares them with SUNDIALS's own.
target_include_directories(test_vector_kernels PRIVATE ${PROJECT_SOURCE_DIR}/src)
rotorsens_add_test(test_sensitivity)
rotorsens_add_test(test_paper_tables)
rotorsens_add_test(test_spec)
add_test(NAME cli_end_to_end
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:rotorsens_cli> ${PROJECT_SOURCE_DIR}/problems)
rotorsens_add_test(test_flap_lag_torsion_blade)
rotorsens_add_test(test_forward_flight)
rotorsens_add_test(test_design)
target_compile_definitions(test_design PRIVATE ROTORSENS_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/problems")
rotorsens_add_test(test_faults)
rotorsens_add_test(test_sweep)
target_compile_definitions(test_sweep PRIVATE ROTORSENS_PROBLEMS_DIR="${PROJECT_SOURCE_DIR}/problems")
