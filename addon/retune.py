"""Change a volplot volume already in a scene: its transfer function, unit distance,
clipping or shading mode, in place (what the UI's panel does on every edit).

Everything not given is read back from the object's material, so edits made in the
Shader Editor are kept. The volume's values come from its grid file, read once and kept
in memory while the file is unchanged.
"""

from __future__ import annotations

import hashlib
from functools import lru_cache

import numpy as np

from . import data_summary
from .node_tree import PROP_KEY, read_clips, read_material, read_mode
from .scene import add_to_scene, grid_path, plot_info
from .scene_camera import add_key_light

#: Custom property of a volplot volume object: its volplot.data_summary (JSON).
SUMMARY_KEY = "volplot_summary"
#: Custom property of a volplot material: the digest of the ramps volplot last wrote.
WRITTEN_KEY = "volplot_written"
#: Marks "leave as it is" for clip arguments (None means "no clip box").
KEEP = object()


@lru_cache(maxsize=1)  # one grid in memory (the volume being edited)
def _read(path: str, grid: str, stamp: tuple):
    from .vdb import read_vdb

    return read_vdb(path, grid)


def plot_volume(obj):
    """The Volume a volplot object shows (its full grid, not the culled copy)."""
    path = grid_path(obj)
    st = path.stat()
    return _read(str(path), plot_info(obj)["grid"], (st.st_mtime_ns, st.st_size))


def summary(obj) -> dict:
    """The object's data summary (computed and stored on first use)."""
    if SUMMARY_KEY not in obj:
        obj[SUMMARY_KEY] = data_summary.dumps(data_summary.summarize(plot_volume(obj)))
    return data_summary.loads(obj[SUMMARY_KEY])


def retune(obj, tf=None, unit_distance=None, clip_planes=KEEP, clip_box=KEEP, mode=None):
    """Rebuild ``obj``'s material with what is given and what it has for the rest.

    Cycles then reads the full grid (culling is for scripted renders: an edit here must
    not wait for a culled grid to be written)."""
    material = obj.data.materials[0]
    old_tf, old_ud, _ = read_material(material)
    planes, box = read_clips(material)
    mode = mode or read_mode(material)
    tf = tf if tf is not None else old_tf
    ud = float(unit_distance or tf.unit_distance or old_ud)
    scene = obj.users_scene[0]
    add_to_scene(plot_volume(obj), tf, name=plot_info(obj).get("name", obj.name),
                 scene=scene, unit_distance=ud,
                 clip_planes=planes if clip_planes is KEEP else tuple(clip_planes),
                 clip_box=box if clip_box is KEEP else clip_box, mode=mode, cull=False)
    if mode == "lit":
        add_key_light(scene=scene)
    remember_ramps(obj.data.materials[0])
    return obj


def material_digest(material, ramps_only: bool = False) -> str:
    """A digest of every value the material's volplot nodes hold (ramps, range, σ and the
    rest), or of its two ramps only: equal digests mean nobody edited them in between."""
    h = hashlib.blake2b(digest_size=12)
    tree = material.node_tree
    for node in sorted(tree.nodes, key=lambda n: n.name) if tree else ():
        if not node.name.startswith("volplot."):
            continue
        ramp = getattr(node, "color_ramp", None)
        if ramps_only and ramp is None:
            continue
        h.update(node.name.encode())
        if ramp is not None:
            h.update(ramp.interpolation.encode())
            h.update(np.array([(e.position, *e.color) for e in ramp.elements], "f8").tobytes())
        for socket in node.inputs:
            value = getattr(socket, "default_value", None)
            if value is not None and not socket.is_linked:
                h.update(value.encode() if isinstance(value, str)
                         else np.array(value, "f8").tobytes())
    return h.hexdigest()


def remember_ramps(material) -> None:
    """Record that the material's current state is volplot's own."""
    material[WRITTEN_KEY] = (f"{material_digest(material)} "
                             f"{material_digest(material, ramps_only=True)}")


def hand_edit(obj) -> str | None:
    """What changed in the object's material since volplot last wrote it: ``"ramps"``
    (colour or opacity stops), ``"values"`` (range, unit distance, …) or None."""
    if obj.type != "VOLUME" or PROP_KEY not in obj or not len(obj.data.materials):
        return None
    material = obj.data.materials[0]
    if material is None or WRITTEN_KEY not in material:
        return None
    full, ramps = str(material[WRITTEN_KEY]).split()
    if material_digest(material, ramps_only=True) != ramps:
        return "ramps"
    return "values" if material_digest(material) != full else None
