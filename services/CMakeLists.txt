# Command-line tools (offline, no DDS).
add_executable(ecoflight-epm cli/epm_curve.cpp)
target_link_libraries(ecoflight-epm PRIVATE ecoflight::physics CLI11::CLI11 ecoflight_warnings)

add_executable(ecoflight-config cli/config_tool.cpp)
target_link_libraries(ecoflight-config PRIVATE ecoflight::physics CLI11::CLI11 ecoflight_warnings)
