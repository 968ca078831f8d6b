# Deployment suite (issue 8): the Kubernetes manifests offline, and the whole mission in containers
# under `podman kube play` (docs/deployment.md). Both are shell scripts; exit code 77 means SKIP
# (a tool is not installed), with the reason on stdout.
#
# ECOFLIGHT_SERVICES_BUILD_DIR: the build directory whose services/ binaries go into the test image
# (this build, unless a wrapper project sets it).
if(NOT DEFINED ECOFLIGHT_SERVICES_BUILD_DIR)
  set(ECOFLIGHT_SERVICES_BUILD_DIR ${CMAKE_BINARY_DIR})
endif()
set(ECOFLIGHT_DEPLOY_WORK_DIR ${CMAKE_CURRENT_BINARY_DIR}/runs)

# Schema and cross-reference checks of deploy/k8s/*.yaml (python3-kubernetes' API models), the
# ConfigMap's copies of the config and the Fast DDS profile, yamllint and `kubectl kustomize` when
# installed. Seconds, no podman.
add_test(NAME deploy.k8s_manifests COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifests.sh)
set_tests_properties(deploy.k8s_manifests PROPERTIES TIMEOUT 120 LABELS deploy SKIP_RETURN_CODE 77)

# Builds the runtime image from this build's binaries (Containerfile target runtime-prebuilt; the
# base image from a debootstrap rootfs cached in /var/cache/ecoflight), flies the mission of
# deploy/k8s/ecoflight.yaml under podman kube play (one pod per service, a Discovery Server,
# UDP-only DDS), checks the exit codes and the report's touchdown, and removes what it made.
# Measured on 2 cores: about 1.5 min warm, 6-7 min cold (debootstrap, image build); see
# docs/deployment.md. Skipped where podman is not installed. Serialised with the other
# multi-process runs (six DDS processes and podman on two cores).
add_test(NAME deploy.container_kube_play
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_kube_play.sh ${ECOFLIGHT_SERVICES_BUILD_DIR} ${ECOFLIGHT_DEPLOY_WORK_DIR})
set_tests_properties(deploy.container_kube_play PROPERTIES
                     TIMEOUT 1500 LABELS "container;deploy;multiprocess" SKIP_RETURN_CODE 77 RESOURCE_LOCK cosim_cpu)

# The same flight with DDS-Security (issue 9, docs/security.md "Kubernetes"): the manifest is
# deploy/k8s/secure_manifest.py's rendering with fresh credentials (make-pki.sh), one identity per
# pod from ConfigMap copies of its Secrets, multicast discovery (no Discovery Server); every
# service's log must say it ran secured as itself. Same image, conditions and skip as above.
add_test(NAME deploy.container_kube_play_secure
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_kube_play.sh ${ECOFLIGHT_SERVICES_BUILD_DIR} ${ECOFLIGHT_DEPLOY_WORK_DIR}/secure --secure)
# Label `extended` (about 60 s): CI flies the unsecured kube play above and the secured mission
# locally (security_mission); ECOFLIGHT_TEST_EXTENDED=1 scripts/test.sh runs this one too.
set_tests_properties(deploy.container_kube_play_secure PROPERTIES
                     TIMEOUT 1500 LABELS "container;deploy;multiprocess;security;extended" SKIP_RETURN_CODE 77 RESOURCE_LOCK cosim_cpu)

# The mission with one container per service (deploy/containers/run-mission.sh --secure DIR
# --discovery multicast): each container mounts only its own identity; the same checks. Label
# `extended`: scripts/test.sh runs it only with ECOFLIGHT_TEST_EXTENDED=1 (86 s more would take one
# CI run past its budget).
add_test(NAME deploy.container_run_mission_secure
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/container_kube_play.sh ${ECOFLIGHT_SERVICES_BUILD_DIR} ${ECOFLIGHT_DEPLOY_WORK_DIR}/run-mission-secure
                 --run-mission-secure)
set_tests_properties(deploy.container_run_mission_secure PROPERTIES
                     TIMEOUT 1500 LABELS "container;deploy;multiprocess;security;extended" SKIP_RETURN_CODE 77 RESOURCE_LOCK cosim_cpu)
