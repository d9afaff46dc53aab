#!/usr/bin/env bash
# `make up`: the graph (plant, controller, spectrum) with one params file until Ctrl-C (or
# SIGTERM), through the one launcher, drill_launch (drill_experiments.live.launch): a node that
# exits is logged and the others keep running; `--respawn` (and any other drill_launch option
# after PARAMS) restarts it. On the caller's ROS_DOMAIN_ID, so a script in another shell of this
# machine sees the graph; discovery is held to this machine (LOCALHOST).
#   scripts/up.sh [PARAMS] [DRILL_LAUNCH_OPTION...]
set -euo pipefail
cd "$(dirname "$0")/.."
params=${1:-params/field.yaml}
shift || true
[ -f "$params" ] || { echo "up: no params file '$params'" >&2; exit 2; }
set +u  # env.sh (and the ROS setup files it sources) read variables that may be unset
. ./env.sh
set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
exec drill_launch --params "$params" "$@"
