#!/usr/bin/env bash
# `make up`: the graph (plant, controller, spectrum) and the operator station (drill_bridge: the
# web panel and the Foxglove bridge, whose URLs it prints) with its params files until Ctrl-C (or
# SIGTERM), through the one launcher, drill_launch (drill_experiments.live.launch): a node that
# exits is logged and the others keep running; `--respawn` (and any other drill_launch option
# after PARAMS) restarts it. On the caller's ROS_DOMAIN_ID, so a script in another shell of this
# machine sees the graph; discovery is held to this machine (LOCALHOST).
#   scripts/up.sh [PARAMS] [DRILL_LAUNCH_OPTION...]
set -euo pipefail
cd "$(dirname "$0")/.."
# PARAMS may name several files, space-separated, applied in order (a later one overriding):
#   make up PARAMS="params/lab_rig.yaml params/lab_rig_as_built.yaml"
files=${1:-params/field.yaml}
shift || true
params=()
for f in $files; do
  [ -f "$f" ] || { echo "up: no params file '$f'" >&2; exit 2; }
  params+=(--params "$f")
done
set +u  # env.sh (and the ROS setup files it sources) read variables that may be unset
. ./env.sh
set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec drill_launch "${params[@]}" --nodes plant,controller,spectrum,bridge "$@"
