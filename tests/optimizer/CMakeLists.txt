# Trajectory-optimizer suite (issue 4): ground contact, exact derivatives, the paper's cases.
include(GoogleTest)

add_executable(ecoflight_optimizer_tests
  test_ground_contact.cpp
  test_node_derivatives.cpp
  test_trajopt.cpp
  test_cli.cpp
)
target_link_libraries(ecoflight_optimizer_tests PRIVATE ecoflight_trajopt_core ecoflight::physics GTest::gtest_main
                      ecoflight_warnings)
target_compile_definitions(ecoflight_optimizer_tests PRIVATE ECOFLIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           ECOFLIGHT_PLAN_EXE="$<TARGET_FILE:ecoflight-plan>")
add_dependencies(ecoflight_optimizer_tests ecoflight-plan)
gtest_discover_tests(ecoflight_optimizer_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 LABELS optimizer)
