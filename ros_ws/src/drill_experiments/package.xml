<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drill_experiments</name>
  <version>0.1.0</version>
  <description>Scenario scripts, plots and bag analysis for the drill-string simulator.</description>
  <maintainer email="drill-sim@example.com">drill-sim maintainers</maintainer>
  <license>Apache-2.0</license>
  <!-- drill_experiments.live and the programme drive the graph through rclpy. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>drill_msgs</exec_depend>
  <!-- The analysis, batch tools and benchmarks. rosbags and mcap (bag reading) have no rosdep
       key; setup.py's install_requires names them with the rest for pip. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-ruamel.yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
