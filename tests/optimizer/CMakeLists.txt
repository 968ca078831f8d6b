# Trajectory-optimizer suite (issue 4): ground contact, exact derivatives, the paper's cases.
include(GoogleTest)

add_executable(ecoflight_optimizer_tests
  test_ground_contact.cpp
  test_node_derivatives.cpp
  test_trajopt.cpp
  test_fig9_fidelity.cpp
  test_cli.cpp
  test_stagewise_ldl.cpp
)
target_link_libraries(ecoflight_optimizer_tests PRIVATE ecoflight_trajopt_core ecoflight::physics GTest::gtest_main
                      ecoflight_warnings)
# The KKT solver is internal to the optimizer: its tests use its header directly.
target_include_directories(ecoflight_optimizer_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/trajectory_optimizer/src)
target_compile_definitions(ecoflight_optimizer_tests PRIVATE ECOFLIGHT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           ECOFLIGHT_PLAN_EXE="$<TARGET_FILE:ecoflight-plan>")
add_dependencies(ecoflight_optimizer_tests ecoflight-plan)
if(TARGET ecoflight-plan-client)  # its flag checks exit before any DDS traffic
  target_compile_definitions(ecoflight_optimizer_tests PRIVATE ECOFLIGHT_PLAN_CLIENT_EXE="$<TARGET_FILE:ecoflight-plan-client>")
  add_dependencies(ecoflight_optimizer_tests ecoflight-plan-client)
endif()
gtest_discover_tests(ecoflight_optimizer_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 LABELS optimizer)

# The on-demand service (issue 4, "The service"): core and queue unit tests, then the real
# ecoflight-trajectory-optimizer and ecoflight-plan-client over DDS.
add_executable(ecoflight_trajopt_service_tests test_trajectory_service.cpp)
target_link_libraries(ecoflight_trajopt_service_tests PRIVATE ecoflight_trajopt_service GTest::gtest_main ecoflight_warnings)
target_include_directories(ecoflight_trajopt_service_tests PRIVATE ${PROJECT_SOURCE_DIR}/services/trajectory_optimizer/src)  # client_exit.hpp
gtest_discover_tests(ecoflight_trajopt_service_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS optimizer)

if(TARGET ecoflight-trajectory-optimizer)
  add_executable(ecoflight_trajopt_service_mp_tests test_service_multiprocess.cpp)
  target_link_libraries(ecoflight_trajopt_service_mp_tests PRIVATE ecoflight_trajopt_core ecoflight::dds ecoflight_strict_gtest_main
                        ecoflight_warnings)
  add_dependencies(ecoflight_trajopt_service_mp_tests ecoflight-trajectory-optimizer ecoflight-plan-client)
  target_compile_definitions(ecoflight_trajopt_service_mp_tests PRIVATE
    ECOFLIGHT_TRAJECTORY_OPTIMIZER_EXE="$<TARGET_FILE:ecoflight-trajectory-optimizer>"
    ECOFLIGHT_PLAN_CLIENT_EXE="$<TARGET_FILE:ecoflight-plan-client>"
    ECOFLIGHT_OPT_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs"
    ECOFLIGHT_UDP_PROFILE="${PROJECT_SOURCE_DIR}/tests/cosim/udp_unicast_profile.xml")
  # One ctest per case (each its own process: the UDP case needs a fresh Fast DDS profile), serialised
  # with the other CPU-heavy runs by RESOURCE_LOCK cosim_cpu. The program fails if its filter selects no test.
  foreach(case MalformedLandingTakeoffInfeasible ClientTimesOutWithoutService ClientRetriesWhenBusy LargeReplySharedMemory LargeReplyUdpFragmented)
    add_test(NAME optimizer_service.${case} COMMAND ecoflight_trajopt_service_mp_tests --gtest_filter=TrajectoryServiceMp.${case})
    set_tests_properties(optimizer_service.${case} PROPERTIES TIMEOUT 120 LABELS "optimizer;multiprocess" RESOURCE_LOCK cosim_cpu
                         SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
  endforeach()
  # kill -9 of the service: on UDP only, so that it leaves no shared-memory port behind (a later
  # participant reusing a dead one's port can receive nothing: docs/reliability.md).
  foreach(case ClientLearnsTheServiceDiedMidSolve AClientKilledMidSolveDelaysNoLaterReply ClientRetriesOnARestartedService)
    add_test(NAME optimizer_service.${case} COMMAND ecoflight_trajopt_service_mp_tests --gtest_filter=TrajectoryServiceMp.${case})
    set_tests_properties(optimizer_service.${case} PROPERTIES TIMEOUT 300 LABELS "optimizer;multiprocess" RESOURCE_LOCK cosim_cpu
                         ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/deploy/containers/fastdds-udp.xml")
  endforeach()
  # Issue 9's burst: 50 client processes at once (minutes on 2 shared cores). Label "burst" so that
  # it can be left out: ctest -LE burst.
  add_test(NAME optimizer_service.FiftyConcurrentClientsEachGetTheirOwnCorrectReply
           COMMAND ecoflight_trajopt_service_mp_tests --gtest_filter=TrajectoryServiceMp.FiftyConcurrentClientsEachGetTheirOwnCorrectReply)
  # On the UDP-only profile: with the default transports (shared memory + UDP) some of 50 clients
  # started at once never matched the service's reader (docs/performance.md).
  set_tests_properties(optimizer_service.FiftyConcurrentClientsEachGetTheirOwnCorrectReply PROPERTIES
                       TIMEOUT 900 LABELS "optimizer;multiprocess;burst" RESOURCE_LOCK cosim_cpu
                       ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/deploy/containers/fastdds-udp.xml")
endif()

# Timed CLI (not a test): nnz(L) and factorisation time of the KKT matrix in three row orders
# (docs/results.md, "The stage-wise KKT solver").
add_executable(ecoflight_bench_kkt_order ${PROJECT_SOURCE_DIR}/tests/bench/bench_kkt_order.cpp)
target_link_libraries(ecoflight_bench_kkt_order PRIVATE ecoflight_trajopt_core ecoflight_warnings)
target_include_directories(ecoflight_bench_kkt_order PRIVATE ${PROJECT_SOURCE_DIR}/services/trajectory_optimizer/src)  # stagewise_ldl.hpp
