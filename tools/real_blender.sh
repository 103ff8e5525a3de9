#!/usr/bin/env bash
# Run the bpy-tier tests inside a real Blender from Debian (root needed, for debootstrap):
#   tools/real_blender.sh trixie     # Blender 4.3
#   tools/real_blender.sh sid        # Blender 5.x
#   tools/real_blender.sh trixie --as-user
# The root is cached in ~/.cache/volplot/roots/<suite> ($VOLPLOT_ROOTS); the library and its pure-Python
# wheels are copied in fresh each run. Extra arguments go to pytest.
# --as-user instead installs the built zip with `blender --command extension install-file`
# into a fresh user config and runs tests/user_session.py (the README's blocks and
# examples/, twice) in that Blender, with no library on sys.path; it prints FACTS.
set -euo pipefail
cd "$(dirname "$0")/.."
suite=${1:?usage: tools/real_blender.sh trixie|sid [pytest args]}
shift
root=${VOLPLOT_ROOTS:-$HOME/.cache/volplot/roots}/$suite
apt_opts=(-o Acquire::Check-Valid-Until=false -y -qq --no-install-recommends)
if [ ! -x "$root/usr/bin/blender" ]; then
  command -v debootstrap >/dev/null || { apt-get update -qq; apt-get install -y -qq debootstrap; }
  mkdir -p "$root"
  debootstrap --variant=minbase "$suite" "$root" http://deb.debian.org/debian >/dev/null
  chroot "$root" apt-get -o Acquire::Check-Valid-Until=false update -qq
  DEBIAN_FRONTEND=noninteractive chroot "$root" apt-get install "${apt_opts[@]}" \
    blender python3-openvdb python3-numpy python3-pytest python3-pil \
    xvfb x11-apps imagemagick >/dev/null  # the last three for tools/gui_session.sh
fi
work=$root/opt/volplot
rm -rf "$work" && mkdir -p "$work/site" "$work/repo"
git ls-files -z --cached --others --exclude-standard | tar --null -T - -c | tar -x -C "$work/repo"
cp -r addon "$work/site/volplot"
.venv/bin/python tools/build.py --validate >/dev/null  # fetches the pinned wheels
for wheel in wheels/*-none-any.whl wheels/*-cp313-*manylinux*x86_64*.whl; do  # this Blender's
  python3 -c "import sys, zipfile; zipfile.ZipFile(sys.argv[1]).extractall(sys.argv[2])" \
    "$wheel" "$work/site"
done
if [ "${1:-}" = "--as-user" ]; then
  .venv/bin/python tools/build.py --output-dir "$work/dist" >/dev/null
  zip=$(cd "$work/dist" && ls volplot-*-linux_x64.zip)  # one zip per platform
  user=(env HOME=/opt/volplot/home blender -b)
  chroot "$root" blender --version 2>/dev/null | head -n 1
  chroot "$root" "${user[@]}" --command extension install-file -r user_default -e \
    "/opt/volplot/dist/$zip"
  chroot "$root" "${user[@]}" --python-exit-code 1 --python \
    /opt/volplot/repo/tests/user_session.py -- /opt/volplot/repo
  # the command line inside Blender, exactly as README.md gives it
  mkdir -p "$work/out"
  chroot "$root" "${user[@]}" --python-exit-code 1 --python-expr \
    "import sys, volplot.cli; sys.exit(volplot.cli.main(sys.argv[sys.argv.index('--') + 1:]))" \
    -- render "exp(-4*(x*x + y*y + z*z))" --voxels 24 --size 48x48 --samples 2 --colorbar \
    --scalebar -o /opt/volplot/out/fig.pdf
  echo "CLI exit $? $(stat -c %s "$work/out/fig.pdf" 2>/dev/null) $(stat -c %s \
    "$work/out/fig.pdf.json" 2>/dev/null)"
  exit 0
fi
tests=(tests/bpy/test_fidelity.py tests/bpy/test_guest.py tests/bpy/test_scene.py
       tests/bpy/test_vertical_slice.py tests/bpy/test_framing.py
       tests/bpy/test_placement.py tests/bpy/test_labels.py tests/bpy/test_lit.py
       tests/bpy/test_outputs.py tests/bpy/test_culled_render.py tests/bpy/test_workers_bpy.py
       tests/bpy/test_ui.py)
args=$(python3 -c 'import json, sys; print(json.dumps(sys.argv[1:]))' -q -p no:cacheprovider \
       "${tests[@]}" "$@")
chroot "$root" blender --version 2>/dev/null | head -n 1
exec chroot "$root" env HOME=/tmp VOLPLOT_CACHE=/tmp/volplot-cache bash -c \
  "cd /opt/volplot/repo && blender -b --factory-startup --python-exit-code 1 --python-expr \
  'import sys, pytest; sys.path[:0] = [\"/opt/volplot/site\"]; sys.exit(pytest.main($args))'"
