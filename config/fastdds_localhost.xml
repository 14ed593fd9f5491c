<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile for every process of the project (ros2_ws/activate.sh selects it).
     - UDP transport bound to 127.0.0.1 only, and no built-in transports, so that no DDS packet
       can leave loopback. ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST already limits discovery to
       this machine; this whitelist also closes the interfaces that setting leaves open.
     - A 4 MiB socket receive buffer: a reader that falls behind under load (the recorder)
       would otherwise overflow the default buffer and lose datagrams.
     - Writers send a heartbeat every 0.1 s instead of 3 s, so a lost datagram of a reliable
       topic is repaired at once rather than seconds later (a gap holds back every later sample
       of that topic, and a writer that exits before the repair takes them with it). -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>aj_udp_loopback</transport_id>
      <type>UDPv4</type>
      <receiveBufferSize>4194304</receiveBufferSize>
      <sendBufferSize>4194304</sendBufferSize>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="aj_loopback_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>aj_udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="aj_default_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>100000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
