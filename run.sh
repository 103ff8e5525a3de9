#!/usr/bin/env bash
# volplot's two entry points: `./run.sh demo` renders the demo figure, `./run.sh test` runs
# the tests. Both set up .venv (Python 3.11, pinned packages) the first time and are fast after.
set -euo pipefail
cd "$(dirname "$0")"

PY=${PYTHON:-python3.11}
CACHE=${VOLPLOT_CACHE:-$HOME/.cache/volplot}
VENV=.venv

die() { echo "run.sh: $*" >&2; exit 2; }

setup() {
  command -v "$PY" >/dev/null 2>&1 \
    || die "volplot needs Python 3.11 as '$PY' on PATH (bpy 5.0.1 is built for 3.11 only); install it or set PYTHON=/path/to/python3.11"
  "$PY" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' \
    || die "'$PY' is Python $("$PY" -c 'import platform; print(platform.python_version())'), volplot needs 3.11 (bpy 5.0.1); set PYTHON=/path/to/python3.11"
  local want
  want=$(cat requirements.txt constraints.txt pyproject.toml | sha256sum | cut -c1-16)
  if [ -f "$VENV/.volplot-setup" ] && [ "$(cat "$VENV/.volplot-setup")" = "$want" ]; then
    return
  fi
  echo "run.sh: setting up $VENV (first time: downloads about 1 GB, cached in $CACHE/pip)" >&2
  [ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
  export PIP_CACHE_DIR="$CACHE/pip" PIP_DISABLE_PIP_VERSION_CHECK=1
  "$VENV/bin/python" -m pip install -q -r requirements.txt -c constraints.txt
  "$VENV/bin/python" -m pip install -q --no-deps --no-build-isolation -e .
  system_libs
  echo "$want" > "$VENV/.volplot-setup"
}

# bpy and VTK's offscreen rendering need a few shared libraries that slim images may lack.
system_libs() {
  "$VENV/bin/python" -c 'import bpy' >/dev/null 2>&1 && return
  command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ] \
    || die "bpy cannot load its shared libraries; install libx11-6 libxrender1 libxxf86vm1 libxfixes3 libxi6 libxkbcommon0 libsm6 libgl1 libegl1"
  apt-get update -qq && apt-get install -y -qq libx11-6 libxrender1 libxxf86vm1 libxfixes3 \
    libxi6 libxkbcommon0 libsm6 libice6 libgl1 libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null
}

cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
  demo)
    setup
    exec "$VENV/bin/python" -m volplot demo "$@" ;;
  test)
    setup
    "$VENV/bin/python" -m ruff check .
    markers="unit or bpy"
    if [ "${CI:-}" = true ] || [ "${VOLPLOT_FULL:-}" = 1 ]; then markers="unit or bpy or blender or slow"; fi
    exec "$VENV/bin/python" -m pytest -m "$markers" "$@" ;;
  *)
    die "usage: ./run.sh demo [--out PATH] | ./run.sh test [pytest args]" ;;
esac
