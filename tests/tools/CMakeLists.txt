# Subscriber tooling (issue 10, docs/tooling.md): the discovery graph and the IDL reflection
# without DDS (label unit), and ecoflight-topics / ecoflight-echo against real services.
include(GoogleTest)
find_package(nlohmann_json REQUIRED)

add_executable(ecoflight_tools_tests test_graph.cpp test_reflect.cpp)
target_link_libraries(ecoflight_tools_tests PRIVATE ecoflight_tools_core ecoflight::reflect nlohmann_json::nlohmann_json GTest::gtest_main
                      ecoflight_warnings)
gtest_discover_tests(ecoflight_tools_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60 LABELS "unit;tools")

# The Foxglove bridge's protocol, topic selection and throttle (services/foxglove_bridge), pure.
add_executable(ecoflight_foxglove_tests test_foxglove.cpp)
target_link_libraries(ecoflight_foxglove_tests PRIVATE ecoflight_foxglove_core nlohmann_json::nlohmann_json GTest::gtest_main ecoflight_warnings)
gtest_discover_tests(ecoflight_foxglove_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60 LABELS "unit;tools;foxglove")

if(TARGET ecoflight-echo)
  add_executable(ecoflight_tools_multiprocess_tests test_tools_multiprocess.cpp)
  target_link_libraries(ecoflight_tools_multiprocess_tests PRIVATE nlohmann_json::nlohmann_json ecoflight_strict_gtest_main ecoflight_warnings)
  # The Cyclone DDS 0.10 side (tests/cosim generates its idlc types, ecoflight_cyclone_types).
  find_package(CycloneDDS REQUIRED)
  enable_language(C)
  add_executable(ecoflight_cyclone_peer cyclone_peer.c)
  target_link_libraries(ecoflight_cyclone_peer PRIVATE ecoflight_cyclone_types CycloneDDS::ddsc m)
  add_dependencies(ecoflight_tools_multiprocess_tests ecoflight_cyclone_peer ecoflight-topics ecoflight-echo ecoflight-status ecoflight-plant ecoflight-energy-monitor
                   ecoflight-cruise-regulator ecoflight-trajectory-optimizer ecoflight-plan-client ecoflight-foxglove-bridge ecoflight-mission)
  target_compile_definitions(ecoflight_tools_multiprocess_tests PRIVATE
    ECOFLIGHT_TOPICS_BIN="$<TARGET_FILE:ecoflight-topics>"
    ECOFLIGHT_CYCLONE_PEER_BIN="$<TARGET_FILE:ecoflight_cyclone_peer>"
    ECOFLIGHT_ECHO_BIN="$<TARGET_FILE:ecoflight-echo>"
    ECOFLIGHT_STATUS_BIN="$<TARGET_FILE:ecoflight-status>"
    ECOFLIGHT_PLANT_BIN="$<TARGET_FILE:ecoflight-plant>"
    ECOFLIGHT_MONITOR_BIN="$<TARGET_FILE:ecoflight-energy-monitor>"
    ECOFLIGHT_REGULATOR_BIN="$<TARGET_FILE:ecoflight-cruise-regulator>"
    ECOFLIGHT_OPTIMIZER_BIN="$<TARGET_FILE:ecoflight-trajectory-optimizer>"
    ECOFLIGHT_PLAN_CLIENT_BIN="$<TARGET_FILE:ecoflight-plan-client>"
    ECOFLIGHT_FIG7_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/cosim_fig7.yaml"
    ECOFLIGHT_MISSION_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/mission.yaml"
    ECOFLIGHT_BRIDGE_BIN="$<TARGET_FILE:ecoflight-foxglove-bridge>"
    ECOFLIGHT_LAUNCH_BIN="${PROJECT_SOURCE_DIR}/deploy/local/ecoflight-launch"
    ECOFLIGHT_BUILD_ROOT="${PROJECT_BINARY_DIR}"
    ECOFLIGHT_WEB_TESTS_DIR="${PROJECT_SOURCE_DIR}/tests/web"
    ECOFLIGHT_TOOLS_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
  ecoflight_gtest_cases(ecoflight_tools_multiprocess_tests ToolsMp 240 "tools;multiprocess"
                        tools_cosim:TopicsAndEchoShowARunningCosimFromDiscovery
                        tools_late_reply:EchoStartedAfterTheReplyStillGetsTheLatchedTrajectoryReply
                        tools_nothing:NothingOnTheDomainIsExit5WithAMessage
                        interop_cyclone_request_reply:ACycloneRequestIsAnsweredAndTheCycloneReaderGetsTheWhole500NodeReply
                        interop_cyclone_mode:ACycloneModeCommandSwitchesThePlant
                        interop_cyclone_motor_status:ACycloneMotorCommandDrivesThePlantAndACycloneHeartbeatIsSeen
                        interop_cyclone_mission:ACycloneReaderGetsEveryTopicOfTheWholeMission
                        interop_cyclone_resume:ACycloneReaderGetsTheResumeSnapshotsOfARestart
                        bridge_foxglove_client:TheOfficialFoxgloveClientDecodesPlantAndEnergyStatesFromTheBridge
                        bridge_dashboard_mission:TheDashboardDrawsTheWholeMissionLiveInHeadlessChromium)
endif()

# Wireshark: a capture of a UDP-only cruise dissected by tshark (skipped, 77, without tshark).
add_test(NAME tools_tshark COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tshark_capture.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(tools_tshark PROPERTIES TIMEOUT 180 LABELS "tools;multiprocess;wireshark" SKIP_RETURN_CODE 77 RESOURCE_LOCK cosim_cpu)
if(TEST bridge_foxglove_client)
  set_tests_properties(bridge_foxglove_client bridge_dashboard_mission PROPERTIES LABELS "tools;multiprocess;foxglove")
endif()
