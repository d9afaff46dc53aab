#!/usr/bin/env bash
# timed.sh FILE NAME COMMAND...: runs COMMAND and appends one line to FILE: its name, wall
# time and exit status. `make test` and .ci/run print FILE as the run's time breakdown.
set -u
file=$1 name=$2
shift 2
start=$(date +%s%N)
"$@"
rc=$?
ms=$(( ($(date +%s%N) - start) / 1000000 ))
printf '%-12s %5d.%01d s  rc %d\n' "$name" $((ms / 1000)) $(((ms % 1000) / 100)) "$rc" >>"$file"
exit "$rc"
