#!/usr/bin/env bash
# Drive volplot through Blender's real GUI (a window, not -b) in a Debian root, and keep
# X-level screenshots (root needed, for chroot):
#   tools/gui_session.sh trixie out/gui      # Blender 4.3
# The root is tools/real_blender.sh's (~/.cache/volplot/roots/<suite>, $VOLPLOT_ROOTS; built
# by it when missing); Xvfb, xwd and ImageMagick are installed into it when missing. The
# built zip is installed with `blender --command extension install-file` into a fresh user
# config (as `tools/real_blender.sh trixie --as-user` does), then Blender opens a 1600x1000
# window on Xvfb (Mesa's software OpenGL) and runs tests/gui_session.py, which imports a
# synthetic brain with the import operator, opens the sidebar's volplot tab and takes
# screenshots with `xwd -root` (Blender's own screenshot operator gives black images on
# Xvfb). OUTDIR gets facts.json, the PNGs and blender.log. Exit status 0 when Blender quit
# by itself and wrote facts.json; whether the facts are good is for tests/blender/test_gui.py.
set -euo pipefail
cd "$(dirname "$0")/.."
suite=${1:?usage: tools/gui_session.sh trixie|sid OUTDIR}
outdir=${2:?usage: tools/gui_session.sh trixie|sid OUTDIR}
root=${VOLPLOT_ROOTS:-$HOME/.cache/volplot/roots}/$suite
display=${VOLPLOT_GUI_DISPLAY:-77}
if [ ! -x "$root/usr/bin/blender" ]; then
  tools/real_blender.sh "$suite" --collect-only >/dev/null  # builds the root (Blender's)
fi
if [ ! -x "$root/usr/bin/Xvfb" ] || [ ! -x "$root/usr/bin/xwd" ] || [ ! -x "$root/usr/bin/convert" ]; then
  chroot "$root" apt-get -o Acquire::Check-Valid-Until=false update -qq
  DEBIAN_FRONTEND=noninteractive chroot "$root" apt-get install -o \
    Acquire::Check-Valid-Until=false -y -qq --no-install-recommends \
    xvfb x11-apps imagemagick >/dev/null
fi
work=$root/opt/volplot
rm -rf "$work/repo" "$work/dist-gui" "$work/home-gui" "$work/out-gui"
mkdir -p "$work/repo" "$work/out-gui"
git ls-files -z --cached --others --exclude-standard | tar --null -T - -c | tar -x -C "$work/repo"
.venv/bin/python tools/build.py --output-dir "$work/dist-gui" >/dev/null  # fetches the wheels
zip=$(cd "$work/dist-gui" && ls volplot-*-linux_x64.zip)  # one zip per platform
chroot "$root" blender --version 2>/dev/null | head -n 1
chroot "$root" env HOME=/opt/volplot/home-gui blender -b --command extension install-file \
  -r user_default -e "/opt/volplot/dist-gui/$zip"

# Xvfb inside the root, so that Blender, xwd and convert (all in the root) share its socket
rm -f "$root/tmp/.X$display-lock" "$root/tmp/.X11-unix/X$display"
chroot "$root" Xvfb ":$display" -screen 0 1600x1000x24 -nolisten tcp \
  >"$work/out-gui/xvfb.log" 2>&1 &
xvfb=$!
trap 'kill "$xvfb" 2>/dev/null || true; wait "$xvfb" 2>/dev/null || true' EXIT
for _ in $(seq 100); do  # up to 10 s for our server (not another on :$display) to answer
  kill -0 "$xvfb" 2>/dev/null || { echo "Xvfb :$display failed:" >&2
                                   cat "$work/out-gui/xvfb.log" >&2; exit 1; }
  chroot "$root" xwd -root -display ":$display" -silent >/dev/null 2>&1 && break
  sleep 0.1
done
sleep 0.5
kill -0 "$xvfb" 2>/dev/null || { echo "Xvfb :$display exited (another server on :$display?" \
  "set VOLPLOT_GUI_DISPLAY):" >&2; cat "$work/out-gui/xvfb.log" >&2; exit 1; }
start=$(date +%s)
set +e
timeout -k 10 "${VOLPLOT_GUI_TIMEOUT:-660}" chroot "$root" env HOME=/opt/volplot/home-gui \
  DISPLAY=":$display" LIBGL_ALWAYS_SOFTWARE=1 blender --window-geometry 0 0 1600 1000 --enable-event-simulate \
  --python /opt/volplot/repo/tests/gui_session.py -- /opt/volplot/out-gui \
  >"$work/out-gui/blender.log" 2>&1
status=$?
set -e
echo "Blender GUI session: exit $status after $(($(date +%s) - start)) s"
mkdir -p "$outdir"
cp -r "$work/out-gui/." "$outdir/"
tail -n 5 "$outdir/blender.log"
[ "$status" = 0 ] && [ -s "$outdir/facts.json" ]
