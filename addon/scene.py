"""Plots in a Blender scene: volume objects reading volplot's grid files through its
material (volplot.node_tree), the culled grid kept in step with the material, and new
scenes for scripted plots. The camera and light are in volplot.scene_camera, the render
settings and background in volplot.scene_settings.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import warnings
from pathlib import Path

import bpy
import numpy as np

from . import compat, culling
from .errors import SceneError
from .grid_names import RESERVED_GRID_NAMES, blender_grid_name
from .material import GRADIENT_GRID
from .node_tree import PROP_KEY, build_material, ramp_window, read_material
from .scene_camera import blender_matrix, translation
from .scene_settings import apply_settings, use_background
from .vdb import write_vdb
from .version import __version__
from .volume import ClassIndicators, Volume


# ------------------------------------------------------------------ volume files
def cache_dir() -> Path:
    """Folder for grids written for Blender (``$VOLPLOT_CACHE`` or ~/.cache/volplot/vdb)."""
    root = os.environ.get("VOLPLOT_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "volplot")
    path = Path(root) / "vdb"
    path.mkdir(parents=True, exist_ok=True)
    return path


def content_hash(volume: Volume) -> str:
    """Hash of values, geometry and fields: same content, same cached file."""
    h = hashlib.blake2b(digest_size=16)
    h.update(json.dumps([volume.name, volume.shape, volume.spacing, volume.origin,
                         volume.background, volume.units, sorted(volume.fields),
                         __version__]).encode())
    for _, block in volume.slabs():
        h.update(memoryview(block).cast("B"))  # slabs are C-contiguous: hashed without a copy
    for name in sorted(volume.fields):
        values = volume.fields[name]
        if isinstance(values, ClassIndicators) and values.labels is volume.data:
            h.update(repr(values.classes).encode())  # a function of the labels just hashed
            continue
        for _, block in Volume(values, name=name).slabs():  # as vdb.to_grids reads it
            h.update(memoryview(block).cast("B"))
    return h.hexdigest()


def grid_file(volume: Volume, folder: Path | None = None, key: str | None = None) -> Path:
    """Write (or reuse) the .vdb for a volume, named by its content hash (or ``key``, a
    name that already identifies the content)."""
    volume = _as_blender_reads(volume)
    path = Path(folder or cache_dir()) / f"{volume.name}-{key or content_hash(volume)}.vdb"
    if not path.exists():
        write_vdb(path, volume, shell=True)
    return path




def _blender_names(volume: Volume, tf):
    """The volume and TF with every grid named as Blender will read it."""
    if not {volume.name, *volume.fields} & RESERVED_GRID_NAMES:
        return volume, tf
    fields = {blender_grid_name(k): v for k, v in volume.fields.items()}
    volume = dataclasses.replace(volume, name=blender_grid_name(volume.name), fields=fields)
    if tf.color_field:
        tf = tf.replace(color_field=blender_grid_name(tf.color_field))
    return volume, tf


def _needs_ring(volume: Volume) -> bool:
    """Whether this Blender needs the background written as data (see _as_blender_reads)."""
    return compat.INACTIVE_READ_AS_ZERO and volume.background != 0


def _as_blender_reads(volume: Volume) -> Volume:
    """Blender 4.x reads inactive voxels as 0, not as the grid background: there a volume
    with a non-zero background is written with background 0 and a one-voxel ring of its
    background value around the data (add_to_scene then clips the medium to that ring)."""
    if not _needs_ring(volume):
        return volume
    spacing = np.asarray(volume.spacing)
    return Volume(
        np.pad(volume.array(), 1, constant_values=volume.data.dtype.type(volume.background)),
        volume.spacing, tuple(np.asarray(volume.origin) - spacing), volume.name, volume.units,
        volume.value_range, dict(volume.provenance),
        {k: np.pad(v, [(1, 1)] * 3 + [(0, 0)] * (v.ndim - 3)) for k, v in volume.fields.items()},
        background=0.0)




def label_classes(volume: Volume, tf) -> list:
    """(value, rgb_linear, alpha) of every class present in a label volume."""
    out = []
    for k in np.unique(volume.array()):
        rgb, alpha = tf.evaluate(np.float64(k))
        out.append((int(k), np.asarray(rgb, float), float(alpha)))
    return out


# ------------------------------------------------------------------ objects
def add_to_scene(volume: Volume, tf, name: str | None = None, scene=None, unit_distance=None,
                 clip_planes=(), clip_box=None, folder=None, mode: str = "emission",
                 cull: bool = True):
    """Add (or update in place) a Volume object rendered through a TransferFunction.

    The object is updated in place when this scene holds a volplot volume of that ``name``;
    otherwise a new one is made (Blender adds a suffix if the name is taken).

    The .vdb is written once per content (hashed). The object has an identity transform
    (spacing and origin live in the grid transform), full precision, clipping 0, object space.
    With ``cull`` Cycles reads a second grid in which voxels the TF can never show are
    background (volplot.culling: the same image, fewer steps); the full grid stays the
    object's source of truth.

    >>> from volplot import Volume, TransferFunction
    >>> vol = Volume.from_expression("x*y*z", ((-1, 1),) * 3, (8, 8, 8))
    >>> obj = add_to_scene(vol, TransferFunction.from_colormap("magma", vmin=-1, vmax=1))
    >>> obj.data.render.precision, [g.name for g in obj.data.grids]
    ('FULL', ['density'])
    """
    scene = scene or bpy.context.scene
    name = name or volume.name
    check_clip_box(clip_box, volume)
    clip_planes = check_clip_planes(clip_planes)
    ud = float(unit_distance or getattr(tf, "unit_distance", None) or volume.default_unit_distance)
    volume, tf = _blender_names(with_required_fields(volume, tf), tf)
    path = grid_file(volume, folder)
    obj = _scene_object(scene, name)
    data = obj.data if obj is not None else bpy.data.volumes.new(name)
    data.render.precision = "FULL"
    data.render.clipping = 0.0
    data.render.space = "OBJECT"
    mat = data.materials[0] if len(data.materials) else None
    classes = label_classes(volume, tf) if volume.is_labels else None
    mat = build_material(tf, volume.name, ud, mat, clip_planes, clip_box,
                         None if classes else _domain_box(volume, tf), mode, classes,
                         voxel=min(volume.spacing))
    if not len(data.materials):
        data.materials.append(mat)
    hidden = _hidden(mat, volume.background) if cull and not classes else None
    render_path = _culled_file(volume, hidden, path) if hidden else None
    data.filepath = str(render_path or path)
    data.grids.load()
    grids = {g.name for g in data.grids}
    if volume.name not in grids:
        raise SceneError(f"{path} has grids {sorted(grids)}, not {volume.name!r}")
    if obj is None:
        obj = bpy.data.objects.new(name, data)
        scene.collection.objects.link(obj)
    shift = [-compat.VOXEL_SAMPLE_OFFSET * s for s in volume.spacing]  # 0 from Blender 5.0
    obj.matrix_world = blender_matrix(translation(shift))
    obj[PROP_KEY] = json.dumps({
        "name": name, "grid": volume.name, "file": str(path), "unit_distance": ud,
        "units": volume.units, "background": volume.background,
        "culled": culling.interval_to_json(hidden if render_path else None)})
    return obj


def check_clip_box(clip_box, volume: Volume) -> None:
    """A clip box must be ``(min corner, max corner)`` with min < max on every axis and must
    keep some of the data's box; otherwise the plot would be empty without a word."""
    if clip_box is None:
        return
    try:
        lo, hi = (np.asarray(c, float) for c in clip_box)
        ok = lo.shape == hi.shape == (3,) and np.all(np.isfinite([lo, hi]))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise SceneError(f"clip_box must be ((x0, y0, z0), (x1, y1, z1)), got {clip_box!r}")
    if np.any(lo >= hi):
        axis = "xyz"[int(np.argmax(lo >= hi))]
        raise SceneError(f"the clip box is inverted or empty along {axis} ({lo.tolist()} … "
                         f"{hi.tolist()}); give the min corner first, below the max corner")
    data_lo, data_hi = volume.bounds
    if np.any(hi < data_lo) or np.any(lo > data_hi):
        raise SceneError(f"the clip box {lo.tolist()} … {hi.tolist()} keeps nothing of the data "
                         f"({np.round(data_lo, 6).tolist()} … {np.round(data_hi, 6).tolist()}, "
                         "world units)")


