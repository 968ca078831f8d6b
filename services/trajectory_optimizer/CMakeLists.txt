# Trajectory optimizer (issue 4): the collocation core (no DDS) and the offline planner CLI.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

add_library(ecoflight_trajopt_core
  src/node_derivatives.cpp
  src/collocation_nlp.cpp
  src/trajectory_optimizer.cpp
  src/stagewise_ldl.cpp
)
add_library(ecoflight::trajopt_core ALIAS ecoflight_trajopt_core)
target_include_directories(ecoflight_trajopt_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ecoflight_trajopt_core PUBLIC ecoflight::physics PRIVATE PkgConfig::IPOPT ecoflight_warnings)

# The on-demand service (issue 4, "The service"): core without DDS, the DDS main and its client.
add_library(ecoflight_trajopt_service src/trajectory_service.cpp)
target_link_libraries(ecoflight_trajopt_service PUBLIC ecoflight_trajopt_core PRIVATE ecoflight_warnings)

add_executable(ecoflight-plan src/plan_main.cpp)
target_link_libraries(ecoflight-plan PRIVATE ecoflight_trajopt_service CLI11::CLI11 ecoflight_warnings)

if(TARGET ecoflight_dds)
  add_executable(ecoflight-trajectory-optimizer src/service_main.cpp)
  target_link_libraries(ecoflight-trajectory-optimizer PRIVATE ecoflight_trajopt_service ecoflight::dds ecoflight_warnings)
  add_executable(ecoflight-plan-client src/client_main.cpp)
  target_link_libraries(ecoflight-plan-client PRIVATE ecoflight_trajopt_service ecoflight::dds CLI11::CLI11 ecoflight_warnings)
endif()
