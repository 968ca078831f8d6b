# Mission: the delivery flight's state machine (no DDS, unit-tested), its report, and the service.
add_library(ecoflight_mission_core STATIC mission_core.cpp mission_report.cpp)
target_include_directories(ecoflight_mission_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_mission_core PUBLIC ecoflight::physics PRIVATE ecoflight_warnings)

if(TARGET ecoflight_dds)
  add_executable(ecoflight-mission main.cpp)
  target_link_libraries(ecoflight-mission PRIVATE ecoflight_mission_core ecoflight::dds ecoflight_warnings)
endif()
