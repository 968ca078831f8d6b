add_library(ecoflight_energy_monitor_core STATIC energy_monitor_core.cpp)
target_include_directories(ecoflight_energy_monitor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_energy_monitor_core PUBLIC ecoflight::physics PRIVATE spdlog::spdlog ecoflight_warnings)

if(TARGET ecoflight_dds)
  add_executable(ecoflight-energy-monitor main.cpp)
  target_link_libraries(ecoflight-energy-monitor PRIVATE ecoflight_energy_monitor_core ecoflight::dds ecoflight_warnings)
endif()
