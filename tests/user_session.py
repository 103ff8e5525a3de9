"""A user's session, run inside a Blender (the bpy module or a real binary) in which the
built extension is installed the way a user installs it:

    blender -b --python tests/user_session.py -- REPO [--install ZIP]

``--install`` installs and enables the zip first with Blender's own operator (for the bpy
module, whose command line has no ``--command``). Then, in a temporary working folder and
twice in this one process: the README's Python blocks as written, and each script in
``examples/`` as ``blender -b --python script.py -- --quick --out …`` runs it. Prints one
line ``FACTS {json}`` for the test to read; the user's own scene and the extension's
files are recorded before and after.
"""

import contextlib
import importlib
import io
import json
import os
import pkgutil
import re
import runpy
import sys
import tempfile
import traceback
from pathlib import Path

import bpy  # isort: skip  (bpy first: it puts addon_utils on the path)
import addon_utils  # noqa: E402, F401

args = sys.argv[sys.argv.index("--") + 1:]
repo = Path(args[0])
if "--install" in args:
    bpy.ops.extensions.package_install_files(filepath=args[args.index("--install") + 1],
                                             repo="user_default", enable_on_install=True)

facts = {"errors": []}
pkg = next((a.module for a in bpy.context.preferences.addons if a.module.endswith(".volplot")),
           None)
facts["package"] = pkg
ext_root = Path(sys.modules[pkg].__file__).parent
wheel_dirs = [Path(p) for p in sys.path if "extensions" in p and ".local" in p]


def wheel_entries() -> int:
    return sum(len(list(d.iterdir())) for d in wheel_dirs if d.is_dir())


def user_scene_state() -> dict:
    return {s.name: sorted(o.name for o in s.objects) for s in bpy.data.scenes
            if not s.name.startswith("volplot")}


facts["addons_before"] = sorted(bpy.context.preferences.addons.keys())
facts["wheel_entries_before"] = wheel_entries()
facts["user_scenes_before"] = user_scene_state()
user_scene = bpy.context.scene
user_scene.render.resolution_x, user_scene.render.resolution_y = 1234, 567
user_scene.render.filepath = "//user_frames/"
facts["window_scene_before"] = user_scene.name

blocks = re.findall(r"```python\n(.*?)```", (repo / "README.md").read_text(), re.S)
examples = sorted((repo / "examples").glob("*.py"))
work = Path(tempfile.mkdtemp(prefix="volplot-user-"))
os.chdir(work)
(work / "out").mkdir()
facts["rounds"] = []
for round_ in range(2):
    done = {}
    namespace = {"__name__": "__main__"}
    for k, code in enumerate(blocks):
        try:
            with contextlib.redirect_stdout(io.StringIO()) as out:
                exec(compile(code, f"README.md block {k}", "exec"), namespace)  # our own docs
            done[f"readme{k}"] = out.getvalue()[-400:]
        except Exception:
            facts["errors"].append(f"round {round_} README block {k}: "
                                   f"{traceback.format_exc()[-1500:]}")
    for script in examples:
        target = work / "out" / f"{script.stem}-{round_}.png"
        sys.argv = [str(script), "--", "--quick", "--out", str(target)]
        try:
            with contextlib.redirect_stdout(io.StringIO()) as out:
                runpy.run_path(str(script), run_name="__main__")
            done[script.stem] = out.getvalue()[-400:]
        except SystemExit as exc:
            if exc.code:
                facts["errors"].append(f"round {round_} {script.name}: exit {exc.code}")
        except Exception:
            facts["errors"].append(f"round {round_} {script.name}: "
                                   f"{traceback.format_exc()[-1500:]}")
        facts.setdefault("images", []).append(target.stat().st_size if target.exists() else 0)
    facts["rounds"].append(done)

for name in ("figure.png", "blob.png"):
    facts[name] = (work / "out" / name).stat().st_size if (work / "out" / name).exists() else 0
import volplot  # noqa: E402  (the installed extension's library)
import volplot.animation  # noqa: E402

facts["volplot_file"] = volplot.__file__
facts["volplot_in_extension"] = Path(volplot.__file__).is_relative_to(ext_root)
prefix = pkg + ".addon"
facts["unimportable"] = []
for info in pkgutil.walk_packages(volplot.__path__, "volplot."):
    if info.name.endswith(".__main__"):  # the command line: importing it runs it
        continue
    try:  # every module by its volplot.* name, as a script would import it
        importlib.import_module(info.name)
    except ImportError as exc:  # a library Blender lacks (pyvista for vtk_peer)
        facts["unimportable"].append(f"{info.name}: {exc}")
facts["modules"] = sorted(n for n in sys.modules if n.startswith("volplot."))
facts["duplicates"] = sorted(
    n for n in facts["modules"]
    if sys.modules[n] is not sys.modules.get(prefix + n[len("volplot"):]))
facts["addons_after"] = sorted(bpy.context.preferences.addons.keys())
facts["wheel_entries_after"] = wheel_entries()
facts["user_scenes_after"] = user_scene_state()
facts["user_resolution_after"] = [user_scene.render.resolution_x,
                                  user_scene.render.resolution_y]
facts["user_filepath_after"] = user_scene.render.filepath

# matplotlib, which Blender lacks, from the extension's bundled wheels: a tiny figure drawn
# with Agg and saved as PDF. The bpy module (no binary path) may import .venv's copy first.
facts["bpy_module"] = not bpy.app.binary_path
mpl = facts["matplotlib"] = {
    "bundled": [str(d / "matplotlib") for d in wheel_dirs if (d / "matplotlib").is_dir()]}
try:
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    mpl["file"] = matplotlib.__file__
    mpl["deps"] = {name: getattr(importlib.import_module(name), "__file__", None)
                   for name in ("kiwisolver", "contourpy", "PIL", "numpy")}
    fig = Figure(figsize=(2, 1.5))
    fig.add_subplot().plot([0, 1])
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    mpl["agg_shape"] = list(memoryview(canvas.buffer_rgba()).shape)
    fig.savefig("out/mpl.pdf")
    pdf = work / "out" / "mpl.pdf"
    mpl["pdf"] = pdf.stat().st_size
    mpl["pdf_header"] = pdf.read_bytes()[:4].decode("latin-1")
except Exception:  # ImportError where the wheels are missing
    mpl["error"] = traceback.format_exc()[-1500:]

# an MP4 of two of the session's frames, by the extension's bundled FFmpeg
movie = facts["mp4"] = {}
try:
    frames = [str(work / "out" / f"{s.stem}-{k}.png") for s in examples[:1] for k in (0, 1)]
    movie["size"] = volplot.animation.write_movie(frames, work / "out" / "two.mp4").stat(
        ).st_size
    import imageio_ffmpeg

    movie["ffmpeg"] = imageio_ffmpeg.get_ffmpeg_exe()
except Exception:
    movie["error"] = traceback.format_exc()[-1500:]
print("FACTS " + json.dumps(facts))
