# One mission of the Monte Carlo sweep (docs/deployment.md, "Monte Carlo sweep"): the template that
# deploy/k8s/sweep.py fills in for each (payload mass, gust seed). The whole mission in one pod:
# every service is a container, on the pod's own DDS domain, with its own Discovery Server on the
# pod's loopback, so missions share nothing and run side by side.
#
# A Job: the one-shot services end with the flight; the discovery server and the trajectory
# optimizer run under ecoflight-sidecar, which stops them once the mission's (and the plant's)
# heartbeats say they ended, so the pod, and the Job, completes by itself. The plant's command waits
# for the other services' heartbeats first (an init container would hold the whole pod).
# sweep.py replaces: the names (example), ECOFLIGHT_DOMAIN_ID and the ConfigMap's mission.yaml
# (deploy/config/mission.yaml + the payload mass and the gust model); sweep.sh runs the result through
# kube_play_compat.py (Job -> Pod) for podman. The mission prints its phase table and touchdown line
# (kubectl logs); under podman, sweep.sh copies its report directory out of the container.
apiVersion: v1
kind: ConfigMap
metadata:
  name: ecoflight-sweep-example
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: sweep
    ecoflight/mission: example
data:
  mission.yaml: |
    version: 1
  fastdds-udp.xml: |
    <!-- deploy/containers/fastdds-udp.xml -->
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ecoflight-sweep-example
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: sweep
    ecoflight/mission: example
spec:
  backoffLimit: 0
  activeDeadlineSeconds: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: sweep
        ecoflight/mission: example
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 10
      volumes:
        - name: config
          configMap:
            name: ecoflight-sweep-example
      containers:
        - name: discovery-server
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-sidecar", "plant,energy_monitor,cruise_regulator,mission", "ecoflight-discovery-server", "11811"]
          env: &env
            - name: ECOFLIGHT_DOMAIN_ID
              value: "0"
            - name: ROS_DISCOVERY_SERVER
              value: "127.0.0.1:11811"
            - name: FASTRTPS_DEFAULT_PROFILES_FILE
              value: /etc/ecoflight/fastdds-udp.xml
            - name: ECOFLIGHT_CONFIG
              value: /etc/ecoflight/mission.yaml
          volumeMounts: &mounts
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
        - name: trajectory-optimizer
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-sidecar", "mission", "ecoflight-trajectory-optimizer", "-c", "/etc/ecoflight/mission.yaml"]
          env: *env
          volumeMounts: *mounts
        - name: energy-monitor
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-energy-monitor", "-c", "/etc/ecoflight/mission.yaml"]
          env: *env
          volumeMounts: *mounts
        - name: cruise-regulator
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-cruise-regulator", "-c", "/etc/ecoflight/mission.yaml"]
          env: *env
          volumeMounts: *mounts
        - name: mission
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-mission", "-c", "/etc/ecoflight/mission.yaml", "--report-dir", "/var/lib/ecoflight/report"]
          env: *env
          volumeMounts: *mounts
        - name: plant
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command:
            - sh
            - -c
            - >-
              ecoflight-status -c /etc/ecoflight/mission.yaml
              --wait trajectory_optimizer,energy_monitor,cruise_regulator,mission --timeout 600 -q
              && exec ecoflight-plant -c /etc/ecoflight/mission.yaml
          env: *env
          volumeMounts: *mounts
