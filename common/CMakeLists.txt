# ecoflight_physics: pure physics and its parameter schema, no DDS.
add_library(ecoflight_physics
  src/params.cpp
  src/config.cpp
  src/cruise.cpp
)
add_library(ecoflight::physics ALIAS ecoflight_physics)
target_include_directories(ecoflight_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ecoflight_physics PUBLIC Eigen3::Eigen PRIVATE yaml-cpp ecoflight_warnings)
target_compile_definitions(ecoflight_physics PUBLIC ECOFLIGHT_VERSION="${PROJECT_VERSION}")
set_target_properties(ecoflight_physics PROPERTIES POSITION_INDEPENDENT_CODE ON)
