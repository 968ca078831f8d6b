# Recorder suite (issue 9): the real recorder with plant, energy monitor and cruise regulator on a
# per-case DDS domain and topic prefix; kill -9 and restart, SIGSTOP/SIGCONT, a complete lockstep
# recording, and a foreign header.
include(GoogleTest)

set(RECORDER_SERVICES ecoflight-plant ecoflight-energy-monitor ecoflight-cruise-regulator ecoflight-recorder)
add_executable(ecoflight_recorder_tests test_recorder.cpp)
target_link_libraries(ecoflight_recorder_tests PRIVATE ecoflight::dds ecoflight_strict_gtest_main ecoflight_warnings)
add_dependencies(ecoflight_recorder_tests ${RECORDER_SERVICES})
target_compile_definitions(ecoflight_recorder_tests PRIVATE
  ECOFLIGHT_PLANT_BIN="$<TARGET_FILE:ecoflight-plant>"
  ECOFLIGHT_ENERGY_MONITOR_BIN="$<TARGET_FILE:ecoflight-energy-monitor>"
  ECOFLIGHT_CRUISE_REGULATOR_BIN="$<TARGET_FILE:ecoflight-cruise-regulator>"
  ECOFLIGHT_RECORDER_BIN="$<TARGET_FILE:ecoflight-recorder>"
  ECOFLIGHT_FIG7_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/cosim_fig7.yaml"
  ECOFLIGHT_RECORDER_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
# One ctest per case, serialised with the other CPU-heavy multi-process runs by RESOURCE_LOCK cosim_cpu.
set(RECORDER_CASES
  recorder_kill_restart:KillAndRestart recorder_stop_continue_realtime:StopContinueRealtime
  recorder_lockstep_complete:LockstepComplete recorder_foreign_header:ForeignHeader
  recorder_lockstep_every_tick:LockstepCompleteEveryTick)
foreach(entry ${RECORDER_CASES})
  string(REPLACE ":" ";" entry "${entry}")
  list(GET entry 0 name)
  list(GET entry 1 gtest_case)
  add_test(NAME ${name} COMMAND ecoflight_recorder_tests --gtest_filter=Recorder.${gtest_case})
  set_tests_properties(${name} PROPERTIES TIMEOUT 90 LABELS "cosim;multiprocess;recorder" RESOURCE_LOCK cosim_cpu)
endforeach()
# A process restarted after kill -9 can silently receive nothing over Fast DDS 2.9's shared-memory
# transport (it reuses the dead process' port; upstream eProsima/Fast-DDS#2811, #5053): measured
# here, the restarted recorder got no ServiceStatus in 2 of 3 restarts with the default transports
# and in none of 4 failed with UDP only. Restarts are supported on the UDP-only profile (the
# containers' default; docs/reliability.md), which this case uses.
set_tests_properties(recorder_kill_restart PROPERTIES
                     ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/deploy/containers/fastdds-udp.xml")
