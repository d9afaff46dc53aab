"""Experiments, plots and analysis for the drill-string product (the Python side)."""
