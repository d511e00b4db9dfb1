# shellcheck shell=bash
# Source this to get the HESA environment in the current shell:
#   source scripts/env.sh            # Python environment + ROS 2 + the built workspace
#   source scripts/env.sh --no-workspace
# scripts/bootstrap.sh must have run once (it creates .venv, a link to the environment).
_hesa_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [[ ! -e "$_hesa_root/.venv/bin/python" ]]; then
  echo "HESA environment missing: run scripts/bootstrap.sh first" >&2
  return 1 2>/dev/null || exit 1
fi
_hesa_env="$(cd "$_hesa_root/.venv" && pwd -P)"
case $- in *u*) _hesa_nounset=1 ;; *) _hesa_nounset= ;; esac
set +u  # ROS setup files read unset variables
if [[ -f /opt/ros/jazzy/setup.bash && "${HESA_USE_WHEELS:-0}" != 1 ]]; then
  # shellcheck disable=SC1091
  source /opt/ros/jazzy/setup.bash
fi
export VIRTUAL_ENV="$_hesa_env"
export PATH="$_hesa_env/bin:$PATH"
# The ros-* wheels install ROS packages into the environment's prefix.
export AMENT_PREFIX_PATH="$_hesa_env${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$_hesa_env${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
# Exposure: loopback-only by default. The Fast DDS profile binds nothing beyond 127.0.0.1
# (shared memory + loopback UDP, unicast discovery); discovery is left to it (SUBNET:
# rmw_fastrtps' LOCALHOST would open sockets of its own on every interface). HESA_NETWORK=1
# before sourcing opens the graph to the LAN (a live rig elsewhere): Fast DDS defaults.
# The domain is ROS_DOMAIN_ID as set by the user, else ROS's default 0 (docs/ros-interfaces.md).
if [[ "${HESA_NETWORK:-0}" == 1 ]]; then
  if [[ "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" == */fastdds_loopback.xml ]]; then
    unset FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE
  fi
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-SUBNET}"
else
  export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$_hesa_root/hesa_bringup/config/fastdds_loopback.xml}"
  export FASTDDS_DEFAULT_PROFILES_FILE="$FASTRTPS_DEFAULT_PROFILES_FILE"
  if [[ "$FASTRTPS_DEFAULT_PROFILES_FILE" == */fastdds_loopback.xml ]]; then
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
  fi
fi
export PYTHONUNBUFFERED=1
if [[ "${1:-}" != --no-workspace ]]; then
  # the interfaces, built once per environment outside the clone (scripts/bootstrap.sh)
  if [[ -f "$_hesa_root/install/.hesa-msgs-prefix" ]]; then
    _hesa_msgs="$(cat "$_hesa_root/install/.hesa-msgs-prefix")"
    # shellcheck disable=SC1091
    [[ -f "$_hesa_msgs/local_setup.bash" ]] && source "$_hesa_msgs/local_setup.bash"
    unset _hesa_msgs
  fi
  if [[ -f "$_hesa_root/install/local_setup.bash" ]]; then
    # shellcheck disable=SC1091
    source "$_hesa_root/install/local_setup.bash"
  fi
fi
[[ -n "$_hesa_nounset" ]] && set -u
unset _hesa_root _hesa_env _hesa_nounset
