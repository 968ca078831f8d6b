# Plant: core logic (no DDS, unit-tested) and the service executable.
add_library(ecoflight_plant_core STATIC plant_core.cpp flight_controller.cpp wind_model.cpp)
target_include_directories(ecoflight_plant_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_plant_core PUBLIC ecoflight::physics spdlog::spdlog PRIVATE ecoflight_warnings)

if(TARGET ecoflight_dds)
  add_executable(ecoflight-plant main.cpp)
  target_link_libraries(ecoflight-plant PRIVATE ecoflight_plant_core ecoflight::dds ecoflight_warnings)
endif()
