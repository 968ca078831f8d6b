# ecoflight on Kubernetes: the whole delivery mission, one workload per service (docs/deployment.md,
# "Kubernetes"). The same file flies under `podman kube play` on one machine: deploy/k8s/kube-play.sh
# (podman 4.3 has no Job kind and no Service DNS names: kube_play_compat.py rewrites those first).
#
#   long-running (Deployment, restartPolicy Always): the Fast DDS Discovery Server (behind the
#     Service ecoflight-discovery) and the trajectory optimizer (a stateless request/reply server:
#     the mission re-sends a request whose reply timed out, which a restarted optimizer answers);
#   one-shot (Job, restartPolicy Never, backoffLimit 0): the plant, energy monitor, cruise regulator
#     and mission. They end with the flight (exit 0). A restarted participant cannot rejoin a
#     lockstep run half-way, so a failure fails the Job instead of re-running one service.
#
# Every container reads the config and the Fast DDS profile from the ConfigMap ecoflight-config
# (copies of deploy/config/mission.yaml and deploy/containers/fastdds-udp.xml; the manifests test
# checks that they match) and its environment from ecoflight-env. Readiness is the service's own
# heartbeat (ecoflight-status --wait). The plant waits in an init container until the other four
# report up, as deploy/local/ecoflight-launch does, then drives the run. The mission writes its
# report to the volume claim ecoflight-report.
#
# Real cluster: push the image to a registry the nodes can pull from and set it with kustomize
# (kustomization.yaml here: `kubectl apply -k deploy/k8s` after `kustomize edit set image`).
apiVersion: v1
kind: ConfigMap
metadata:
  name: ecoflight-config
  labels:
    app.kubernetes.io/part-of: ecoflight
data:
  mission.yaml: |
    # The paper's delivery flight (docs/mission.md): take-off from the pad at Three Crosses Regional
    # Hospital (x = 0), cruise along the corridor at 200 m with the airspeed regulator (eqs. 8-9), and
    # landing on the pad at Memorial Medical Center (x = 6070.21 m). Lockstep: deterministic, as fast as
    # the machine allows; the plant waits for the energy monitor, the regulator and the mission, and
    # the mission holds the plant's step while a plan is computed. The run ends when the mission does.
    version: 1
    sim:
      time_mode: lockstep
      duration_s: 0                  # until the mission ends (landed or aborted) ...
      end_with: "mission"            # ... which ends the plant's run (also in real time)
      lockstep_wait_for: "energy_monitor,cruise_regulator,mission"
      plant_state_reliable: true     # the monitor gets every state; the plant waits for it at the regulator's ticks only
    plant:
      initial_mode: idle             # on the origin pad, motors at rest
      ground_contact: true
    cruise_regulator:
      trigger_time_s: 0              # engages as soon as the mission hands over to cruise
  fastdds-udp.xml: |
    <?xml version="1.0" encoding="UTF-8"?>
    <!-- ecoflight in containers and pods: UDPv4 is the only transport, shared memory is off.
         Fast DDS otherwise picks shared memory for a peer on the same host, and each container has
         its own /dev/shm (its own IPC namespace), so that data never arrives and nothing is logged:
         the lockstep just times out. UDP works between containers, pods and nodes alike; discovery
         is left to ROS_DISCOVERY_SERVER (a Fast DDS Discovery Server) or to multicast.
         Loaded from FASTRTPS_DEFAULT_PROFILES_FILE (the image sets it; Kubernetes mounts this file
         from the ecoflight-config ConfigMap). docs/deployment.md, "Containers". -->
    <dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
      <profiles>
        <transport_descriptors>
          <transport_descriptor>
            <transport_id>ecoflight_udp</transport_id>
            <type>UDPv4</type>
          </transport_descriptor>
        </transport_descriptors>
        <participant profile_name="ecoflight_udp_only" is_default_profile="true">
          <rtps>
            <userTransports><transport_id>ecoflight_udp</transport_id></userTransports>
            <useBuiltinTransports>false</useBuiltinTransports>
          </rtps>
        </participant>
      </profiles>
    </dds>
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: ecoflight-env
  labels:
    app.kubernetes.io/part-of: ecoflight
data:
  # Clients of the Discovery Server, by its Service's name (under podman kube play, the server's
  # pod carries that name: kube_play_compat.py).
  ROS_DISCOVERY_SERVER: "ecoflight-discovery:11811"
  # UDP only: each pod has its own /dev/shm, and Fast DDS' shared-memory transport fails silently
  # between pods (deploy/containers/fastdds-udp.xml).
  FASTRTPS_DEFAULT_PROFILES_FILE: /etc/ecoflight/fastdds-udp.xml
  ECOFLIGHT_CONFIG: /etc/ecoflight/mission.yaml
  ECOFLIGHT_DOMAIN_ID: "0"
  ECOFLIGHT_LOG_LEVEL: info
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: ecoflight-report
  labels:
    app.kubernetes.io/part-of: ecoflight
spec:
  accessModes: ["ReadWriteOnce"]
  resources:
    requests:
      storage: 64Mi
