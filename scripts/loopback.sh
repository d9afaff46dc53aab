#!/usr/bin/env bash
# Runs a command (a graph, a demo, a benchmark) with DDS kept on loopback: in a network
# namespace of its own (only `lo`, up with multicast) where `unshare -n` is permitted, else with
# loopback-only discovery; either way on a ROS_DOMAIN_ID of its own and with env.sh sourced.
#   scripts/loopback.sh CMD [ARG...]
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -gt 0 ] || { echo "usage: scripts/loopback.sh CMD [ARG...]" >&2; exit 2; }
# 1-99: the graph tests (scripts/run_ros_tests.sh) take 100-199, so that a graph started here
# beside them (make test runs the pytest suite during the graph tests) never shares their domain.
domain=${ROS_DOMAIN_ID_FOR_TESTS:-$(( (RANDOM % 99) + 1 ))}
cmd=$(printf '%q ' "$@")
inner="set -e; set +u; . ./env.sh; set -u; export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ROS_DOMAIN_ID=$domain; exec $cmd"
if unshare -n true 2>/dev/null; then
  echo "loopback: own network namespace (loopback only), ROS_DOMAIN_ID=$domain" >&2
  exec unshare -n bash -c "ip link set lo up && ip link set lo multicast on && $inner"
else
  echo "loopback: unshare -n is not permitted here; loopback-only discovery, ROS_DOMAIN_ID=$domain" >&2
  exec bash -c "$inner"
fi
