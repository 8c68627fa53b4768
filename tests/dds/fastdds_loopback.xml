<?xml version="1.0" encoding="UTF-8"?>
<!-- The Fast DDS side of the tests' DDS environment (tests/dds/dds_env.hpp has Cyclone's):
     UDPv4 on 127.0.0.1 only, no builtin transports (so no shared memory either), no multicast,
     discovery by unicast to 127.0.0.1 over participant ids 0..31 (Cyclone's peer range with
     MaxAutoParticipantIndex 32). This participant takes id 20, inside that range, so Cyclone's
     peer list reaches it too. The domain is the test's (create_participant's argument). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>qservo_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="qservo_test" is_default_profile="true">
      <rtps>
        <name>qservo_fastdds_test</name>
        <userTransports>
          <transport_id>qservo_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <participantID>20</participantID>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
