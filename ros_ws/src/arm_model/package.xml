<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_model</name>
  <version>0.1.0</version>
  <description>Musculoskeletal model of a helicopter pilot's arm: 4 bodies, 7 joints, 25 muscles
    (thesis model, minimal coordinates), rigid-body dynamics and URDF export. Pure Python.</description>
  <maintainer email="maintainers@pilot-arm-impedance.invalid">Pilot arm impedance maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