def check_clip_planes(planes) -> tuple:
    """Clip planes as ``((point, unit normal), …)``; each must be two finite triples with a
    non-zero normal (the side the normal points to is kept)."""
    out = []
    for k, plane in enumerate(planes or ()):
        try:
            point, normal = (np.asarray(v, float) for v in plane)
            ok = point.shape == normal.shape == (3,) and np.all(np.isfinite([point, normal]))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise SceneError(f"clip plane {k} must be ((x, y, z), (nx, ny, nz)): a point and a "
                             f"normal, got {plane!r}")
        length = float(np.linalg.norm(normal))
        if not length > 0:
            raise SceneError(f"clip plane {k} has a zero normal {normal.tolist()}; give the "
                             "direction of the side to keep")
        out.append((tuple(point.tolist()), tuple((normal / length).tolist())))
    return tuple(out)


def _scene_object(scene, name: str):
    """The volume object of ``scene`` that volplot made under ``name`` (Blender suffixes the
    name when another object has it), or None. The user's own objects, and those of other
    scenes, are never touched: a plot beside them gets a new object."""
    return next((o for o in scene.objects if o.type == "VOLUME" and PROP_KEY in o
                 and plot_info(o).get("name", o.name) == name), None)


def grid_path(obj) -> Path:
    """The full grid file of a volplot volume object, as an absolute path (a saved .blend
    records it relative to itself, see volplot.blend_save)."""
    return Path(bpy.path.abspath(plot_info(obj)["file"]))


