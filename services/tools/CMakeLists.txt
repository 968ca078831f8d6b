# DDS command-line tools (they join the domain like the services).
if(TARGET ecoflight_dds)
  add_executable(ecoflight-status status_main.cpp)
  target_link_libraries(ecoflight-status PRIVATE ecoflight::dds CLI11::CLI11 ecoflight_warnings)
endif()
