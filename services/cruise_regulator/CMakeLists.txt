add_library(ecoflight_cruise_regulator_core STATIC cruise_regulator_core.cpp)
target_include_directories(ecoflight_cruise_regulator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_cruise_regulator_core PUBLIC ecoflight::physics PRIVATE ecoflight_warnings)

if(TARGET ecoflight_dds)
  add_executable(ecoflight-cruise-regulator main.cpp)
  target_link_libraries(ecoflight-cruise-regulator PRIVATE ecoflight_cruise_regulator_core ecoflight::dds ecoflight_warnings)
endif()