---
apiVersion: v1
kind: Service
metadata:
  name: ecoflight-discovery
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: discovery-server
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: discovery-server
  ports:
    - name: dds-discovery
      protocol: UDP
      port: 11811
      targetPort: 11811
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: ecoflight-discovery
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: discovery-server
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/part-of: ecoflight
      app.kubernetes.io/component: discovery-server
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: discovery-server
    spec:
      restartPolicy: Always
      terminationGracePeriodSeconds: 10
      containers:
        - name: discovery-server
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          # A wrapper of fast-discovery-server that forwards SIGTERM (as PID 1 it would ignore it).
          command: ["ecoflight-discovery-server", "11811"]
          ports:
            - name: dds-discovery
              containerPort: 11811
              protocol: UDP
          resources:
            requests:
              cpu: 50m
              memory: 32Mi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: ecoflight-trajectory-optimizer
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: trajectory-optimizer
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/part-of: ecoflight
      app.kubernetes.io/component: trajectory-optimizer
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: trajectory-optimizer
    spec:
      restartPolicy: Always
      terminationGracePeriodSeconds: 10
      containers:
        - name: trajectory-optimizer
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-trajectory-optimizer", "-c", "/etc/ecoflight/mission.yaml"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          readinessProbe:
            exec:
              command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml", "--wait", "trajectory_optimizer",
                        "--timeout", "8", "-q"]
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 10
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
          resources:
            requests:
              cpu: 500m
              memory: 256Mi
      volumes:
        - name: config
          configMap:
            name: ecoflight-config
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ecoflight-energy-monitor
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: energy-monitor
spec:
  backoffLimit: 0
  activeDeadlineSeconds: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: energy-monitor
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 10
      containers:
        - name: energy-monitor
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-energy-monitor", "-c", "/etc/ecoflight/mission.yaml"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          readinessProbe:
            exec:
              command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml", "--wait", "energy_monitor",
                        "--timeout", "8", "-q"]
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 10
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
          resources:
            requests:
              cpu: 200m
              memory: 64Mi
      volumes:
        - name: config
          configMap:
            name: ecoflight-config
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ecoflight-cruise-regulator
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: cruise-regulator
spec:
  backoffLimit: 0
  activeDeadlineSeconds: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: cruise-regulator
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 10
      containers:
        - name: cruise-regulator
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-cruise-regulator", "-c", "/etc/ecoflight/mission.yaml"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          readinessProbe:
            exec:
              command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml", "--wait", "cruise_regulator",
                        "--timeout", "8", "-q"]
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 10
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
          resources:
            requests:
              cpu: 200m
              memory: 64Mi
      volumes:
        - name: config
          configMap:
            name: ecoflight-config
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ecoflight-mission
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: mission
spec:
  backoffLimit: 0
  activeDeadlineSeconds: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: mission
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 10
      containers:
        - name: mission
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          # stdout: the phase table and the touchdown line (kubectl logs job/ecoflight-mission).
          command: ["ecoflight-mission", "-c", "/etc/ecoflight/mission.yaml", "--report-dir", "/var/lib/ecoflight/report"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          readinessProbe:
            exec:
              command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml", "--wait", "mission",
                        "--timeout", "8", "-q"]
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 10
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
            - name: report
              mountPath: /var/lib/ecoflight/report
          resources:
            requests:
              cpu: 200m
              memory: 64Mi
      volumes:
        - name: config
          configMap:
            name: ecoflight-config
        - name: report
          persistentVolumeClaim:
            claimName: ecoflight-report
---
apiVersion: batch/v1
kind: Job
metadata:
  name: ecoflight-plant
  labels:
    app.kubernetes.io/part-of: ecoflight
    app.kubernetes.io/component: plant
spec:
  backoffLimit: 0
  activeDeadlineSeconds: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: ecoflight
        app.kubernetes.io/component: plant
    spec:
      restartPolicy: Never
      terminationGracePeriodSeconds: 10
      initContainers:
        # The plant drives the lockstep run and gives its participants sim.startup_timeout_s: start
        # it only when the others' heartbeats say they are up (the optimizer's image may still be
        # pulling on a fresh node).
        - name: wait-for-services
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml",
                    "--wait", "trajectory_optimizer,energy_monitor,cruise_regulator,mission", "--timeout", "600"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
      containers:
        - name: plant
          image: localhost/ecoflight:latest
          imagePullPolicy: IfNotPresent
          command: ["ecoflight-plant", "-c", "/etc/ecoflight/mission.yaml"]
          envFrom:
            - configMapRef:
                name: ecoflight-env
          readinessProbe:
            exec:
              command: ["ecoflight-status", "-c", "/etc/ecoflight/mission.yaml", "--wait", "plant",
                        "--timeout", "8", "-q"]
            initialDelaySeconds: 2
            periodSeconds: 10
            timeoutSeconds: 10
          volumeMounts:
            - name: config
              mountPath: /etc/ecoflight
              readOnly: true
          resources:
            requests:
              cpu: 500m
              memory: 64Mi
      volumes:
        - name: config
          configMap:
            name: ecoflight-config
