"""Corpus: the command line as a user types it (``python -m volplot …`` in a child
process). Bad input prints one line, ``volplot: <what and the fix>``, and exits 2; never a
traceback. ``info`` and ``convert`` need no Blender; ``render``, ``check``, ``figure`` and
``animate`` cases run in the bpy tier."""

import os

import numpy as np
from cli_runner import run

import volplot
from corpus import case, holds

EXPR = "x*x + y*y + z*z"


def one_line(fragment, code=2):
    """The check of a refused command: exit ``code``, one ``volplot:`` line naming it."""
    import re

    def check(proc, tmp):
        err = proc.stderr.strip()
        assert proc.returncode == code, (proc.returncode, err)
        assert "Traceback" not in proc.stderr and len(err.splitlines()) == 1, err
        assert err.startswith("volplot: ") and re.search(fragment, err), err
    return check


def cli(*args, prepare=None, fragment, tier="unit", code=2, seconds=60):
    """Register a CLI case; ``args`` may hold ``{tmp}``; ``prepare(tmp)`` writes inputs."""
    def make(tmp):
        if prepare is not None:
            prepare(tmp)
        argv = [a.format(tmp=tmp) for a in args]
        return lambda: run(*argv, cwd=tmp, timeout=seconds)
    kind = "special-file" if "fifo" in " ".join(args) else "raw-exception"
    case(f"cli {' '.join(a.replace('{tmp}/', '') for a in args)}", kind,
         check=one_line(fragment, code), tier=tier, seconds=seconds + 10)(make)


def _npy(tmp):
    np.save(tmp / "a.npy", np.random.default_rng(0).random((8, 8, 8), dtype=np.float32))


def _fifo(tmp):
    os.mkfifo(tmp / "fifo.nii")


def _garbage(name, data=b"\x00garbage" * 64):
    return lambda tmp: (tmp / name).write_bytes(data)


# ------------------------------------------------------------------ info and convert
cli("info", "{tmp}/missing.nii", fragment=r"missing.nii.*(does not exist|no such)")
cli("info", "~/volplot-missing.nii", fragment=r"/volplot-missing.nii")
cli("info", "{tmp}/fifo.nii", prepare=_fifo, fragment=r"is a named pipe, not a file")
cli("info", "{tmp}/scan.xyz", prepare=_garbage("scan.xyz"), fragment=r"scan.xyz.*\.nii")
cli("info", "{tmp}/scan.nii", prepare=_garbage("scan.nii"), fragment=r"scan.nii")
cli("info", "{tmp}/grid.vdb", prepare=_garbage("grid.vdb"), fragment=r"grid.vdb")
cli("info", "{tmp}/none*.nii", fragment=r"no files match .*none\*.nii")
cli("info", "{tmp}/empty.npy", prepare=_garbage("empty.npy", b""), fragment=r"empty.npy")
cli("convert", "{tmp}/a.npy", "{tmp}/a.nii", prepare=_npy, fragment=r"\.vdb")
cli("convert", "{tmp}/a.npy", "{tmp}/nofolder/a.vdb", prepare=_npy,
    fragment=r"nofolder does not exist")
cli("convert", "{tmp}/a.npy", "{tmp}", prepare=_npy, fragment=r"\.vdb|is a folder")
cli("convert", "{tmp}/missing.npy", "{tmp}/a.vdb", fragment=r"missing.npy")
cli("convert", "{tmp}/a.npy", "{tmp}/a.vdb", "--frame", "3", prepare=_npy,
    fragment=r"frame=3|single volume")

# ------------------------------------------------------------------ render and others
B = {"tier": "bpy"}
OUT = "{tmp}/out.png"
cli("render", EXPR, "-o", OUT, "--samples", "0", fragment=r"samples", **B)
cli("render", EXPR, "-o", OUT, "--size", "0x0", fragment=r"size|resolution", **B)
cli("render", EXPR, "-o", OUT, "--size", "big", fragment=r"size", **B)
cli("render", EXPR, "-o", OUT, "--opacity", "2", fragment=r"opacity|0 … 1", **B)
cli("render", EXPR, "-o", OUT, "--cmap", "viridiss", fragment=r"viridiss", **B)
cli("render", EXPR, "-o", OUT, "--clim", "5", "1", fragment=r"vmin=5.* below vmax=1", **B)
cli("render", EXPR, "-o", OUT, "--opacity-from", "120%", fragment=r"120", **B)
cli("render", EXPR, "-o", OUT, "--opacity-from", "lots", fragment=r"lots", **B)
cli("render", EXPR, "-o", OUT, "--view", "sideways", fragment=r"sideways", **B)
cli("render", "w*w", "-o", OUT, fragment=r"'w'", **B)
cli("render", EXPR, "-o", "{tmp}/out.jpgx", fragment=r"out.jpgx", **B)


@case("cli render into a folder that does not exist yet makes it", "accepted", tier="bpy",
      seconds=120, check=lambda proc, tmp: holds(
          (proc.returncode, (tmp / "new" / "out.png").is_file()) == (0, True), proc.stderr))
def _(tmp):
    return lambda: run("render", EXPR, "-o", str(tmp / "new" / "out.png"), "--size", "32x32",
                       "--preset", "preview", cwd=tmp)


cli("render", EXPR, "-o", OUT, "--tf", "{tmp}/tf.json", prepare=_garbage("tf.json"),
    fragment=r"tf.json", **B)
cli("render", "{tmp}/fifo.nii", "-o", OUT, prepare=_fifo, fragment=r"named pipe", **B)
cli("render", "--from", "{tmp}/side.json", prepare=_garbage("side.json"),
    fragment=r"side.json", **B)
cli("check", "{tmp}/missing.blend", fragment=r"missing.blend", **B)
cli("check", "{tmp}/junk.blend", prepare=_garbage("junk.blend"), fragment=r"junk.blend", **B)
cli("figure", "{tmp}/spec.json", prepare=_garbage("spec.json", b"{not json"),
    fragment=r"spec.json", **B)
cli("animate", EXPR, "-o", "{tmp}/f.png", "--turntable", "0", fragment=r"turntable|frames",
    **B)


def _volume(tmp):
    volplot.write_vdb(tmp / "v.vdb", volplot.Volume.from_array(np.ones((4, 4, 4), np.float32)))


cli("animate", "{tmp}/v.vdb", "-o", "{tmp}/f.png", "--series", prepare=_volume,
    fragment=r"series|single|frames", **B)
