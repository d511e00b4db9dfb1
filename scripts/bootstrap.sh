#!/usr/bin/env bash
# Set up everything the HESA twin needs, idempotently, then build the colcon workspace.
#
#   scripts/bootstrap.sh            # create/reuse the Python environment, build if sources changed
#
# The Python environment lives outside the clone, keyed by a hash of requirements.lock, the
# base Python and ENV_LAYOUT below, so a fresh clone on a machine that already ran it reuses it (seconds), and a
# changed pin builds a new one beside it.
#
# ROS 2 Jazzy comes from one of two places:
#   * a system install (/opt/ros/jazzy/setup.bash): sourced, the environment sees its Python
#     packages, and only the non-ROS pins are installed;
#   * otherwise the ros-* wheels from PyPI pinned in requirements.lock (HESA_USE_WHEELS=1 forces
#     this even when a system install exists).
#
# Environment knobs: HESA_ENV_DIR (where the environment goes), HESA_PYTHON (base interpreter,
# default python3), HESA_USE_WHEELS=1, HESA_FORCE_BUILD=1, HESA_BROWSER_TESTS=0 (do not install
# Debian's chromium for the headless web-viewer test, tests/test_viewer_browser.py).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LOCK="$ROOT/requirements.lock"
PYTHON="${HESA_PYTHON:-python3}"
# the workspace's packages; the interfaces (hesa_msgs) are built apart, below
WORKSPACE_PACKAGES=(hesa_twin_pkg hesa_optimizer_pkg hesa_rig_pkg hesa_viewer_pkg hesa_bringup)

log() { printf '[bootstrap] %s\n' "$*" >&2; }
die() { printf '[bootstrap] error: %s\n' "$*" >&2; exit 1; }

if [[ -f /opt/ros/jazzy/setup.bash && "${HESA_USE_WHEELS:-0}" != 1 ]]; then
  ROS_SOURCE=system
else
  ROS_SOURCE=wheels
fi

# Bump when the way the environment is made changes (not for build-step edits).
ENV_LAYOUT=1
key="$( { cat "$LOCK"; echo "layout $ENV_LAYOUT $("$PYTHON" -V 2>&1)"; } | sha256sum | cut -c1-16)-$ROS_SOURCE"
ENV_DIR="${HESA_ENV_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/hesa-twin/env-$key}"
STAMP="$ENV_DIR/.hesa-env-complete"

ensure_ament_package() {
  # ament_package is not on PyPI; Debian's python3-ament-package provides it. Only that one
  # package is exposed to the environment (a folder holding a link to it, on a .pth line).
  local py="$ENV_DIR/bin/python"
  if "$py" -c 'import ament_package' 2>/dev/null; then return; fi
  local deb_dir=/usr/lib/python3/dist-packages/ament_package
  if [[ ! -d "$deb_dir" ]]; then
    command -v apt-get >/dev/null || die "ament_package missing and no apt-get to install it"
    [[ "$(id -u)" == 0 ]] || die "run 'sudo apt-get install python3-ament-package' once, then retry"
    log "installing Debian's python3-ament-package"
    if ! apt-get install -y -q python3-ament-package >/dev/null 2>&1; then
      apt-get update -q >/dev/null
      apt-get install -y -q python3-ament-package >/dev/null
    fi
  fi
  local links="$ENV_DIR/hesa-debian-links"
  mkdir -p "$links"
  ln -sfn "$deb_dir" "$links/ament_package"
  local site
  site="$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
  echo "$links" > "$site/hesa-ament-package.pth"
  "$py" -c 'import ament_package' || die "ament_package still not importable"
}

fix_wheel_cmake_paths() {
  # The wheels' exported CMake files name the wheel builder's include directories.
  local py="$ENV_DIR/bin/python" inc npinc
  inc="$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
  npinc="$("$py" -c 'import numpy; print(numpy.get_include())')"
  grep -rlZ '/opt/python/cp311-cp311' "$ENV_DIR/share" --include='*.cmake' 2>/dev/null \
    | xargs -0 -r sed -i \
      -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$npinc#g" \
      -e "s#/opt/python/cp311-cp311/include/python3.11#$inc#g"
}

create_env() {
  log "creating the Python environment in $ENV_DIR (ROS 2 from: $ROS_SOURCE)"
  rm -rf "$ENV_DIR"
  mkdir -p "$(dirname "$ENV_DIR")"
  local venv_flags=()
  local reqs="$ENV_DIR/requirements.txt"
  if [[ "$ROS_SOURCE" == system ]]; then
    venv_flags+=(--system-site-packages)
  fi
  "$PYTHON" -m venv "${venv_flags[@]}" "$ENV_DIR"
  if [[ "$ROS_SOURCE" == system ]]; then
    grep -v '# ros-wheel' "$LOCK" > "$reqs"
  else
    cp "$LOCK" "$reqs"
  fi
  "$ENV_DIR/bin/python" -m pip install -q --disable-pip-version-check -r "$reqs"
  if [[ "$ROS_SOURCE" == wheels ]]; then
    ensure_ament_package
    fix_wheel_cmake_paths
  fi
  date -u +%FT%TZ > "$STAMP"
}

