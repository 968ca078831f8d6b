# ecoflight_physics: pure physics and its parameter schema, no DDS.
add_library(ecoflight_physics
  src/params.cpp
  src/config.cpp
  src/config_physics.cpp
  src/config_cosim.cpp
  src/config_optimizer.cpp
  src/config_mission.cpp
  src/lockstep.cpp
  src/cruise.cpp
  src/integrator.cpp
  src/descent_bound.cpp
)
add_library(ecoflight::physics ALIAS ecoflight_physics)
target_include_directories(ecoflight_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ecoflight_physics PUBLIC Eigen3::Eigen PRIVATE yaml-cpp SUNDIALS::cvode SUNDIALS::nvecserial
                      SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense ecoflight_warnings)
target_compile_definitions(ecoflight_physics PUBLIC ECOFLIGHT_VERSION="${PROJECT_VERSION}")
set_target_properties(ecoflight_physics PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ecoflight_dds: the DDS layer of the co-simulation services (participant, QoS, heartbeat, signals).
if(TARGET ecoflight_idl)
  add_library(ecoflight_dds
    src/dds/participant.cpp
    src/dds/fault_transport.cpp
    src/dds/runtime.cpp
    src/dds/service.cpp
  )
  add_library(ecoflight::dds ALIAS ecoflight_dds)
  target_include_directories(ecoflight_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(ecoflight_dds PUBLIC ecoflight::physics ecoflight_idl spdlog::spdlog CLI11::CLI11 PRIVATE ecoflight_warnings)
endif()
