<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>empact_ws</name>
  <version>0.1.0</version>
  <description>Graph bring-up, the empact CLI, bag recorder and player, efficiency analysis and report, scenarios and parameter sets.</description>
  <maintainer email="empact-cvt@users.noreply.github.com">Empact CVT control stack</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>empact_msgs_py</exec_depend>
  <exec_depend>empact_plant</exec_depend>
  <exec_depend>empact_control</exec_depend>
  <exec_depend>empact_strategy</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
