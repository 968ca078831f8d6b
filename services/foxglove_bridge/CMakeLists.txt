# ecoflight-foxglove-bridge (docs/tooling.md): the ecoflight topics over the Foxglove WebSocket
# protocol, and the mission dashboard (web/) over HTTP on the same port. protocol.cpp and
# bridge_core.cpp are pure and unit-tested without DDS or sockets (tests/tools).
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(ecoflight_foxglove_core STATIC protocol.cpp bridge_core.cpp)
target_include_directories(ecoflight_foxglove_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ecoflight_foxglove_core PUBLIC ecoflight_tools_core PRIVATE nlohmann_json::nlohmann_json ecoflight_warnings)
if(TARGET ecoflight_dds)
  find_package(Threads REQUIRED)
  add_executable(ecoflight-foxglove-bridge main.cpp ws_server.cpp)
  target_link_libraries(ecoflight-foxglove-bridge PRIVATE ecoflight_foxglove_core ecoflight_tools_core ecoflight::reflect ecoflight::dds
                        Boost::headers Threads::Threads CLI11::CLI11 spdlog::spdlog ecoflight_warnings)
  target_include_directories(ecoflight-foxglove-bridge PRIVATE ${PROJECT_SOURCE_DIR}/services/tools)
  target_compile_definitions(ecoflight-foxglove-bridge PRIVATE ECOFLIGHT_DEFAULT_WEB_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/web"
                             BOOST_BEAST_USE_STD_STRING_VIEW)
endif()
