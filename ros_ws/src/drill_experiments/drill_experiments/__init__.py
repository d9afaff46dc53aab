"""Experiments, plots and analysis for the drill-string product (the Python side).

One subpackage per concern, so that each imports only what it needs:

- `live`: an rclpy node on the running graph (`DrillGraph`, the recorder, the topic table);
  the one part that needs ROS 2 (rclpy and the drill_msgs interfaces).
- `programme`: the thesis's experimental programme (Tables 3.2 and 4.4, section 4.12) and its
  console scripts `run_scenario` and `speed_sweep`, run through `live`.
- `analysis`: recorded bags to spectra, thesis tables, figures and `report.md` (`analyze`);
  needs no ROS 2.
- `batch`: tools for `drill_sim`'s CSV output (`plot_run`, `maps_table`); needs no ROS 2.
- `bench` and `soak`: the benchmarks and the soak run of `make bench` / `make soak`.
"""
