<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gearbox_monitor_msgs</name>
  <version>0.1.0</version>
  <description>Messages of the gearbox_monitor condition-monitoring node: predicted vibration bands,
    alarm state, uncertain-parameter updates and stamped measurements. SI units throughout.</description>
  <maintainer email="gearbox_monitor@example.com">gearbox_monitor maintainers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>builtin_interfaces</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
