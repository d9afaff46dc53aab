# The graph's topics and services: the one table that the nodes (drill_ros::topics), the
# recorder's defaults, the DDS Security permissions (scripts/security/make_keystore.sh) and the
# Python side (drill_experiments.live.topics) read. Names are absolute, as REP-144 resolves
# them in the default namespace.
#
# qos: stream (reliable keep-last 1000, volatile), spectra (reliable keep-last 10),
#      latched (transient-local depth 1), clock (reliable keep-last 1).
# record: in drill_bag record's default set (`drill_bag record` without topics).
topics:
  - name: /joint_states
    type: sensor_msgs/msg/JointState
    qos: stream
    publishers: [drill_plant]
    subscribers: [drill_controller, drill_spectrum]
    record: true
    description: top_drive_joint and bit_joint; position [rad], velocity [rad/s], effort = motor torque and torque on bit [N m]
  - name: /drill/torque_on_bit
    type: drill_msgs/msg/TorqueOnBit
    qos: stream
    publishers: [drill_plant]
    subscribers: [drill_controller]
    record: true
    description: the whole contact torque on the bit (rock and, on the lab rig, the brake); on the rig also the brake force commanded and applied [N]
  - name: /drill/string_torsion
    type: drill_msgs/msg/StringTorsion
    qos: stream
    publishers: [drill_plant]
    subscribers: [drill_spectrum]
    record: true
    description: twist angle theta_bit - theta_top [rad] and string torque [N m]
  - name: /drill/weight_on_bit
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [drill_plant]
    subscribers: []
    record: true
    description: the WOB acting at the bit [N]
  - name: /drill/string_profile
    type: drill_msgs/msg/StringProfile
    qos: spectra
    publishers: [drill_plant]
    subscribers: []
    record: true
    description: on a distributed string (string.model distributed) only, at node.profile_rate; angular speed, torque and stuck cells against measured depth
  - name: /drill/spectrum/bit_speed
    type: drill_msgs/msg/Spectrum
    qos: spectra
    publishers: [drill_spectrum]
    subscribers: []
    record: true
    description: sliding-window amplitude spectrum of bit speed, its peak and stick-slip severity
  - name: /drill/spectrum/string_torsion
    type: drill_msgs/msg/Spectrum
    qos: spectra
    publishers: [drill_spectrum]
    subscribers: []
    record: true
    description: sliding-window amplitude spectrum of string torsion
  - name: /drill/speed_setpoint
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [operator]
    subscribers: [drill_controller]
    record: true
    description: top-drive speed setpoint [rad/s]
  - name: /drill/wob_command
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [operator]
    subscribers: [drill_controller]
    record: true
    description: weight-on-bit command [N]
  - name: /drill/drive_command
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [drill_controller]
    subscribers: [drill_plant]
    record: true
    description: the controller's drive command, by the plant's drive.kind; armature voltage [V] on dc_motor (the field), the speed loop's input V_in [V] on speed_loop (the rig), the motor torque [N m] on torque_source (the distributed string)
  - name: /drill/wob_applied
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [drill_controller]
    subscribers: [drill_plant]
    record: true
    description: the WOB command after WOB regulation [N]
  - name: /drill/brake_relief
    type: std_msgs/msg/Float64
    qos: stream
    publishers: [drill_controller]
    subscribers: [drill_plant]
    record: true
    description: how far WOB regulation eases the lab rig's brake [N] (wob_regulation.eases brake), sent when it changes; the plant presses with the commanded force less this, never below 0
  - name: /drill/active_schedule
    type: std_msgs/msg/String
    qos: latched
    publishers: [drill_controller]
    subscribers: []
    record: false
    description: the active controller and its gains, as YAML
  - name: /drill/safety
    type: drill_msgs/msg/SafetyState
    qos: latched
    publishers: [drill_plant]
    subscribers: []
    record: true
    description: normal, watchdog or tripped, and why
  - name: /clock
    type: rosgraph_msgs/msg/Clock
    qos: clock
    publishers: [drill_plant]
    subscribers: []
    record: false
    description: simulated time, when node.publish_clock is on (replay regenerates it)
services:
  - name: /drill/trigger_brake
    type: drill_msgs/srv/TriggerBrake
    server: drill_plant
    clients: [operator]
    description: apply the brake (sudden or ramp) or release it
  - name: /drill/reset_trip
    type: drill_msgs/srv/ResetTrip
    server: drill_plant
    clients: [operator]
    description: clear a latched trip once its cause has gone
