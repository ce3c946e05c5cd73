<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>paddy_bringup</name>
  <version>0.1.0</version>
  <description>Launch descriptions and parameters of the Paddy node graph, a launcher that runs the same YAML launch files where ros2 launch is not installed, and the demo.</description>
  <maintainer email="paddy-dev@example.com">Paddy developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>paddy_bridge</exec_depend>
  <exec_depend>paddy_msgs</exec_depend>
  <exec_depend>paddy_planner</exec_depend>
  <exec_depend>paddy_tracker</exec_depend>
  <exec_depend>paddy_sim</exec_depend>
  <exec_depend>paddy_drivers</exec_depend>
  <exec_depend>paddy_bag</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- On a full ROS install `ros2 launch paddy_bringup sim.launch.yaml` reads the same file. -->
  <exec_depend>launch_yaml</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
