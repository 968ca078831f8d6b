# DDS command-line tools (they join the domain like the services).
# The discovery graph (graph.cpp) is pure and unit-tested without DDS (tests/tools).
add_library(ecoflight_tools_core STATIC graph.cpp)
target_include_directories(ecoflight_tools_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_tools_core PRIVATE ecoflight_warnings)
if(TARGET ecoflight_dds)
  add_executable(ecoflight-status status_main.cpp)
  target_link_libraries(ecoflight-status PRIVATE ecoflight::dds CLI11::CLI11 ecoflight_warnings)
  # ecoflight-topics: the topics on the domain from discovery; ecoflight-echo: one topic's samples
  # as JSON lines or CSV (docs/tooling.md).
  add_executable(ecoflight-topics topics_main.cpp)
  target_link_libraries(ecoflight-topics PRIVATE ecoflight_tools_core ecoflight::dds CLI11::CLI11 ecoflight_warnings)
  add_executable(ecoflight-echo echo_main.cpp)
  target_link_libraries(ecoflight-echo PRIVATE ecoflight_tools_core ecoflight::reflect ecoflight::dds CLI11::CLI11 ecoflight_warnings)
endif()
