include(GoogleTest)

add_executable(ecoflight_unit_tests
  unit/test_config.cpp
  unit/test_cruise.cpp
  unit/test_motor.cpp
  unit/test_quadrotor.cpp
  unit/test_integrator.cpp
  unit/test_descent_bound.cpp
)
target_link_libraries(ecoflight_unit_tests PRIVATE ecoflight::physics GTest::gtest_main ecoflight_warnings)
target_compile_definitions(ecoflight_unit_tests PRIVATE ECOFLIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(ecoflight_unit_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60 LABELS unit)

if(ECOFLIGHT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(ecoflight_bench_epm bench/bench_epm.cpp)
  target_link_libraries(ecoflight_bench_epm PRIVATE ecoflight::physics benchmark::benchmark ecoflight_warnings)
  # The Fast DDS ping-pong floor under the lockstep (scripts/bench_pingpong.sh, docs/performance.md).
  if(TARGET ecoflight_dds)
    add_executable(ecoflight_bench_pingpong bench/dds_pingpong.cpp)
    target_link_libraries(ecoflight_bench_pingpong PRIVATE ecoflight::dds ecoflight::idl CLI11::CLI11 ecoflight_warnings)
  endif()
endif()

# Per-area suites (co-simulation, optimizer), each in its own folder; tests/support holds helpers
# they share (child processes for the multi-process tests).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)
# One ctest per GoogleTest case of a multi-process program, serialised with the other CPU-heavy
# multi-process runs on the 2 cores (RESOURCE_LOCK cosim_cpu):
#   ecoflight_gtest_cases(<program> <Suite> <timeout s> "<labels>" <ctest name>:<Case> ...)
function(ecoflight_gtest_cases program suite timeout labels)
  foreach(entry ${ARGN})
    string(REPLACE ":" ";" entry "${entry}")
    list(GET entry 0 name)
    list(GET entry 1 gtest_case)
    add_test(NAME ${name} COMMAND ${program} --gtest_filter=${suite}.${gtest_case})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} LABELS "${labels}" RESOURCE_LOCK cosim_cpu)
  endforeach()
endfunction()
add_library(ecoflight_strict_gtest_main STATIC support/strict_gtest_main.cpp)
target_link_libraries(ecoflight_strict_gtest_main PUBLIC GTest::gtest)
foreach(dir cosim optimizer mission deploy recorder fuzz security tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

add_test(NAME cli.epm_and_config COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/epm_cli.sh $<TARGET_FILE_DIR:ecoflight-epm>)
set_tests_properties(cli.epm_and_config PROPERTIES TIMEOUT 60 LABELS cli)
