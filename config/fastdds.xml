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
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="skintrace_default_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
