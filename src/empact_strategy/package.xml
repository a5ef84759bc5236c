<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>empact_strategy</name>
  <version>0.1.0</version>
  <description>Variogram, pulley-speed and slip references, TC strategy and the drive-cycle driver.</description>
  <maintainer email="empact-cvt@users.noreply.github.com">Empact CVT control stack</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>empact_msgs_py</exec_depend>
  <exec_depend>empact_plant</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
