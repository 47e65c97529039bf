# Source me (bash): `source scripts/env.sh`. Puts the msv_planner venv and ROS prefix on the path.
# Run scripts/setup.sh once before.
_msv_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export VIRTUAL_ENV="${MSV_VENV:-$_msv_root/.venv}"
export PATH="$VIRTUAL_ENV/bin:$PATH"
# The venv root is the ROS 2 install prefix (ament index, CMake configs, libraries).
export AMENT_PREFIX_PATH="$VIRTUAL_ENV"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
# Keep DDS discovery on this machine; override before sourcing to talk to other hosts.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
unset _msv_root
