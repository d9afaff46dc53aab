# Source me from the repo root: `source env.sh`. Puts drill_sim on PATH and the venv in use, and
# makes the shell a ROS 2 Jazzy one: the venv is the ROS prefix (rclpy from PyPI wheels) and
# ros_ws/install (drill_msgs, drill_experiments, built by `make setup-ros`) is overlaid on it.
_drill_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")" && pwd)"
if [ ! -x "$_drill_root/.venv/bin/python" ]; then
  echo "env.sh: run 'make setup' first" >&2
else
  # shellcheck disable=SC1091
  . "$_drill_root/.venv/bin/activate"
  export PATH="$_drill_root/target/release:$PATH"
  # ament_index lookups (rclpy's type support, rmw) and builds search AMENT_PREFIX_PATH; the
  # wheels' .pth bootstrapper sets LD_LIBRARY_PATH for the venv's own libraries by itself.
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
  case ":${CMAKE_PREFIX_PATH:-}:" in
    *":$VIRTUAL_ENV:"*) ;;
    *) export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;;
  esac
  # The colcon overlay: AMENT_PREFIX_PATH, CMAKE_PREFIX_PATH, PYTHONPATH, LD_LIBRARY_PATH for
  # every package in ros_ws/install. The POSIX variant works in bash and zsh alike.
  if [ -f "$_drill_root/ros_ws/install/local_setup.sh" ]; then
    COLCON_CURRENT_PREFIX="$_drill_root/ros_ws/install"
    # shellcheck disable=SC1091
    . "$_drill_root/ros_ws/install/local_setup.sh"
    unset COLCON_CURRENT_PREFIX
    # drill_experiments' console scripts (run_scenario, speed_sweep, analyze, plot_run,
    # drill_launch, drill_topic, drill_param, drill_service) live where `ros2 run` finds them;
    # on PATH they are also plain commands.
    export PATH="$_drill_root/ros_ws/install/drill_experiments/lib/drill_experiments:$PATH"
    # colcon trims the separator it leaves when a variable was empty, except where the Python it
    # runs saw the variable set: the wheels' bootstrapper sets LD_LIBRARY_PATH for that Python,
    # so an unset one comes back as "<install>/drill_msgs/lib:", and an empty entry means ".".
    LD_LIBRARY_PATH="${LD_LIBRARY_PATH#:}"
    export LD_LIBRARY_PATH="${LD_LIBRARY_PATH%:}"
  else
    echo "env.sh: no ros_ws/install yet; run 'make setup-ros' for drill_msgs in Python" >&2
  fi
  # DDS discovery stays on this machine unless the caller already chose otherwise.
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
fi
unset _drill_root
