<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for running the simulator on one host only (scripts/run_scenario.py sets
  FASTRTPS_DEFAULT_PROFILES_FILE to this file unless run with network any).

  * shared-memory transport for data and for discovery between local processes;
  * UDPv4 only on the loopback interface (interface whitelist 127.0.0.1): nothing is sent to other
    interfaces, no multicast leaves the host;
  * initial peers 127.0.0.1 with a peer range wide enough for many participants (one per process:
    7 per turbine in processes mode plus the launcher, a recorder and tools).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>dfig_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>dfig_udp_localhost</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>64</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="dfig_localhost_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>dfig_shm</transport_id>
        <transport_id>dfig_udp_localhost</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
