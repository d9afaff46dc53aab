<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drill_nodes</name>
  <version>0.1.0</version>
  <description>ROS 2 nodes of the drilling simulation in Rust (drill_plant, drill_controller, drill_spectrum) and the drill_sim command line tool.</description>
  <maintainer email="drill-sim@example.com">drill-sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- The nodes speak DDS through the pure-Rust ros2-client (no rcl), and their message types
       come from the drill_msgs crate, a Cargo path dependency on the same source tree. So
       drill_msgs is needed at run time (for rclpy and ros2 tools to read our topics), not to
       build: the colcon-built drill_msgs exports no Rust crate (no rust_packages entry). -->
  <exec_depend>drill_msgs</exec_depend>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
