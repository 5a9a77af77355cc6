<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for the processes spawn_swarm.py starts when the graph
  stays on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, the
  default): fastdds_profile.xml's writer defaults (test_spawner keeps
  them equal), and a shared-memory transport whose ports hold 8192 messages
  instead of 512.

  Before the field shards the world published a tick's N signals back to
  back, and a host drained them more slowly than the world wrote them: at
  N = 1000 with one host a default port overflowed and best effort dropped
  the rest (7-12 repeats in 60 ticks, 15.7 against 37.8 ticks/s with this
  profile). The signals now stay within each host's process; the ports
  keep their room for bursts between processes (a repeat to every drone,
  a foreign flood). For the LOCALHOST range rmw_fastrtps adds its own shared-memory
  and UDP transports after this one; Fast DDS sends through the first
  shared-memory transport that matches, this one, and a port keeps the
  capacity it was created with, so both ends use the larger ports. Other
  ranges (hosts on other machines) use fastdds_profile.xml and Fast DDS's
  built-in transports.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>stig_swarm_shm</transport_id>
      <type>SHM</type>
      <port_queue_capacity>8192</port_queue_capacity>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="stig_swarm_participant" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>stig_swarm_shm</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="stig_swarm_writer" is_default_profile="true">
    <qos>
      <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
    </qos>
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
