# Source me from the repo root: `source env.sh`. Puts drill_sim on PATH and the venv in use.
_drill_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$_drill_root/.venv/bin/python" ]; then
  echo "env.sh: run 'make setup' first" >&2
else
  # shellcheck disable=SC1091
  . "$_drill_root/.venv/bin/activate"
  export PATH="$_drill_root/target/release:$PATH"
  export PYTHONPATH="$_drill_root/ros_ws/src/drill_experiments${PYTHONPATH:+:$PYTHONPATH}"
fi
unset _drill_root
