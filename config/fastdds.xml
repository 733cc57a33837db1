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

  Transports: UDPv4 only is asked for, the built-in transports off. This does not
  keep shared memory out: under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (every
  skintrace process) the Jazzy rmw_fastrtps loads this profile and then sets
  use_builtin_transports false itself and adds a shared-memory transport and a UDPv4
  one (rmw_fastrtps_shared_cpp/src/participant.cpp), so every participant opens
  /dev/shm/fastrtps_* files (tests/test_shm_segments.py). A process killed with
  SIGKILL leaves them behind with their locks free; a participant started later then
  logged "RTPS_TRANSPORT_SHM Error: Failed init_port fastrtps_portNNNN:
  open_and_lock_file failed". Every run's start removes those files
  (skintrace_bringup/shm.py: the ones whose lock no process holds). (No interface
  allowlist: LOCALHOST discovery keeps discovery on loopback, and
  tests/test_distributed.py runs nodes in separate network namespaces, which an
  allowlist of 127.0.0.1 cut off.)

  Participants on one host: LOCALHOST discovery has no multicast. The rmw gives its
  UDPv4 transport maxInitialPeersRange 32 and 127.0.0.1 as the only initial peer, so
  a participant announces itself to the discovery ports of participant indices 0-31
  and to those that announced themselves to it; Fast DDS allocates the indices
  host-wide (across domains), and two participants that both hold an index of 32 or
  more never meet. A 10-circuit graph (41 participants with the runner) never
  connected the last circuits' plants to their limiters. Initial peers are expanded
  per transport, so this transport's 64 is the range (GraphSession refuses a graph of
  more participants: graph_session.LOCALHOST_PARTICIPANTS). The cost is one small
  announcement per index every announcement period.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>skintrace_udpv4</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>64</maxInitialPeersRange>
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
