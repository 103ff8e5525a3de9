"""Whether this Blender build renders grid volumes: a tiny probe render, once per process.

Some builds cannot: Debian's Blender 5.2.2 renders every OpenVDB grid black (its Cycles
has no NanoVDB; mesh volumes still render), and a plot there came back as a black image
with a check RMSE of 0.17 and no complaint. Before the first render of a volplot volume,
``require_grid_volumes`` renders a 6³ opaque white grid at 4 × 4 pixels in a scratch scene
(removed afterwards, the window's scene restored) and raises a RenderError naming the
build when the grid does not show.
"""

from __future__ import annotations

import bpy
import numpy as np

from .errors import RenderError

#: The probe's brightest pixel must reach this (an opaque white grid gives about 1).
SHOWS = 0.5

_verdict: bool | None = None
_probing = False


def require_grid_volumes() -> None:
    """Raise if this Blender renders grid volumes black (probed once per process)."""
    global _verdict, _probing
    if _verdict is None and not _probing:
        _probing = True
        try:
            _verdict = _probe() >= SHOWS
        finally:
            _probing = False
    if _verdict is False:
        raise RenderError(
            f"this Blender ({describe_build()}) renders OpenVDB grid volumes black: its "
            "Cycles was built without NanoVDB support (Debian's packages are built that "
            "way), so volplot's plots cannot show. Use a Blender from blender.org or the "
            "bpy wheel (pip install bpy)")


def describe_build() -> str:
    """Version, binary and (where the build records them) platform and commit of the
    running Blender: "5.2.2 LTS at /usr/bin/blender" for Debian's package."""
    app = bpy.app
    parts = [f"{app.version_string} at {app.binary_path or 'the bpy module'}"]
    for label, value in (("built for", app.build_platform), ("commit", app.build_hash)):
        text = value.decode(errors="replace") if isinstance(value, bytes) else str(value)
        if text and text.lower() != "unknown":
            parts.append(f"{label} {text}")
    return ", ".join(parts)


def probe_volume():
    """The probe's grid: 6³ ones."""
    from .volume import Volume

    return Volume.from_array(np.ones((6, 6, 6), np.float32))


def _probe() -> float:
    """The brightest pixel of the probe render. Its grid is written to a temporary folder,
    removed afterwards (the probe leaves nothing in volplot's cache), unless the cache holds
    it already (tools/bpy_wheel.sh puts it there for a wheel that cannot write grids)."""
    import tempfile

    from .camera import Camera
    from .cycles import render
    from .plotting import scratch
    from .scene import add_to_scene, cache_dir, content_hash, new_scene
    from .scene_camera import set_camera
    from .transfer import TransferFunction

    tf = TransferFunction.from_colormap("gray", vmin=0, vmax=1, opacity="linear",
                                        unit_distance=0.05)
    tf = tf.replace(colors=np.ones_like(tf.colors))
    volume = probe_volume()
    cached = (cache_dir() / f"{volume.name}-{content_hash(volume)}.vdb").exists()
    with tempfile.TemporaryDirectory(prefix="volplot-probe-") as folder, scratch():
        scene = new_scene("volplot build probe", resolution=(4, 4))
        add_to_scene(volume, tf, name="volplot build probe", scene=scene,
                     folder=cache_dir() if cached else folder, cull=False)
        set_camera(Camera.frame(volume.bounds, view="+z", projection="ORTHO",
                                resolution=(4, 4)), scene)
        image = render("preview", scene=scene, resolution=(4, 4), samples=1).rgba
    return float(image[..., :3].max())
