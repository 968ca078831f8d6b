# Mission suite (issue 8): the state machine without DDS, the whole mission in one process, and
# the whole mission as separate DDS processes.
include(GoogleTest)

add_executable(ecoflight_mission_tests test_mission_core.cpp test_mission_offline.cpp)
target_link_libraries(ecoflight_mission_tests PRIVATE ecoflight_mission_core ecoflight_plant_core ecoflight_energy_monitor_core
                      ecoflight_cruise_regulator_core ecoflight_trajopt_service GTest::gtest_main ecoflight_warnings)
target_include_directories(ecoflight_mission_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ecoflight_mission_tests PRIVATE ECOFLIGHT_MISSION_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/mission.yaml")
gtest_discover_tests(ecoflight_mission_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 LABELS mission)
