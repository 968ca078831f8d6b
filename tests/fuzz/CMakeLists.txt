# Bad input, fuzzed (issue 9 §3; docs/reliability.md "Bad input, fuzzed"). Each target is one
# LLVMFuzzerTestOneInput with its own invariants (FUZZ_CHECK):
#   fuzz_config              the YAML config loader, every section
#   fuzz_trajectory_request  TrajectoryRequest validation and the optimizer's problem set-up
#   fuzz_problem_flags       the planners' --x0/--xf, --ipopt and problem command-line parsers
#   fuzz_plant_commands      PlantCore's handling of every command topic, with steps in between
# With ECOFLIGHT_FUZZ (clang) they are libFuzzer programs (scripts/fuzz.sh runs them); in every
# build the same sources, linked with replay_main.cpp, replay the committed corpus as ctests.
set(ECOFLIGHT_FUZZ_TARGETS fuzz_config fuzz_trajectory_request fuzz_problem_flags fuzz_plant_commands)
set(ECOFLIGHT_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

function(ecoflight_fuzz_libs target)
  if(target STREQUAL "fuzz_config")
    target_link_libraries(${ARGV1} PRIVATE ecoflight::physics)
  elseif(target STREQUAL "fuzz_trajectory_request")
    target_link_libraries(${ARGV1} PRIVATE ecoflight_trajopt_service)
  elseif(target STREQUAL "fuzz_problem_flags")
    target_link_libraries(${ARGV1} PRIVATE ecoflight_trajopt_service CLI11::CLI11)
    target_include_directories(${ARGV1} PRIVATE ${PROJECT_SOURCE_DIR}/services/trajectory_optimizer/src)
  elseif(target STREQUAL "fuzz_plant_commands")
    target_link_libraries(${ARGV1} PRIVATE ecoflight_plant_core)
  endif()
  target_link_libraries(${ARGV1} PRIVATE ecoflight_warnings)
endfunction()

foreach(t ${ECOFLIGHT_FUZZ_TARGETS})
  if(ECOFLIGHT_FUZZ)
    add_executable(${t} ${t}.cpp)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
    ecoflight_fuzz_libs(${t} ${t})
  endif()
  add_executable(fuzz_replay_${t} ${t}.cpp replay_main.cpp)
  ecoflight_fuzz_libs(${t} fuzz_replay_${t})
  add_test(NAME fuzz_replay.${t} COMMAND fuzz_replay_${t} ${ECOFLIGHT_FUZZ_CORPUS}/${t})
  set_tests_properties(fuzz_replay.${t} PROPERTIES TIMEOUT 300 LABELS "fuzz;unit")
endforeach()
add_custom_target(ecoflight_fuzz_all)
if(ECOFLIGHT_FUZZ)
  add_dependencies(ecoflight_fuzz_all ${ECOFLIGHT_FUZZ_TARGETS})
endif()

# Over the wire: the real services and wire_fuzz_publisher, a separate process (test_wire_fuzz.cpp).
if(TARGET ecoflight-trajectory-optimizer AND TARGET ecoflight-plant)
  add_executable(ecoflight_wire_fuzz_publisher wire_fuzz_publisher.cpp)
  target_link_libraries(ecoflight_wire_fuzz_publisher PRIVATE ecoflight_trajopt_core ecoflight::dds ecoflight_warnings)
  add_executable(ecoflight_wire_fuzz_tests test_wire_fuzz.cpp)
  target_link_libraries(ecoflight_wire_fuzz_tests PRIVATE ecoflight_trajopt_core ecoflight_strict_gtest_main ecoflight_warnings)
  add_dependencies(ecoflight_wire_fuzz_tests ecoflight-trajectory-optimizer ecoflight-plant ecoflight_wire_fuzz_publisher)
  target_compile_definitions(ecoflight_wire_fuzz_tests PRIVATE
    ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE="$<TARGET_FILE:ecoflight-trajectory-optimizer>"
    ECOFLIGHT_PLANT_EXE="$<TARGET_FILE:ecoflight-plant>"
    ECOFLIGHT_WIRE_PUBLISHER_EXE="$<TARGET_FILE:ecoflight_wire_fuzz_publisher>"
    ECOFLIGHT_WIRE_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/wire_runs")
  add_test(NAME wire_fuzz.malformed_requests_and_commands COMMAND ecoflight_wire_fuzz_tests)
  set_tests_properties(wire_fuzz.malformed_requests_and_commands PROPERTIES TIMEOUT 600 LABELS "fuzz;multiprocess"
                       RESOURCE_LOCK cosim_cpu)
endif()

# Regression tests of the fuzzers' findings (one per finding).
add_executable(ecoflight_fuzz_findings_tests test_fuzz_findings.cpp)
target_link_libraries(ecoflight_fuzz_findings_tests PRIVATE ecoflight_plant_core ecoflight_trajopt_service CLI11::CLI11
                      GTest::gtest_main ecoflight_warnings)
target_include_directories(ecoflight_fuzz_findings_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/trajectory_optimizer/src)
gtest_discover_tests(ecoflight_fuzz_findings_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS "fuzz;unit")
