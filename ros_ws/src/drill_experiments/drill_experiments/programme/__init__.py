"""The thesis's experimental programme against a live graph (`experiments`, and the console
scripts `run_scenario` and `speed_sweep` with what they share in `session`). `thesis_values`,
the numbers the thesis publishes, needs no ROS 2 and is read by the analysis too."""
