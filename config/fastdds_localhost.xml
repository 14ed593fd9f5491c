<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS profile for every process of the project: UDP transport bound to 127.0.0.1 only,
     and no built-in transports, so that no DDS packet can leave loopback.
     ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST already limits discovery to this machine; this
     whitelist also closes the interfaces that setting leaves open. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>aj_udp_loopback</transport_id>
      <type>UDPv4</type>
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
</profiles>
