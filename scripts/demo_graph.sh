#!/usr/bin/env bash
# The graph half of `make demo` (run under scripts/loopback.sh): the field graph runs the five
# Table 3.2 scenarios, the lab-rig graph the Table 4.4 sweep and the section 4.12 runs, and a
# graph whose plant runs the distributed string the Aarsnes-Shor well under MAIN.m's stiff PI,
# each driven by the product's rclpy scripts and recorded into one bag per run; then `analyze`
# writes OUT/report.md, with the rig as built's batch prediction from OUT/rig when it is there. Each graph is started by the launcher (drill_launch), which waits for
# every node's ready line, runs the script, and stops the nodes by their PIDs when it ends.
#   scripts/demo_graph.sh OUT [REAL_TIME_FACTOR]
set -euo pipefail
out=${1:?usage: demo_graph.sh OUT [REAL_TIME_FACTOR]}
rtf=${2:-20}
mkdir -p "$out/logs"
# Only the plant declares node.real_time_factor; the others refuse an unknown -p, so it is set
# on the plant alone. Node output goes to OUT/logs/LABEL-NODE.log.
graph() {  # "PARAMS..." LABEL COMMAND...   (several params files: space-separated, in order)
  local label=$2 params=()
  read -ra params <<< "$1"
  shift 2
  drill_launch "${params[@]/#/--params=}" --no-echo \
    --log-dir "$out/logs" --log-prefix "$label" \
    -p "plant:node.real_time_factor=$rtf" -p plant:node.lockstep=true -- "$@"
}
echo "== The ROS 2 graph (field set, ${rtf}x real time): run_scenario all =="
graph params/field.yaml field run_scenario all --out "$out/scenarios" --params-file params/field.yaml
# The rig as built: lab_rig.yaml, then lab_rig_as_built.yaml over it (its drive, string and chain).
echo "== The ROS 2 graph (lab rig as built, ${rtf}x real time): speed_sweep (Table 4.4 and section 4.12) =="
graph "params/lab_rig.yaml params/lab_rig_as_built.yaml" lab_rig speed_sweep --out "$out/sweep" \
  --params-file params/lab_rig.yaml --params-file params/lab_rig_as_built.yaml
echo "== The ROS 2 graph (the distributed string, Aarsnes-Shor Well B, ${rtf}x real time): well_run =="
graph params/aarsnes_shor_well_b.yaml well well_run --out "$out/well" --name well_b_stiff_pi \
  --params-file params/aarsnes_shor_well_b.yaml
echo "== analyze: spectra, Table 4.6, section 4.12, the distributed string, the report =="
# make demo writes the rig as built's batch prediction into OUT/rig first; the report takes it in.
prediction=()
[[ -f "$out/rig/tables.md" ]] && prediction=(--rig-prediction "$out/rig")
analyze "$out/scenarios" "$out/sweep" "$out/well" --out "$out" "${prediction[@]}"
