<?xml version="1.0" encoding="UTF-8"?>
<!--
  A Fast DDS profile for camera images between processes of one machine (rgbd-rbf's tests use
  it; see docs/robots.md): shared memory with segments that hold whole 640x480 frames, UDP on
  the loopback only for discovery, and a writer heartbeat of 100 ms, so that a sample lost when
  the machine is loaded is resent within a frame or three instead of seconds later.
  Use it in every process of the pipeline: FASTRTPS_DEFAULT_PROFILES_FILE=<this file>.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>rgbd_rbf_shm</transport_id>
      <type>SHM</type>
      <segment_size>16777216</segment_size>
      <port_queue_capacity>1024</port_queue_capacity>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>rgbd_rbf_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="rgbd_rbf_camera" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>rgbd_rbf_shm</transport_id>
        <transport_id>rgbd_rbf_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="rgbd_rbf_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
