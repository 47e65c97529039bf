#!/usr/bin/env bash
# Idempotent set-up of msv_planner on Debian 12 + Python 3.11:
#   1. the virtual environment .venv (created with python3.11 if missing, reused otherwise);
#   2. the pinned requirements (re-installed only when requirements.txt changes);
#   3. the interface package msv_planner_msgs, built with cmake into the venv prefix
#      (rebuilt only when its sources change);
#   4. msv_planner itself, editable (pip install -e .), with its console scripts.
# Each step keeps a content-hash stamp in .venv/.msv_stamps. Set MSV_FORCE=1 to redo everything.
# Ends by printing the environment that scripts/env.sh exports.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${MSV_VENV:-$ROOT/.venv}"
PYTHON_BIN="${MSV_PYTHON:-python3.11}"
STAMPS="$VENV/.msv_stamps"
cd "$ROOT"

log() { printf '[setup] %s\n' "$*" >&2; }

# hash_of FILE... : one hash of the names and contents of the given files.
hash_of() {
  local f
  for f in "$@"; do
    if [ -f "$f" ]; then printf '%s\n' "$f" && cat "$f"; fi
  done | sha256sum | cut -d' ' -f1
}

stamp_ok() { [ "${MSV_FORCE:-0}" != 1 ] && [ -f "$STAMPS/$1" ] && [ "$(cat "$STAMPS/$1")" = "$2" ]; }
stamp_set() { mkdir -p "$STAMPS"; printf '%s\n' "$2" >"$STAMPS/$1"; }

t0=$SECONDS

