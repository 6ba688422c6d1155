<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_tuner</name>
  <version>0.1.0</version>
  <description>Tuners and studies of exostack: optimisers, tuning problems, parameter studies, gait collocation.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages (keys: the package names released in jazzy/distribution.yaml) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>exo_plant</exec_depend>
  <exec_depend>exo_controllers</exec_depend>
  <exec_depend>exo_core</exec_depend>
  <exec_depend>exo_sim</exec_depend>
  <exec_depend>exo_scoring</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- the recorded types: imported, and their .msg files read (with Header and Time) -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <!-- Python libraries (keys: rosdep/python.yaml) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- pip key (python.yaml has no system package for it) -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- No rosdep key exists for these; install them with pip (requirements.in):
       mcap (pip `mcap`; mcap-ros2-support pulls it in), pymoo (pip `pymoo`),
       Dask distributed (pip `distributed`). -->

  <test_depend>python3-pytest</test_depend>
  <!-- pip key: the bag tests read our bags back with rosbags -->
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
