cmake_minimum_required(VERSION 3.8)
project(drill_msgs)

# Only the interface files are built here. The Rust crate in this directory
# (Cargo.toml, build.rs, src/) generates its own types from the same files
# and is built by cargo, not by colcon.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TorqueOnBit.msg"
  "msg/StringTorsion.msg"
  "msg/Spectrum.msg"
  "msg/SafetyState.msg"
  "msg/StringProfile.msg"
  "srv/TriggerBrake.srv"
  "srv/ResetTrip.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
