<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile of every node bringup starts (FASTDDS_DEFAULT_PROFILES_FILE,
  set by tailsitter_bringup.domain.graph_environment unless already set). Only the
  shared-memory transport differs from Fast DDS's built-in default (SHM + UDPv4):

  healthy_check_timeout_ms: how long a writer tolerates a reader process that does not
    consume its port before it declares the port dead and stops delivering to it for good
    (reliable repair cannot help: the transport discards). The default, 1000 ms, cut the
    recorder off from whole writer processes after a 2 s stall (SIGSTOP, standing in for a
    loaded machine) on about half of the runs, losing everything after the stall. 5000 ms
    stays below the sim's lockstep timeout (10 s).
  port_queue_capacity, segment_size: room for about 2 s of the graph's traffic at full speed
    (15 topics at up to 1000 steps/s) while the recorder does not read, so that a stall
    needs no reliable repair at all (default 512 messages, 512 KiB).
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>tailsitter_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
        <port_queue_capacity>32768</port_queue_capacity>
        <healthy_check_timeout_ms>5000</healthy_check_timeout_ms>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>tailsitter_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="tailsitter" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>tailsitter_shm</transport_id>
          <transport_id>tailsitter_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
