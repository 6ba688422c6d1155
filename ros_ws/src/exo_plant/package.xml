<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_plant</name>
  <version>0.1.0</version>
  <description>Plant nodes integrating exoskeleton gait models in lockstep simulated time.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages (keys: the package names released in jazzy/distribution.yaml) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>exo_core</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- pinocchio: released into jazzy (ros-jazzy-pinocchio); the venv has the pip wheel `pin` -->
  <exec_depend>pinocchio</exec_depend>
  <!-- Python libraries (keys: rosdep/python.yaml) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
