# Source this after scripts/bootstrap.sh: the venv, the built workspace and a local-only DDS.
#   source scripts/env.sh
# DDS discovery stays on this machine unless the caller already chose otherwise; pick a
# private ROS_DOMAIN_ID (1-100) per process when running things side by side.
_hexa_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_hexa_root/.venv/bin/activate"
# colcon's setup scripts read unset variables, so source them without `set -u`.
_hexa_nounset=$([[ $- == *u* ]] && echo 1 || true)
set +u
# shellcheck disable=SC1091
source "$_hexa_root/install/setup.bash"
[ -n "$_hexa_nounset" ] && set -u
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Faster DDS discovery (announcements every 0.5 s); see the file for why.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_hexa_root/config/fastdds_discovery.xml}"
export PYTHONUNBUFFERED=1
# The suite's front door, hexa_suite, and the other executables, as commands (ros2 run finds
# them in the same place).
for _hexa_package in hexa_dynamics hexa_control hexa_bench; do
  case ":$PATH:" in *":$_hexa_root/install/$_hexa_package/lib/$_hexa_package:"*) ;;
    *) PATH="$PATH:$_hexa_root/install/$_hexa_package/lib/$_hexa_package" ;; esac
done
export PATH
unset _hexa_package
unset _hexa_root _hexa_nounset
