"""Command-line tools for a running drill graph, in place of ros2cli (not on PyPI): drill_topic
(list, info, echo, hz, pub), drill_param (list, get, set, describe) and drill_service (list, call),
with ros2's argument shapes. Each is also `python -m drill_experiments.cli.topic` and so on."""
