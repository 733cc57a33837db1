<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS defaults of every skintrace process (FASTRTPS_DEFAULT_PROFILES_FILE, set by
  scripts/env.sh, the runner and the tests unless already set).

  Reliable writers announce what they hold with a periodic heartbeat; readers
  acknowledge in answer. Fast DDS's default period is 3 s, so a node that waits for
  its last samples to be acknowledged before it exits (the plant at the end of a
  run) waited 0-3 s (1.1-1.5 s measured) for the next heartbeat. 50 ms keeps that
  wait at about one loopback round trip; the cost is one small heartbeat per reliable
  writer every 50 ms while it has unacknowledged samples.
  The ROS QoS of every endpoint (reliability, durability, depth) still comes from
  the node (RMW_FASTRTPS_USE_QOS_FROM_XML is not set).

  Transports: UDPv4 only, the built-in transports (shared memory among them)
  off. (No interface allowlist: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST keeps
  discovery on loopback, and tests/test_distributed.py runs nodes in separate
  network namespaces, which an allowlist of 127.0.0.1 cut off.) A process killed with SIGKILL (the fault
  campaign's restarts, a crash) leaves its shared-memory segments and port locks
  in /dev/shm; a participant started later then logged "RTPS_TRANSPORT_SHM Error:
  Failed init_port fastrtps_port7031: open_and_lock_file failed" and, once in
  about a hundred restarts of the 20x campaign, was never discovered (the
  restarted controller waited 180 s for its link). FASTDDS_BUILTIN_TRANSPORTS=UDPv4
  (scripts/env.sh) did not turn shared memory off with the wheels' Fast DDS: two
  nodes still opened /dev/shm/fastrtps_* segments; with this profile they open
  none (measured 2026-12-16). The cost: lockstep `./skintrace up --duration-s
  20000` ran 244-280 steps/s against 289-298 with shared memory (same run, two
  each, a loaded machine).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>skintrace_udpv4</transport_id>
      <type>UDPv4</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="skintrace_participant" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>skintrace_udpv4</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <data_writer profile_name="skintrace_default_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
