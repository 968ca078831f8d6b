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
