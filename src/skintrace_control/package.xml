<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>skintrace_control</name>
  <version>0.1.0</version>
  <description>LADRC, PID, frequency commander, closed-loop simulation, metrics and Hammerstein identification (pure numpy/scipy), and the ladrc_controller and frequency_commander nodes.</description>
  <maintainer email="skintrace@example.com">skintrace developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>skintrace_infra</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>skintrace_msgs</exec_depend>
  <exec_depend>skintrace_plant</exec_depend>
  <exec_depend>skintrace_protection</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
