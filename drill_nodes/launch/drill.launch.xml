<?xml version="1.0"?>
<!-- The drill graph for a full ROS 2 Jazzy install (ros2 launch, from launch_ros):
       ros2 launch drill_nodes drill.launch.xml [params_file:=FILE] [respawn:=true]
     The same nodes, parameters and respawn option as the suite's own launcher (`drill_launch`,
     drill_experiments.live.launch), which `make up` runs and which needs no ros2 CLI. Every node
     is its own process: one that exits is logged and, with respawn:=true, started again after
     respawn_delay; the others keep running (the plant's watchdog ramps the drive down while
     the controller is away). colcon installs this folder to share/drill_nodes/launch/;
     field.yaml beside it is the repository's params/field.yaml (installed as a copy). -->
<launch>
  <arg name="params_file" default="$(dirname)/field.yaml"
       description="ROS 2 parameters file for every node (e.g. params/lab_rig.yaml)"/>
  <arg name="respawn" default="false"
       description="true: start a node again when it exits, the others keep running"/>

  <node pkg="drill_nodes" exec="drill_plant" name="drill_plant" output="screen"
        respawn="$(var respawn)" respawn_delay="1.0">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="drill_nodes" exec="drill_controller" name="drill_controller" output="screen"
        respawn="$(var respawn)" respawn_delay="1.0">
    <param from="$(var params_file)"/>
  </node>
  <node pkg="drill_nodes" exec="drill_spectrum" name="drill_spectrum" output="screen"
        respawn="$(var respawn)" respawn_delay="1.0">
    <param from="$(var params_file)"/>
  </node>
</launch>