def plot_info(obj) -> dict:
    """What add_to_scene recorded on a volume object ({} for other objects)."""
    raw = obj.get(PROP_KEY) if obj.type == "VOLUME" else None
    return json.loads(raw) if raw else {}


def _hidden(material, background: float):
    """The interval the material's transfer function hides (None: nothing can be culled)."""
    try:
        tf = read_material(material)[0]
    except SceneError:  # no longer a volplot material: nothing is known to be hidden
        return None
    return culling.hidden_interval(tf, background, ramp_window(material))


def _culled_file(volume: Volume, hidden, source: Path) -> Path | None:
    """The grid file of the culled volume, or None when culling would set fewer than
    culling.WORTH_CULLING of the voxels to the background (Cycles reads the full grid). It is
    named by the full grid's file (its content hash) and the interval, so a plot of the
    same data with the same hidden values reuses it without culling again."""
    interval = json.dumps(culling.interval_to_json(hidden)).encode()
    digest = hashlib.blake2b(interval, digest_size=8).hexdigest()
    key = f"{source.stem.rsplit('-', 1)[-1]}-culled-{digest}"
    done = source.parent / f"{volume.name}-{key}.vdb"
    if done.exists():
        return done
    culled = culling.cull(volume, hidden, culling.WORTH_CULLING)
    return None if culled is volume else grid_file(culled, source.parent, key=key)


def refresh_culling(obj, recull: bool = True) -> bool:
    """Keep the culled grid only while the material still hides what was culled.

    After an edit that shows culled values, Cycles reads the full grid again, or (with
    ``recull``) a grid culled for the edited TF. Returns whether the grid file changed.
    """
    meta = plot_info(obj)
    culled = culling.interval_from_json(meta.get("culled"))
    if culled is None or not len(obj.data.materials):
        return False
    hidden = _hidden(obj.data.materials[0], meta["background"])
    if culling.covers(hidden, culled):
        return False
    path = None
    if recull and hidden is not None:
        from .vdb import read_vdb

        source = grid_path(obj)
        path = _culled_file(read_vdb(source, meta["grid"]), hidden, source)
    obj.data.filepath = str(path or meta["file"])
    meta["culled"] = culling.interval_to_json(hidden if path else None)
    obj[PROP_KEY] = json.dumps(meta)
    return True


def warn_visible_background(obj) -> None:
    """Warn when an edited material shows the grid background but has no domain clip:
    Cycles then renders a skin of it up to a leaf (8 voxels) beyond the array."""
    meta = plot_info(obj)
    if "background" not in meta or not len(obj.data.materials):
        return
    mat = obj.data.materials[0]
    if mat is None or mat.node_tree is None or "volplot.domain0lo.test" in mat.node_tree.nodes:
        return
    try:
        tf = read_material(mat)[0]
    except SceneError:
        return
    alpha = _background_alpha(tf, meta["background"])
    if alpha > 0:
        warnings.warn(
            f"{obj.name!r}: the material now gives the grid background ({meta['background']:g})"
            f" opacity {alpha:.3g}, so Cycles renders a skin of it up to 8 voxels beyond the "
            "data, which the reference caster does not; run volplot.plot or add_to_scene again "
            "with this transfer function (it clips the medium to the data), or keep the "
            "background transparent", stacklevel=3)


