<?xml version="1.0" encoding="UTF-8" ?>
<!-- The participant of a process that starts the suite's nodes (hexa_suite): UDP on 127.0.0.1 only,
     no shared memory, no multicast. Why: hexa_common/ros/loopback_participant.py. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <!-- as many participants as rmw_fastrtps's LOCALHOST range reaches -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hexa_loopback_udp" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports><transport_id>loopback_udp</transport_id></userTransports>
      <builtin>
        <!-- the discovery timing of the workspace's config/fastdds_discovery.xml (a test keeps them equal) -->
        <discovery_config>
          <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
