<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_ik</name>
  <version>0.1.0</version>
  <description>Redundant inverse kinematics of the pilot's arm at position, velocity and
    acceleration level (thesis chapter 3.1-3.3), cockpit configurations, and the IK node.</description>
  <maintainer email="maintainers@pilot-arm-impedance.invalid">Pilot arm impedance maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_model</exec_depend>
  <exec_depend>arm_pipeline</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
