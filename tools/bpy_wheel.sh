#!/usr/bin/env bash
# The fidelity and label-map tests of the bpy tier on another bpy wheel (default 4.2.23,
# the 4.2 LTS), in its own venv under the cache ($VOLPLOT_CACHE, else ~/.cache/volplot):
#   tools/bpy_wheel.sh [VERSION] [pytest args]
# The 4.2 wheel ships no OpenVDB Python module, so it cannot write grids: the same tests run
# first on the 5.0 wheel (.venv) with a fresh grid cache, which writes every grid file
# (named by content), then on the other wheel, which renders those very files.
set -euo pipefail
cd "$(dirname "$0")/.."
version=${1:-4.2.23}
[ $# -gt 0 ] && shift
cache=${VOLPLOT_CACHE:-$HOME/.cache/volplot}
venv=$cache/venvs/bpy-$version
if ! "$venv/bin/python" -c 'import bpy' >/dev/null 2>&1; then
  rm -rf "$venv" && python3.11 -m venv "$venv"
  { grep -v '^bpy==' requirements.txt; echo "bpy==$version"; } > "$venv/requirements.txt"
  PIP_CACHE_DIR=$cache/pip PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install \
    -q -r "$venv/requirements.txt" -c constraints.txt
fi
PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install -q --no-deps \
  --no-build-isolation -e .  # this checkout, wherever it is
grids=$(mktemp -d)
trap 'rm -rf "$grids"' EXIT
# the CT phantom's air (-1000 HU) gets a ring on 4.x (compat.py), which makes other files;
# the border trap writes a grid itself
tests=(tests/bpy/test_fidelity_user_tf.py tests/bpy/test_fidelity.py tests/bpy/test_labels.py
       -k "not phantom and not border_trap")
VOLPLOT_TEST_GRIDS=$grids .venv/bin/python -m pytest -q -p no:cacheprovider "${tests[@]}" >/dev/null
VOLPLOT_CACHE=$grids .venv/bin/python -c \
  'from volplot.build_probe import probe_volume; from volplot.scene import grid_file
grid_file(probe_volume())'  # the build probe's grid, which the probe does not cache
"$venv/bin/python" -c 'import bpy; print("Blender", bpy.app.version_string)'
VOLPLOT_TEST_GRIDS=$grids exec "$venv/bin/python" -m pytest -q -p no:cacheprovider "${tests[@]}" "$@"
