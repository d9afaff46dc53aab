"""Recorded bags to spectra, thesis tables, figures and a report; no ROS 2 needed."""
