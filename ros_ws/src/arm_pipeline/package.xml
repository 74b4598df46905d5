<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_pipeline</name>
  <version>0.1.0</version>
  <description>Contracts of the pilot-arm pipeline: topic names, QoS, message codecs, diagnostics and markers, the stage protocol and the stage node base.</description>
  <maintainer email="maintainers@pilot-arm-impedance.invalid">Pilot arm impedance maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>arm_rostools</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
