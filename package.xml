<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gearbox_monitor</name>
  <version>0.1.0</version>
  <description>Herringbone gearbox vibration monitor: a rotordynamic finite-element model, polynomial
    chaos bands and Bayesian calibration behind a ROS 2 condition-monitoring node
    (gearbox_monitor_node). A Rust binary on ros2-client: `gearbox_monitor install --prefix DIR`
    lays out this package without a ROS build tool.</description>
  <maintainer email="gearbox_monitor@example.com">gearbox_monitor maintainers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <exec_depend>gearbox_monitor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- share/gearbox_monitor/launch/gearbox_monitor.launch.py -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
