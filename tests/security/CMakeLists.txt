# DDS-Security suite (issue 9, docs/security.md): the services with the secured profile, made by
# deploy/security/make-pki.sh into the build directory at test time; intruders without
# credentials (a Fast DDS program and the Cyclone DDS program of tests/cosim) and with a valid
# identity but no permissions. One ctest per case, serialised with the other CPU-heavy
# multi-process runs (RESOURCE_LOCK cosim_cpu).
find_program(ECOFLIGHT_OPENSSL openssl REQUIRED)
add_executable(ecoflight_intruder intruder.cpp)
target_link_libraries(ecoflight_intruder PRIVATE ecoflight::dds ecoflight_warnings)

add_executable(ecoflight_security_tests test_security.cpp)
target_link_libraries(ecoflight_security_tests PRIVATE ecoflight::dds ecoflight_strict_gtest_main ecoflight_warnings)
add_dependencies(ecoflight_security_tests ecoflight-plant ecoflight-energy-monitor ecoflight-cruise-regulator ecoflight_intruder
                 ecoflight_cyclone_reader)
target_compile_definitions(ecoflight_security_tests PRIVATE
  ECOFLIGHT_PLANT_BIN="$<TARGET_FILE:ecoflight-plant>"
  ECOFLIGHT_ENERGY_MONITOR_BIN="$<TARGET_FILE:ecoflight-energy-monitor>"
  ECOFLIGHT_CRUISE_REGULATOR_BIN="$<TARGET_FILE:ecoflight-cruise-regulator>"
  ECOFLIGHT_INTRUDER_BIN="$<TARGET_FILE:ecoflight_intruder>"
  ECOFLIGHT_CYCLONE_READER="$<TARGET_FILE:ecoflight_cyclone_reader>"
  ECOFLIGHT_MAKE_PKI="${PROJECT_SOURCE_DIR}/deploy/security/make-pki.sh"
  ECOFLIGHT_FIG7_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/cosim_fig7.yaml"
  ECOFLIGHT_SECURITY_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}/runs")
foreach(entry security_bad_credentials:BadOrMissingCredentialsExit3NamingTheFile
              security_lockstep_totals:SecuredLockstepCruiseGivesTheSameTotalsAsUnsecured
              security_control_unsecured:WithoutSecurityTheIntruderReadsTelemetryAndCommandsThePlant
              security_unauthenticated:UnauthenticatedFastDdsAndCycloneIntrudersNeitherReadNorCommand
              security_no_permission:AValidIdentityIsRefusedTheTopicsItHasNoPermissionFor)
  string(REPLACE ":" ";" entry "${entry}")
  list(GET entry 0 name)
  list(GET entry 1 gtest_case)
  add_test(NAME ${name} COMMAND ecoflight_security_tests --gtest_filter=Security.${gtest_case})
  set_tests_properties(${name} PROPERTIES TIMEOUT 600 LABELS "security;multiprocess" RESOURCE_LOCK cosim_cpu)
endforeach()

# The whole mission through the local launcher, without and with --secure: same totals.
add_test(NAME security_mission COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/secure_mission.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/runs)
set_tests_properties(security_mission PROPERTIES TIMEOUT 900 LABELS "security;mission;multiprocess" RESOURCE_LOCK cosim_cpu)

# The Kubernetes variant: Secrets per identity, mounted only where they are used (offline check).
add_test(NAME security_k8s_manifest COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/k8s_secure_manifest.sh ${PROJECT_SOURCE_DIR}
         ${CMAKE_CURRENT_BINARY_DIR}/runs)
set_tests_properties(security_k8s_manifest PROPERTIES TIMEOUT 120 LABELS "security;deploy" SKIP_RETURN_CODE 77)

# Every topic a service's code opens is in its grant (a topic added without a grant would make the
# secured deployment refuse the writer or reader at start).
add_test(NAME security_permissions_cover_topics COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/permissions_cover_topics.py ${PROJECT_SOURCE_DIR})
set_tests_properties(security_permissions_cover_topics PROPERTIES TIMEOUT 60 LABELS "security")
