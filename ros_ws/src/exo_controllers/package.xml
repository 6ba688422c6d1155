<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_controllers</name>
  <version>0.1.0</version>
  <description>Swappable joint-effort controllers (gain-scheduled LQR, PD) for exostack.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages (keys: the package names released in jazzy/distribution.yaml) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>exo_core</exec_depend>
  <exec_depend>exo_plant</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <!-- Python libraries (keys: rosdep/python.yaml) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
