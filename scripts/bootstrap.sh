#!/usr/bin/env bash
# Set up the workspace on a fresh machine (Python 3.11 and pip, no ROS):
#   1. a virtual environment in .venv/ (git-ignored),
#   2. the pinned requirements (requirements.txt, with every transitive pin in constraints.txt),
#   3. `colcon build` of interfaces/ (the tf2_msgs message package, C and C++ code that the
#      machine's compiler and cmake build) and src/ into build/ and install/ (hexa_dynamics
#      compiles its physics kernels, C, into an extension module), then an import check.
# Each stage runs only when its inputs changed since the last success, so a second run
# with nothing changed does nothing and takes a moment. Source this file's sibling env.sh
# afterwards (or let scripts/main.sh and scripts/test.sh do it).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/.venv"
python="${HEXA_PYTHON:-python3.11}"
command -v "$python" >/dev/null 2>&1 || python=python3

fail() {
  echo "bootstrap: FAILED: $1" >&2
  [ -n "${2:-}" ] && [ -f "$2" ] && { echo "--- last lines of $2 ---" >&2; tail -n 25 "$2" >&2; }
  exit 1
}

stamp_of() { cat "$@" 2>/dev/null | sha256sum | cut -d' ' -f1; }

mkdir -p "$root/log"

# 1. Virtual environment
if [ ! -x "$venv/bin/python" ]; then
  echo "bootstrap: creating virtual environment in .venv/ with $("$python" --version 2>&1)"
  "$python" -m venv "$venv" >"$root/log/bootstrap-venv.log" 2>&1 \
    || fail "could not create the virtual environment with $python (is the venv module installed?)" "$root/log/bootstrap-venv.log"
fi

# 2. Requirements
requirements_stamp="$(stamp_of requirements.txt constraints.txt)"
if [ "$(cat "$venv/.requirements-stamp" 2>/dev/null)" != "$requirements_stamp" ]; then
  echo "bootstrap: installing pinned requirements (log: log/bootstrap-pip.log)"
  "$venv/bin/python" -m pip install --disable-pip-version-check -r requirements.txt -c constraints.txt \
    >"$root/log/bootstrap-pip.log" 2>&1 \
    || fail "pip could not install requirements.txt (see which package it names below)" "$root/log/bootstrap-pip.log"
  "$venv/bin/python" -c 'import rclpy, numpy, scipy, matplotlib, rosbags, mcap, yaml, distributed' >>"$root/log/bootstrap-pip.log" 2>&1 \
    || fail "the requirements installed but do not import (rclpy needs ros-jazzy-rmw-fastrtps-cpp)" "$root/log/bootstrap-pip.log"
  echo "$requirements_stamp" >"$venv/.requirements-stamp"
fi

# 3. colcon build, when anything under interfaces/ or src/, or colcon.meta, changed
build_stamp="$( (cat colcon.meta; find interfaces src -type f ! -path '*/__pycache__/*' ! -name '*.pyc' -print0 \
  | sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$root/install/.build-stamp" 2>/dev/null)" != "$build_stamp" ] || [ ! -f "$root/install/setup.bash" ]; then
  # interfaces/tf2_msgs generates C, C++ and a Python extension, and hexa_dynamics compiles its
  # physics kernels: they need a compiler and cmake.
  command -v "${CC:-cc}" >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 \
    || fail "no C compiler found (cc or gcc; or set CC): interfaces/tf2_msgs and the physics kernels are built from source"
  command -v cmake >/dev/null 2>&1 || fail "cmake not found: interfaces/tf2_msgs is built with ament_cmake"
  echo "bootstrap: colcon build (log: log/bootstrap-colcon.log)"
  (
    # shellcheck disable=SC1091
    source "$venv/bin/activate"
    # The ament_cmake and rosidl wheels keep their CMake packages in the venv.
    export CMAKE_PREFIX_PATH="$venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
    export AMENT_PREFIX_PATH="$venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
    colcon --log-base "$root/log/colcon" build --base-paths interfaces src --build-base build --install-base install \
      --metas colcon.meta --cmake-args -DBUILD_TESTING=OFF
  ) >"$root/log/bootstrap-colcon.log" 2>&1 || fail "colcon build failed" "$root/log/bootstrap-colcon.log"
  # The compiled core must load before anything uses it: a broken build fails here, not in a node.
  (
    # shellcheck disable=SC1091
    source "$venv/bin/activate"
    set +u
    # shellcheck disable=SC1091
    source "$root/install/setup.bash"
    python -m hexa_dynamics.physics.compiled_model
    python -m hexa_dynamics.physics.compiled_turbulence
  ) >"$root/log/bootstrap-kernels.log" 2>&1 || fail "the compiled physics kernels do not load" "$root/log/bootstrap-kernels.log"
  echo "$build_stamp" >"$root/install/.build-stamp"
fi
