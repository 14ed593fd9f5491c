# Source me (POSIX sh, bash, zsh):  . ros2_ws/activate.sh   or   source ros2_ws/activate.sh
# Gives a shell in which rclpy, aj_msgs, every node executable and the `aj` command line work.
# Run `make build` (or `make run` / `make test`) once first: it creates .venv and ros2_ws/install.
if [ -n "${BASH_SOURCE:-}" ]; then
  _aj_ws=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
elif [ -n "${ZSH_VERSION:-}" ]; then
  _aj_ws=$(cd "$(dirname "${(%):-%x}")" && pwd)
elif [ -n "${AJ_ROOT:-}" ]; then
  _aj_ws="$AJ_ROOT/ros2_ws"
else
  _aj_ws="$(pwd)/ros2_ws"  # plain sh cannot tell where a sourced file is: source it from the top
fi
_aj_root=$(dirname "$_aj_ws")
_aj_venv=${AJ_VENV:-$_aj_root/.venv}
if [ ! -x "$_aj_venv/bin/python" ] || [ ! -f "$_aj_ws/install/setup.sh" ]; then
  echo "activate.sh: $_aj_venv or $_aj_ws/install is missing: run 'make build' in $_aj_root" >&2
else
  export AJ_ROOT="$_aj_root"
  export VIRTUAL_ENV="$_aj_venv"
  case ":$PATH:" in *":$_aj_venv/bin:"*) ;; *) PATH="$_aj_venv/bin:$PATH" ;; esac
  export AMENT_PREFIX_PATH="$_aj_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_aj_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
  COLCON_CURRENT_PREFIX="$_aj_ws/install" . "$_aj_ws/install/setup.sh"
  # The aj command line, and a `ros2 run` stand-in where no ROS 2 command line is installed.
  case ":$PATH:" in *":$_aj_ws/install/aj_bringup/lib/aj_bringup:"*) ;;
    *) PATH="$_aj_ws/install/aj_bringup/lib/aj_bringup:$PATH" ;; esac
  if ! command -v ros2 >/dev/null 2>&1; then PATH="$PATH:$_aj_root/scripts/bin"; fi
  export PATH
  # Loopback only: no DDS packet leaves this machine (see docs/faults-and-qos.md, "Network").
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_aj_root/config/fastdds_localhost.xml"
  export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
  export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-0}
  export PYTHONUNBUFFERED=1
fi
unset _aj_ws _aj_root _aj_venv