def culling_guard(scene, depsgraph=None) -> None:
    """depsgraph handler: after material edits, stop reading grids culled for an older TF."""
    if depsgraph is not None and not depsgraph.id_type_updated("MATERIAL"):
        return
    for obj in scene.objects:
        if obj.type == "VOLUME" and PROP_KEY in obj:
            refresh_culling(obj, recull=False)


def with_required_fields(volume: Volume, tf) -> Volume:
    """The volume plus the grids the transfer function reads: |∇f| for a 2-D TF (central
    differences in world units, written into the same .vdb); a colour field must be there."""
    if tf.color_field and tf.color_field not in volume.fields:
        raise SceneError(f"the transfer function colours by grid {tf.color_field!r}, which the "
                         f"volume lacks (it has {sorted(volume.fields) or 'no extra grids'}); "
                         f"add it with volume.with_field({tf.color_field!r}, values)")
    if volume.is_labels:
        return volume.with_class_indicators(
            [k for k, _, alpha in label_classes(volume, tf) if alpha > 0])
    if tf.gradient_ramp is not None and GRADIENT_GRID not in volume.fields:
        return volume.with_gradient_magnitude(GRADIENT_GRID)
    return volume


#: How the warning about a visible grid background starts (a figure of a plot that gave
#: it already does not repeat it).
SKIN_WARNING = "the transfer function gives the grid background"


def _domain_box(volume: Volume, tf):
    """The field's support (voxel centres ± one voxel) when its background is not
    transparent, else None. Cycles marches whole leaf nodes beyond the array, where the
    field equals the background; the box keeps the medium to where the caster sees it."""
    alpha = _background_alpha(tf, volume.background)
    spacing = np.asarray(volume.spacing)
    support = volume.bounds[0] - spacing, volume.bounds[1] + spacing
    if _needs_ring(volume):
        return support
    if alpha <= 0:
        return None
    skin = "a translucent skin" if alpha < 0.5 else "an opaque skin (it hides the inside)"
    warnings.warn(
        f"{SKIN_WARNING} ({volume.background:g}) opacity "
        f"{alpha:.3g}, so the volume's faces show as {skin} a voxel thick; to "
        "hide it, make the transfer function clear there (clim= or opacity_from= above it; "
        "--clim, --opacity-from) or give the volume a background it hides (background= of "
        "plot, Volume.from_array or Volume.from_expression; -1000 for CT in HU)",
        stacklevel=3)
    return support


def _background_alpha(tf, background: float) -> float:
    """The opacity the transfer function gives the grid background."""
    return float(np.asarray(tf.evaluate(np.float64(background))[1]))


def check_grid_binding(obj) -> None:
    """Raise if the material reads a grid the volume does not have (renders black silently)."""
    data = obj.data
    data.grids.load()
    names = {g.name for g in data.grids}
    for mat in data.materials:
        for node in mat.node_tree.nodes if mat and mat.node_tree else ():
            if node.bl_idname == "ShaderNodeAttribute" and node.attribute_name not in names:
                raise SceneError(f"material {mat.name!r} reads grid {node.attribute_name!r} but "
                                 f"{obj.name!r} has {sorted(names)}; fix the Attribute node name")




def new_scene(name: str = "volplot", resolution=None):
    """A new, empty scene for a scripted plot, made the window's scene and returned.

    The user's scenes, data, preferences and extensions are untouched (Blender's factory
    reset would disable every extension, volplot included). The new scene is volplot's own,
    so it keeps ``resolution``, the ``publication`` settings and a black background for
    renders from the UI.
    """
    scene = bpy.data.scenes.new(name)
    if resolution:
        scene.render.resolution_x, scene.render.resolution_y = (int(v) for v in resolution)
        scene.render.resolution_percentage = 100
    apply_settings("publication", scene)
    use_background(scene, (0.0, 0.0, 0.0), temporary=False)
    window = bpy.context.window or next(iter(bpy.context.window_manager.windows), None)
    if window is not None:
        window.scene = scene
    return scene
