#!/usr/bin/env bash
# The graph half of `make demo` (run under scripts/loopback.sh): the field graph runs the five
# Table 3.2 scenarios, the lab-rig graph the Table 4.4 sweep and the section 4.12 runs, each
# driven by the product's rclpy scripts and recorded into one bag per run; then `analyze`
# writes OUT/report.md. Nodes are started here and stopped by their PIDs.
#   scripts/demo_graph.sh OUT [REAL_TIME_FACTOR]
set -euo pipefail
out=${1:?usage: demo_graph.sh OUT [REAL_TIME_FACTOR]}
rtf=${2:-10}
mkdir -p "$out/logs"
pids=()
stop_graph() {
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap stop_graph EXIT
# Only the plant declares node.real_time_factor; the others refuse an unknown -p, so it is set
# on the plant alone.
start_graph() {  # PARAMS LABEL
  drill_plant --ros-args --params-file "$1" -p "node.real_time_factor:=$rtf" -p node.lockstep:=true \
    >"$out/logs/$2-drill_plant.log" 2>&1 & pids+=($!)
  for n in drill_controller drill_spectrum; do
    "$n" --ros-args --params-file "$1" >"$out/logs/$2-$n.log" 2>&1 & pids+=($!)
  done
}
echo "== The ROS 2 graph (field set, ${rtf}x real time): run_scenario all =="
start_graph params/field.yaml field
run_scenario all --out "$out/scenarios" --params-file params/field.yaml
stop_graph
echo "== The ROS 2 graph (lab rig, ${rtf}x real time): speed_sweep (Table 4.4 and section 4.12) =="
start_graph params/lab_rig.yaml lab_rig
speed_sweep --out "$out/sweep" --params-file params/lab_rig.yaml
stop_graph
echo "== analyze: spectra, Table 4.6, section 4.12, the report =="
analyze "$out/scenarios" "$out/sweep" --out "$out"