ensure_browser() {
  # Optional: Debian's chromium for tests/test_viewer_browser.py (the test skips without it).
  # Only as root with apt-get; skipped quietly otherwise or when already installed.
  [[ "${HESA_BROWSER_TESTS:-1}" != 0 ]] || return 0
  command -v chromium >/dev/null && return 0
  command -v apt-get >/dev/null && [[ "$(id -u)" == 0 ]] || return 0
  log "installing Debian's chromium for the headless viewer test (HESA_BROWSER_TESTS=0 skips)"
  if ! apt-get install -y -q chromium >/dev/null 2>&1; then
    apt-get update -q >/dev/null 2>&1 || true
    apt-get install -y -q chromium >/dev/null 2>&1 \
      || log "chromium not installed (apt-get failed); the browser test will skip"
  fi
}

[[ -f "$STAMP" ]] || create_env
ensure_browser
ln -sfn "$ENV_DIR" "$ROOT/.venv"

# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh" --no-workspace

# hesa_msgs, the one CMake package, takes most of a build (70-110 s here). It is built once per
# environment and interface content, from a copy of its files, into the environment's folder
# (outside the clone, like the environment), and the workspace overlays that install: a fresh
# clone of the same interfaces reuses it. The workspace builds the Python packages only.
cd "$ROOT"
msgs_key="$(git ls-files -co --exclude-standard -- hesa_msgs | sort | xargs -r sha1sum \
  | sha1sum | cut -c1-16)"
MSGS_DIR="$ENV_DIR/hesa-msgs-$msgs_key"

build_msgs() {
  # Under a lock: two bootstraps at once (two clones) build it once. The folder is only used
  # once its stamp exists, so an interrupted build is redone, not half-used.
  exec 9>"$ENV_DIR/.hesa-msgs.lock"
  flock 9
  if [[ "${HESA_FORCE_BUILD:-0}" != 1 && -f "$MSGS_DIR/.hesa-msgs-complete" ]]; then
    exec 9>&-
    return
  fi
  log "building the interfaces (hesa_msgs) into $MSGS_DIR"
  local start
  start=$(date +%s)
  rm -rf "$MSGS_DIR"
  mkdir -p "$MSGS_DIR/src"
  git ls-files -co --exclude-standard -z -- hesa_msgs | xargs -0 cp --parents -t "$MSGS_DIR/src"
  if ! (cd "$MSGS_DIR" && colcon --log-base log build --base-paths src \
      --event-handlers console_direct- console_start_end- \
      --cmake-args -DBUILD_TESTING=OFF -Wno-dev) > "$MSGS_DIR/hesa-build.out" 2>&1; then
    tail -n 60 "$MSGS_DIR/hesa-build.out" >&2
    die "hesa_msgs build failed (full output: $MSGS_DIR/hesa-build.out)"
  fi
  rm -rf "$MSGS_DIR/build"      # the installed files are copies; the build tree is not needed
  date -u +%FT%TZ > "$MSGS_DIR/.hesa-msgs-complete"
  exec 9>&-
  log "interfaces built in $(( $(date +%s) - start )) s"
}
build_msgs
# scripts/env.sh sources this prefix before the workspace's own
mkdir -p install
echo "$MSGS_DIR/install" > install/.hesa-msgs-prefix.tmp
mv -f install/.hesa-msgs-prefix.tmp install/.hesa-msgs-prefix
set +u
# shellcheck disable=SC1091
source "$MSGS_DIR/install/local_setup.bash"
set -u

# Build only when something colcon installs changed since the last build (a colcon no-op still
# costs seconds). With --symlink-install the Python modules are linked, not copied, so edits to
# <pkg>/<pkg>/**.py need no rebuild; interfaces, setup files, resources and data files do.
# (the environment's path is part of it: installed scripts name its python in their shebang)
build_key="$( { echo "$key $ENV_DIR $MSGS_DIR"; git ls-files -co --exclude-standard -- "${WORKSPACE_PACKAGES[@]}" \
  | grep -Ev '^hesa_[a-z_]+/hesa_[a-z_]+/.*\.py$' | sort | xargs -r sha1sum; } \
  | sha1sum | cut -c1-16)"
if [[ "${HESA_FORCE_BUILD:-0}" != 1 && -f install/.hesa-build-key \
      && "$(cat install/.hesa-build-key)" == "$build_key" ]]; then
  log "workspace up to date"
  exit 0
fi
log "building the workspace (colcon)"
mkdir -p log
start=$(date +%s)
# a workspace built before the interfaces moved out holds its own hesa_msgs, which would
# shadow the shared one
rm -rf build/hesa_msgs install/hesa_msgs
if ! colcon --log-base log build --symlink-install --base-paths "${WORKSPACE_PACKAGES[@]}" \
    --event-handlers console_direct- console_start_end- \
    --cmake-args -DBUILD_TESTING=OFF -Wno-dev > log/hesa-build.out 2>&1; then
  tail -n 60 log/hesa-build.out >&2
  die "colcon build failed (full output: log/hesa-build.out)"
fi
echo "$build_key" > install/.hesa-build-key
log "built in $(( $(date +%s) - start )) s"
