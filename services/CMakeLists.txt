# Command-line tools (offline, no DDS).
add_executable(ecoflight-epm cli/epm_curve.cpp)
target_link_libraries(ecoflight-epm PRIVATE ecoflight::physics CLI11::CLI11 ecoflight_warnings)

add_executable(ecoflight-config cli/config_tool.cpp)
target_link_libraries(ecoflight-config PRIVATE ecoflight::physics CLI11::CLI11 ecoflight_warnings)

# Services and their tools; each subdirectory owns its CMakeLists.txt.
foreach(dir plant energy_monitor cruise_regulator trajectory_optimizer recorder mission tools foxglove_bridge)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
