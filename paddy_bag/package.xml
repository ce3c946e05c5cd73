<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>paddy_bag</name>
  <version>0.1.0</version>
  <description>Recording the graph to rosbag2 bags with MCAP storage (recorder) and replaying them with their original timing and /clock (player), without rosbag2.</description>
  <maintainer email="paddy-dev@example.com">Paddy developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>paddy_bridge</exec_depend>
  <exec_depend>paddy_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- rosbags, mcap, zstandard and lz4 come from PyPI with paddy's `bag` extra -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
