#!/usr/bin/env bash
# `make up`: the three nodes with one params file, on the caller's ROS_DOMAIN_ID, until Ctrl-C
# (or SIGTERM); then each node is stopped by its PID and waited for.
set -euo pipefail
cd "$(dirname "$0")/.."
params=${1:-params/field.yaml}
[ -f "$params" ] || { echo "up: no params file '$params'" >&2; exit 2; }
set +u  # env.sh (and the ROS setup files it sources) read variables that may be unset
. ./env.sh
set -u
echo "up: drill_plant, drill_controller, drill_spectrum with $params on ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}," \
     "discovery ${ROS_AUTOMATIC_DISCOVERY_RANGE}; Ctrl-C stops them"
pids=()
stop() {
  trap - INT TERM EXIT
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap stop INT TERM EXIT
drill_plant --ros-args --params-file "$params" & pids+=($!)
drill_controller --ros-args --params-file "$params" & pids+=($!)
drill_spectrum --ros-args --params-file "$params" & pids+=($!)
# Any node that exits (a bad params file, say) ends the graph: wait -n returns with it.
wait -n "${pids[@]}" || true
