<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>skintrace_protection</name>
  <version>0.1.0</version>
  <description>Protection of a skintrace heating circuit that does not depend on the controller: the independent temperature limiter, ground-fault supervision and heater health.</description>
  <maintainer email="skintrace@example.com">skintrace developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>skintrace_infra</exec_depend>
  <exec_depend>skintrace_field</exec_depend>
  <exec_depend>skintrace_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