# 0. system tools for the interface build (Debian); installed only when missing and we are root.
missing=()
for tool in cmake gcc g++ make; do command -v "$tool" >/dev/null || missing+=("$tool"); done
if [ "${#missing[@]}" -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    log "installing cmake and a C/C++ compiler (missing: ${missing[*]})"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq cmake g++ make >/dev/null
  else
    log "missing ${missing[*]}: install cmake, gcc, g++ and make (Debian: apt-get install cmake g++)"
    exit 1
  fi
fi

# 1. venv
if [ ! -x "$VENV/bin/python" ]; then
  command -v "$PYTHON_BIN" >/dev/null || { log "$PYTHON_BIN not found"; exit 1; }
  log "creating $VENV with $PYTHON_BIN"
  "$PYTHON_BIN" -m venv "$VENV"
fi
PY="$VENV/bin/python"
"$PY" -c 'import sys; assert sys.version_info[:2] == (3, 11), sys.version' \
  || { log "$VENV is not a Python 3.11 venv"; exit 1; }

# 2. requirements
req_hash="$(hash_of requirements.txt)"
if stamp_ok requirements "$req_hash"; then
  log "requirements up to date"
else
  log "installing requirements.txt"
  mkdir -p build
  if ! "$PY" -m pip install --disable-pip-version-check -r requirements.txt \
    >build/pip-requirements.log 2>&1; then
    grep -v "is ignored: it is neither a file nor a directory" build/pip-requirements.log \
      | tail -n 40 >&2
    log "pip install -r requirements.txt failed (full log: build/pip-requirements.log)"
    exit 1
  fi
  stamp_set requirements "$req_hash"
fi

# The venv root is the ROS install prefix (lib/, share/ament_index, share/<pkg>/cmake).
export AMENT_PREFIX_PATH="$VENV"
export CMAKE_PREFIX_PATH="$VENV"
export PATH="$VENV/bin:$PATH"

# 3. msv_planner_msgs (cmake configure / build / install into the venv prefix)
mapfile -t msg_files < <(find msv_planner_msgs -type f | LC_ALL=C sort)
msgs_hash="$(hash_of "${msg_files[@]}" requirements.txt)"
if stamp_ok msgs "$msgs_hash" && "$PY" -c 'import msv_planner_msgs.action' 2>/dev/null; then
  log "msv_planner_msgs up to date"
else
  log "building msv_planner_msgs"
  build="$ROOT/build/msv_planner_msgs"
  rm -rf "$build"
  mkdir -p "$build"
  if ! {
    cmake -S msv_planner_msgs -B "$build" \
      -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_INSTALL_PREFIX="$VENV" \
      -DCMAKE_PREFIX_PATH="$VENV" \
      -DPython3_EXECUTABLE="$PY" \
      -DBUILD_TESTING=OFF &&
      cmake --build "$build" --parallel "$(nproc)" &&
      cmake --install "$build"
  } >"$build.log" 2>&1; then
    tail -n 40 "$build.log" >&2
    log "msv_planner_msgs build failed (full log: $build.log)"
    exit 1
  fi
  "$PY" -c 'import msv_planner_msgs.action, msv_planner_msgs.srv, msv_planner_msgs.msg'
  stamp_set msgs "$msgs_hash"
fi

# 4. msv_planner (editable, with its console scripts)
pkg_hash="$(hash_of pyproject.toml setup.py package.xml)-$ROOT"
if stamp_ok package "$pkg_hash" && [ -x "$VENV/bin/msv_planner_node" ] \
  && "$PY" -c 'import msv_planner' 2>/dev/null; then
  log "msv_planner (editable) up to date"
else
  log "installing msv_planner (editable)"
  mkdir -p build
  if ! "$PY" -m pip install --disable-pip-version-check --no-deps --no-build-isolation -e . \
    >build/pip-editable.log 2>&1; then
    tail -n 40 build/pip-editable.log >&2
    log "pip install -e . failed (full log: build/pip-editable.log)"
    exit 1
  fi
  stamp_set package "$pkg_hash"
fi

# 5. ament share layout. Editable wheels carry no data_files, so link the sources in place (like
#    colcon --symlink-install): get_package_share_directory("msv_planner") then sees live files.
share="$VENV/share/msv_planner"
mkdir -p "$share" "$VENV/share/ament_index/resource_index/packages"
cp resource/msv_planner "$VENV/share/ament_index/resource_index/packages/msv_planner"
ln -sfn "$ROOT/package.xml" "$share/package.xml"
ln -sfn "$ROOT/config" "$share/config"
ln -sfn "$ROOT/msv_planner/systems/data" "$share/urdf"

# 6. the compiled geodesic solvers of the built-in systems (cached by a fingerprint of the system
#    and of the generating code in ~/.cache/msv_planner/newton, or $MSV_PLANNER_SOLVER_CACHE):
#    seconds when they are there, a few minutes from nothing (the UR5's is 6 MB of C).
# (the files newton.system_fingerprint digests; the solvers are compiled lazily where this misses one)
solver_hash="$(hash_of msv_planner/metric/newton.py msv_planner/metric/newton_driver.c \
  msv_planner/metric/lanes.py msv_planner/metric/action.py msv_planner/metric/shooting.py \
  msv_planner/metric/shooting_se3.py msv_planner/geometry/_kernels.py \
  msv_planner/geometry/_operator.py msv_planner/systems/symbolic.py msv_planner/systems/recursion.py)"
if stamp_ok solvers "$solver_hash"; then
  log "geodesic solvers up to date"
else
  log "compiling the geodesic solvers of the built-in systems (once; a few minutes from nothing)"
  if ! "$PY" -m msv_planner.metric.newton >build/solvers.log 2>&1; then
    tail -n 20 build/solvers.log >&2
    log "compiling the geodesic solvers failed (full log: build/solvers.log)"
    exit 1
  fi
  stamp_set solvers "$solver_hash"
fi

log "done in $((SECONDS - t0)) s"
cat <<ENV
# msv_planner environment (source scripts/env.sh to get it):
VIRTUAL_ENV=$VENV
AMENT_PREFIX_PATH=$VENV
CMAKE_PREFIX_PATH=$VENV
PATH=$VENV/bin:\$PATH
ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
ENV
