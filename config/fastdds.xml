<?xml version="1.0" encoding="UTF-8"?>
<!--
  The Fast DDS participant profile of every RaapWaste node: raapwaste_runtime.node_main, the
  launcher and the tests set FASTRTPS_DEFAULT_PROFILES_FILE to this file unless it is set.
  Why: a 640x480 rgb8 frame is 921,600 bytes, larger than Fast DDS's default 512 KiB shared
  memory segment, so it went over UDP fragments with 208 KiB socket buffers, and best-effort
  subscribers (sensor-data QoS) lost 10-45 % of the frames. A 32 MiB segment keeps every local
  frame in shared memory; UDP (discovery, other hosts) gets 4 MiB buffers. Initial
  announcements for 3 s and a 1 s lease announcement make nodes started together find each other
  at once (the default repeats an announcement only every 3 s). UDP is allowed on the loopback
  interface only, so discovery stays on this host as ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  asks (a profile with its own transports replaces the one that variable would configure).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>shm_large_frames</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
        <port_queue_capacity>256</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>udp_large_buffers</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="raapwaste_large_frames" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <initialAnnouncements>
              <count>30</count>
              <period><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>shm_large_frames</transport_id>
          <transport_id>udp_large_buffers</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
