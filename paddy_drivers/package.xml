<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>paddy_drivers</name>
  <version>0.1.0</version>
  <description>Hardware-facing nodes of the tractor, starting with the vehicle-command watchdog that puts the actuators into their safe state when commands stop coming.</description>
  <maintainer email="paddy-dev@example.com">Paddy developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>paddy_msgs</exec_depend>
  <exec_depend>paddy_bridge</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <!-- python-can, cantools and pyserial come from PyPI with paddy's `devices` extra -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
