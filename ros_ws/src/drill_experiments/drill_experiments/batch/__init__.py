"""Tools for `drill_sim`'s batch output (CSV runs and stick-slip maps); no ROS 2 needed."""
