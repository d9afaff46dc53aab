#!/usr/bin/env bash
# Runs the ROS graph tests (tests/ros: the real Rust nodes and Jazzy rclpy) with DDS kept on
# loopback: in a network namespace of their own (only `lo`, brought up with multicast) where
# `unshare -n` is permitted, else with loopback-only discovery on both stacks. Either way on a
# ROS_DOMAIN_ID of this run's own, so other graphs on the machine are neither seen nor disturbed.
set -euo pipefail
cd "$(dirname "$0")/.."
domain=${ROS_DOMAIN_ID_FOR_TESTS:-$(( (RANDOM % 100) + 100 ))}
args=$(printf '%q ' "$@")  # pytest arguments, quoted for the inner shell
# A PYTHONPATH the caller set goes back in front of the colcon overlay's, which env.sh prepends
# (its drill_experiments is a develop install of the checkout it was built from), so a
# run from a git worktree can test that tree's Python: PYTHONPATH=$PWD/ros_ws/src/drill_experiments.
keep_path=${PYTHONPATH:+"export PYTHONPATH=$(printf '%q' "$PYTHONPATH"):\$PYTHONPATH;"}
inner="set -e; . ./env.sh; $keep_path export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=$domain; \
  exec .venv/bin/python -m pytest -q tests/ros $args"
if unshare -n true 2>/dev/null; then
  echo "test-ros: own network namespace (loopback only), ROS_DOMAIN_ID=$domain"
  exec unshare -n bash -c "ip link set lo up && ip link set lo multicast on && $inner"
else
  echo "test-ros: unshare -n is not permitted here; loopback-only discovery, ROS_DOMAIN_ID=$domain"
  exec bash -c "$inner"
fi
