"""The running graph as an rclpy script sees it: `graph` (DrillGraph, the recorder) and
`rclpy_tools` import rclpy and the drill_msgs interfaces; `topics`, the graph's table of topic
and service names, needs no ROS 2."""
