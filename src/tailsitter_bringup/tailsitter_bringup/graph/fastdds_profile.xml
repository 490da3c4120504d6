<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile of every node bringup starts (FASTDDS_DEFAULT_PROFILES_FILE,
  set by tailsitter_bringup.graph.domain.graph_environment, which then runs the nodes with
  ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT so that rmw_fastrtps applies this profile as it
  is). docs/ros.md, "Discovery", has the measurements behind each setting.

  Localhost only, by configuration: one UDPv4 transport restricted to the loopback interface,
  every locator (discovery and data, unicast only, no multicast) on 127.0.0.1, and
  127.0.0.1 as the initial peer, tried at the ports of participant ids 0..31.

  No shared-memory transport. Fast DDS opens a peer process's shared-memory port with a health
  check that, when the peer's listener has not signalled since it was last verified, sleeps a
  third of the port's healthy_check_timeout_ms on the thread that sends: a newcomer (ros2
  CLI, a test's observer) then stalled its discovery for 0.33 s per port (1.7 s with the 5 s
  timeout a stalled recorder needed), and with newcomers coming and going many real-time
  steps came late. Over UDP there is no such check, no segment in /dev/shm, and a recorder
  stopped for seconds loses nothing that the reliable repair and the deep histories
  (topics.DATA_QOS) cannot resend.

  leaseAnnouncement 250 ms (default 3 s): a newcomer's first reply from a graph node can be
  lost (Fast DDS answers the newcomer's first announcement at once, before the newcomer is
  ready to process the answer, and never repeats it), and the newcomer then waited for the
  node's next periodic announcement, up to 3 s. leaseDuration 10 s (default 20 s) keeps
  several announcements per lease.

  receiveBufferSize / sendBufferSize 4 MiB (the OS default is about 200 KiB; Linux caps it at
  net.core.rmem_max / wmem_max, Fast DDS warns and uses what it got): room for the bursts
  of a lockstep graph and of a recorder catching up after a stall.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>tailsitter_udp_localhost</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="tailsitter" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>tailsitter_udp_localhost</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
