"""Corpus: plot, render, check and figure parameters in Blender (bpy tier). A refused call
leaves the scene as it was; label maps and scalar fields are not mixed up without a word."""

import numpy as np

import volplot
from corpus import case, holds
from volplot.errors import VolplotError

B = {"tier": "bpy", "seconds": 60}
EXPR = "x*x + y*y + z*z"
SMALL = {"shape": (12, 12, 12), "resolution": (16, 16)}


def _plot(source=EXPR, **kw):
    def make(tmp):
        import bpy

        before = {k: len(getattr(bpy.data, k)) for k in ("objects", "volumes", "materials")}

        def call():
            try:
                return volplot.plot(source, **{**SMALL, **kw})
            except VolplotError:
                after = {k: len(getattr(bpy.data, k)) for k in before}
                holds(after == before, f"a refused plot left {after} (was {before})")
                raise
        return call
    return make


for label, kw, match in [
    ("opacity 2", {"opacity": 2.0}, r"within 0 … 1|\[0, 1\]"),
    ("an unknown colormap", {"cmap": "jett"}, r"jett"),
    ("an unknown view", {"view": "sideways"}, r"sideways"),
    ("an unknown projection", {"projection": "FISHEYE"}, r"FISHEYE"),
    ("an unknown mode", {"mode": "xray"}, r"xray"),
    ("a zero resolution", {"resolution": (0, 0)}, r"resolution"),
    ("a negative unit distance", {"unit_distance": -1.0}, r"unit"),
    ("a frame of a single volume", {"frame": 3}, r"frame=3.*single volume"),
    ("an inverted clip box", {"clip_box": ((1, -1, -1), (-1, 1, 1))}, r"inverted .* along x"),
    ("a clip box of pairs", {"clip_box": ((1, -1), (-1, 1), (-1, 1))}, r"clip_box must be"),
    ("a clip box outside the data", {"clip_box": ((5, 5, 5), (6, 6, 6))}, r"keeps nothing"),
    ("a clip plane of zero normal", {"clip_planes": [((0, 0, 0), (0, 0, 0))]},
     r"clip plane 0 has a zero normal"),
    ("clim upside down", {"clim": (1.0, 0.0)}, r"vmin=1.0 must be below vmax=0.0"),
    ("opacity_from beyond the data", {"opacity_from": "150%"}, r"150"),
    ("an expression of an unknown name", {"source": "w + x"}, r"'w'"),
    ("an empty grid shape", {"shape": (0, 4, 4)}, r"shape"),
    ("lit with no light direction", {"mode": "lit", "light": (0, 0, 0)},
     r"light=.* must be a non-zero direction"),
    ("a fit that is not known", {"fit": "tight"}, r"tight"),
]:
    src = kw.pop("source", EXPR)
    case(f"plot: {label}", "parameters", raises=VolplotError, match=match, **B)(
        _plot(src, **kw))

_labels = (np.indices((12, 12, 12)).sum(0) // 6 % 4).astype(np.uint8)  # classes 0 … 3


def _is_label_plot(p, tmp):
    holds(p.volume.is_labels and p.tf.interpolation == "constant", (p.volume, p.tf))


case("plot: integer classes as a scalar field warn", "wrong-data", warns=UserWarning,
     warn_match=r"integer values 0 … 3 only, like a label map.*labels=True",
     check=lambda p, tmp: holds(not p.volume.is_labels), **B)(_plot(_labels))
case("plot: a label transfer function on integer data plots labels", "wrong-data",
     warns=UserWarning, warn_match=r"plotted as a label map \(labels=True\)",
     check=_is_label_plot, **B)(
    _plot(_labels, cmap=volplot.TransferFunction.labels(4)))
case("plot: a label transfer function on real values warns of skins", "wrong-data",
     warns=UserWarning, warn_match=r"skins of in-between classes", check=lambda p, t: None,
     **B)(_plot(_labels + 0.5, cmap=volplot.TransferFunction.labels(4)))
case("plot: labels=True colours each class", "accepted", check=_is_label_plot, **B)(
    _plot(_labels, labels=True))


def _rendered(**kw):
    def make(tmp):
        p = volplot.plot(EXPR, **SMALL)
        return lambda: p.render("preview", **{k: v.format(tmp=tmp) if isinstance(v, str) else v
                                              for k, v in kw.items()})
    return make


for label, kw, match in [
    ("samples=0", {"samples": 0}, r"samples"),
    ("a zero resolution", {"resolution": (0, 0)}, r"resolution"),
    ("an unknown image type", {"path": "{tmp}/out.jpgx"}, r"out.jpgx: unknown image type"),
    ("into a file as folder", {"path": "{tmp}/out.png/inner.png"}, r"out.png cannot be made"),
    ("an unknown setting", {"brightness": 2}, r"unknown render settings \['brightness'\]"),
]:
    mk = _rendered(**kw)
    if "file as folder" in label:
        def mk(tmp, kw=kw, base=mk):
            (tmp / "out.png").write_bytes(b"x")
            return base(tmp)
    case(f"render: {label}", "parameters", raises=VolplotError, match=match, **B)(mk)


def _checked(method, *args, **kw):
    def make(tmp):
        p = volplot.plot(EXPR, **SMALL)
        return lambda: getattr(p, method)(*[a.format(tmp=tmp) for a in args], **kw)
    return make


case("check: a zero step", "parameters", raises=VolplotError, match=r"step", **B)(
    _checked("check", step_voxels=0.0))
case("figure: an unknown file type", "parameters", raises=VolplotError, match=r"fig.doc",
     **B)(_checked("figure", "{tmp}/fig.doc"))
case("figure: an unknown view", "parameters", raises=VolplotError, match=r"sideways", **B)(
    _checked("figure", "{tmp}/fig.png", views=["sideways"]))


def _blocks():
    import bpy

    return {k: len(getattr(bpy.data, k)) for k in ("objects", "volumes", "materials", "images",
                                                   "node_groups", "worlds", "scenes")}


@case("memory: Plot.remove leaves no data-blocks behind", "memory", **B,
      check=lambda counts, tmp: holds(counts[0] == counts[1], counts))
def _(tmp):
    volplot.plot(EXPR, **SMALL).remove()  # the scene camera, made once, stays

    def call():
        before = _blocks()
        for _ in range(3):
            p = volplot.plot(EXPR, **SMALL)
            p.render("preview", resolution=(8, 8), samples=1)
            p.remove()
        return before, _blocks()
    return call


@case("memory: plotting again under a name replaces the plot in place", "memory", **B,
      check=lambda counts, tmp: holds(counts[0] == counts[1], counts))
def _(tmp):
    volplot.plot(EXPR, name="same", **SMALL)

    def call():
        before = _blocks()
        for cmap in ("magma", "gray", "viridis"):
            volplot.plot(EXPR, name="same", cmap=cmap, **SMALL)
        return before, _blocks()
    return call
