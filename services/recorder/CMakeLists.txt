if(TARGET ecoflight_dds)
  add_executable(ecoflight-recorder main.cpp csv_file.cpp)
  target_link_libraries(ecoflight-recorder PRIVATE ecoflight::dds ecoflight_warnings)
endif()
