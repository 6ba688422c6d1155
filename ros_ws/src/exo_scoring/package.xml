<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_scoring</name>
  <version>0.1.0</version>
  <description>Scores of exostack runs from a bag or a trajectory: tracking and effort metrics, walker9's falls and Table 2, prosthesis3's energy and penalties, their plots.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>exo_core</exec_depend>
  <exec_depend>exo_plant</exec_depend>
  <exec_depend>exo_controllers</exec_depend>
  <exec_depend>exo_bag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pillow: matplotlib's PillowWriter writes the skeleton's GIF (exo plot) -->
  <exec_depend>python3-pil</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
