<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_bringup</name>
  <version>0.1.0</version>
  <description>Scenarios of exostack runs, the graph they make, launch files and exo.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>exo_plant</exec_depend>
  <exec_depend>exo_controllers</exec_depend>
  <exec_depend>exo_core</exec_depend>
  <exec_depend>exo_bag</exec_depend>
  <exec_depend>exo_scoring</exec_depend>
  <exec_depend>exo_sim</exec_depend>
  <exec_depend>exo_tuner</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- The launch files only; nothing else here needs them. -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
