<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>exo_sim</name>
  <version>0.1.0</version>
  <description>Simulation engines of exostack: the headless lockstep loop (the reference) and the batched and compiled engines.</description>
  <maintainer email="exostack@example.com">exostack developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>exo_core</exec_depend>
  <exec_depend>exo_plant</exec_depend>
  <exec_depend>exo_controllers</exec_depend>
  <exec_depend>exo_scoring</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
