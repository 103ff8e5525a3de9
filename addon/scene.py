"""Blender scene building: volume objects, the emission–absorption material, cameras, settings.

The only module that builds node trees. The material is the reference paper's optical model:
grid value s → t = (s − vmin)/(vmax − vmin) → Color Ramp c(t) and opacity ramp α(t) →
σ = −ln(1 − α)/unit_distance → Volume Absorption (colour black, density σ) + Emission
(colour c, strength σ). Cycles then integrates L = ∫ c σ T ds + T · background.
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
from .material import FRAMES, GRADIENT_GRID, colour_ramp_name, labels_spec, material_spec
from .ramp_fit import off_window, on_window
from .render_settings import RenderSettings, preset
from .vdb import write_vdb
from .version import __version__
from .volume import ClassIndicators, Volume

PROP_KEY = "volplot"
#: Custom property that tags the camera and light volplot made (one each per scene).
ROLE_KEY = "volplot_role"
#: Custom property of volplot's camera: the [width, height, pixel aspect] it was framed for.
FRAME_KEY = "volplot_frame"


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


#: Grid names that Blender or Cycles take for attributes of their own (standard mesh and
#: volume attributes; "v" and "vel" as velocity): an Attribute node reading a grid of that
#: name gets 0, and the plot renders black without a word. Measured on the bpy 5.0.1 wheel
#: (tests/bpy/test_scene.py renders each); volplot writes such grids as NAME_grid.
RESERVED_GRID_NAMES = frozenset({
    "v", "vel", "N", "uv", "generated", "undeformed", "undisplaced", "pointiness", "tangent",
    "tangent_sign", "vertex_color", "motion_P", "motion_N", "particle", "curve_intercept",
    "curve_length", "curve_random", "point_random", "random_per_island", "ptex_face_id",
    "ptex_uv", "shadow_transparency"})
_RENAMED = "{}_grid"


def blender_grid_name(name: str) -> str:
    """The name volplot gives a grid in Blender's file (RESERVED_GRID_NAMES renamed)."""
    return _RENAMED.format(name) if name in RESERVED_GRID_NAMES else name


def user_grid_name(name: str) -> str:
    """The inverse of blender_grid_name."""
    base = name.removesuffix(_RENAMED.format(""))
    return base if base != name and base in RESERVED_GRID_NAMES else name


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


# ------------------------------------------------------------------ node trees
def build_tree(tree, nodes: list, links: list) -> None:
    """Replace a node tree's contents with a declarative description."""
    tree.nodes.clear()
    frames = {}
    made = {}
    for key, label in FRAMES.items():
        if any(n.get("frame") == key for n in nodes):
            frame = tree.nodes.new("NodeFrame")
            frame.name = f"volplot.frame.{key}"
            frame.label = label
            frames[key] = frame
    for spec in nodes:
        node = tree.nodes.new(spec["type"])
        node.name = f"volplot.{spec['name']}"
        node.label = spec.get("label", "")
        node.location = spec.get("loc", (0, 0))
        for attr, value in spec.get("props", {}).items():
            setattr(node, attr, value)
        for socket, value in spec.get("outputs", {}).items():
            node.outputs[socket].default_value = value
        for socket, value in spec.get("inputs", {}).items():
            key = int(socket) if isinstance(socket, str) and socket.isdigit() else socket
            node.inputs[key].default_value = value
        if spec.get("frame") in frames:
            node.parent = frames[spec["frame"]]
        made[spec["name"]] = node
    for a, out, b, inp in links:
        tree.links.new(made[a].outputs[out], made[b].inputs[inp])


def _fill_ramp(node, positions, values, interpolation: str) -> None:
    """Set a Color Ramp's stops: values are (K, 3) colours or (K,) opacities (in alpha)."""
    ramp = node.color_ramp
    ramp.interpolation = interpolation
    ramp.color_mode = "RGB"
    while len(ramp.elements) > 1:
        ramp.elements.remove(ramp.elements[-1])
    for k, pos in enumerate(positions):
        el = ramp.elements[0] if k == 0 else ramp.elements.new(float(pos))
        el.position = float(pos)
        v = np.atleast_1d(values[k]).astype(float)
        el.color = (*v[:3], 1.0) if v.size >= 3 else (1.0, 1.0, 1.0, float(v[0]))


def _fill_colour_ramps(nodes, positions, colors, breaks, interpolation: str) -> None:
    """Fill the colour ramp, or the chained ones: ramp p holds the stops from break p − 1
    to break p (inclusive) on its part [b_p, b_p+1] of the input, rescaled to 0…1."""
    if not breaks:
        _fill_ramp(nodes["volplot.color_ramp"], positions, colors, interpolation)
        return
    cuts = [0, *breaks, len(positions) - 1]
    ends = [0.0, *(float(positions[k]) for k in breaks), 1.0]
    for p, (k0, k1) in enumerate(zip(cuts, cuts[1:])):
        b0, b1 = ends[p], ends[p + 1]
        part = nodes[f"volplot.color.piece{p}"]
        part.inputs[1].default_value, part.inputs[2].default_value = b0, b1
        if p:
            nodes[f"volplot.color.piece{p}.on"].inputs[1].default_value = b0
        pos = np.clip((np.asarray(positions[k0:k1 + 1]) - b0) / (b1 - b0), 0.0, 1.0)
        _fill_ramp(nodes[f"volplot.{colour_ramp_name(p)}"], pos, colors[k0:k1 + 1],
                   interpolation)


def cycles_transfer(material):
    """The transfer function of a volplot material as Cycles evaluates it: read back and
    tabulated as Cycles bakes its ramps (window and chained colour ramps included)."""
    return read_material(material)[0].tabulated(window=ramp_window(material),
                                                color_splits=colour_splits(material))


def colour_splits(material) -> tuple:
    """Where on the ramps' input a volplot material's chained colour ramps meet (() for
    one ramp): TransferFunction.tabulated's ``color_splits``."""
    return tuple(b0 for _, b0, _ in _colour_pieces(material.node_tree.nodes)[1:])


def _colour_pieces(nodes) -> list:
    """(colour ramp node, b0, b1) of each chained colour ramp, in order: ramp p reads
    [b0, b1] of the input (the Map Range ``volplot.color.piece{p}``); [] for one ramp."""
    out = []
    while f"volplot.color.piece{len(out)}" in nodes:
        part = nodes[f"volplot.color.piece{len(out)}"]
        b0, b1 = (float(part.inputs[k].default_value) for k in (1, 2))
        out.append((nodes[f"volplot.{colour_ramp_name(len(out))}"], b0, b1))
    return out


def _read_colour(nodes):
    """(positions over the ramps' input, linear colours, interpolation) of a volplot
    material's colour ramp, or of its chained ramps joined in order: each ramp's stops
    placed on its part of the input, held out to the part's ends as a ramp holds its end
    stops, a stop two neighbouring ramps share taken once."""
    pieces = _colour_pieces(nodes)
    if len(pieces) < 2:
        return _read_ramp(nodes["volplot.color_ramp"], 3)
    positions, colors = [], []
    for ramp, b0, b1 in pieces:
        pos, col, interp = _read_ramp(ramp, 3)
        u = list(b0 + pos * (b1 - b0))
        col = list(col)
        if pos[0] > 0:
            u, col = [b0, *u], [col[0], *col]
        if pos[-1] < 1:
            u, col = [*u, b1], [*col, col[-1]]
        for ui, c in zip(u, col):
            if not (positions and positions[-1] == ui and np.array_equal(colors[-1], c)):
                positions.append(ui)
                colors.append(np.asarray(c, float))
    return np.array(positions), np.array(colors), interp


def ramp_window(material) -> tuple[float, float]:
    """Where the data range lies on the input of a volplot material's ramps (the data
    Map Range's output range; RampSpec.window). A label map's material has none: (0, 1)."""
    norm = material.node_tree.nodes.get("volplot.normalize")
    if norm is None:
        return 0.0, 1.0
    return float(norm.inputs[3].default_value), float(norm.inputs[4].default_value)


def _read_ramp(node, channels: int):
    els = node.color_ramp.elements
    pos = np.array([e.position for e in els])
    vals = np.array([tuple(e.color) for e in els])
    return pos, (vals[:, :3] if channels == 3 else vals[:, 3]), node.color_ramp.interpolation


def build_material(tf, grid: str, unit_distance: float, material=None, clip_planes=(),
                   clip_box=None, domain_box=None, mode: str = "emission", classes=None,
                   voxel: float | None = None):
    """The emission–absorption material for a TransferFunction (created or rebuilt in place).

    ``domain_box`` (world min and max corners) limits the medium to where the field is
    defined; add_to_scene sets it when the grid background itself is not transparent.
    ``classes`` ((value, rgb_linear, alpha) per visible class) builds a label map instead.
    ``voxel`` (the grid's smallest spacing) lets the opacity fit weigh α as one voxel's
    opacity (TransferFunction.to_ramps).
    """
    from .ramp_fit import MAX_STOPS, fit_ramp

    mat = material or bpy.data.materials.new(f"volplot {grid}")
    compat.node_tree(mat)
    compat.material_volume_settings(mat)
    if classes is not None:
        visible = [c for c in classes if c[2] > 0]
        build_tree(mat.node_tree, *labels_spec(visible, unit_distance, clip_planes, clip_box,
                                               voxel or 1.0))
        mat[PROP_KEY] = json.dumps({"version": __version__, "grid": grid,
                                    "hidden_classes": [c[0] for c in classes if c[2] <= 0]})
        return mat
    spec = tf.to_ramps(MAX_STOPS, voxel_depth=(voxel or unit_distance) / unit_distance)
    nodes, links = material_spec(tf, grid, unit_distance, clip_planes, clip_box, domain_box,
                                 mode, colour_ramps=len(spec.color_breaks) + 1,
                                 voxel=voxel or 1.0)
    build_tree(mat.node_tree, nodes, links)
    t = mat.node_tree.nodes
    u0, u1 = spec.window
    t["volplot.normalize"].inputs[3].default_value = u0
    t["volplot.normalize"].inputs[4].default_value = u1
    colour_window = (0.0, 1.0) if tf.color_field else spec.window
    _fill_colour_ramps(t, on_window(spec.color_positions, colour_window), spec.colors_linear,
                       spec.color_breaks, spec.interpolation)
    _fill_ramp(t["volplot.opacity_ramp"], on_window(spec.opacity_positions, spec.window),
               spec.opacity_values, spec.interpolation)
    if tf.gradient_ramp is not None:
        pos, val = tf.gradient_ramp
        g01 = (pos - pos[0]) / (pos[-1] - pos[0])
        gp, gv, _ = fit_ramp(g01, val, MAX_STOPS)
        _fill_ramp(t["volplot.gradient_ramp"], gp, gv, "LINEAR")
    mat[PROP_KEY] = json.dumps({"version": __version__, "grid": grid,
                                "color_error": [float(e) for e in spec.color_error],
                                "opacity_error": float(spec.opacity_error)})
    return mat


def read_material(material):
    """Read a (possibly user-edited) volplot material back into a TransferFunction.

    Returns ``(tf, unit_distance, grid_name)``; every value comes from the nodes themselves.
    """
    from .transfer import RampSpec, TransferFunction

    t = material.node_tree.nodes if material.node_tree else {}
    if "volplot.unit_distance" in t:
        hidden = json.loads(material.get(PROP_KEY, "{}")).get("hidden_classes", [])
        return _read_labels(t, hidden)
    needed = ["volplot.attribute", "volplot.normalize", "volplot.color_ramp",
              "volplot.opacity_ramp", "volplot.sigma"]
    missing = [n for n in needed if n not in t]
    if missing:
        raise SceneError(f"material {material.name!r} is not a volplot material (missing nodes "
                         f"{missing}); rebuild it with volplot.add_to_scene")
    fields = {"scale": "linear"}
    if "volplot.scale.symlog" in t:
        fields = {"scale": "symlog", "linthresh": t["volplot.scale.symlog"].inputs[1].default_value}
    elif "volplot.scale.log" in t:
        fields = {"scale": "log"}
    norm = t["volplot.normalize"]
    f0, f1 = norm.inputs[1].default_value, norm.inputs[2].default_value
    probe = TransferFunction([1, 10], [[0, 0, 0]] * 2, [1, 10], [0, 0], 1, 10, **fields)
    vmin, vmax = (float(v) for v in probe._inverse(np.array([f0, f1], float)))
    u0, u1 = ramp_window(material)
    if not 0.0 <= u0 < u1 <= 1.0:
        raise SceneError(f"material {material.name!r}: its data Map Range maps onto "
                         f"{u0:g}…{u1:g}; the ramps' input range is 0…1 (To Min < To Max)")
    cpos, colors, interp = _read_colour(t)
    opos, alphas, _ = _read_ramp(t["volplot.opacity_ramp"], 1)
    if (u0, u1) != (0.0, 1.0):
        opos, alphas = off_window(opos, alphas, (u0, u1))
        if "volplot.color.attribute" not in t:
            cpos, colors = off_window(cpos, colors, (u0, u1))
    spec = RampSpec(color_positions=cpos, colors_linear=colors, opacity_positions=opos,
                    opacity_values=alphas, color_error=np.zeros(3), opacity_error=0.0,
                    interpolation=interp)
    unit_distance = -1.0 / t["volplot.sigma"].inputs[1].default_value
    outside = "transparent" if "volplot.outside" in t else "clamp"
    if "volplot.color.attribute" in t:
        cnorm = t["volplot.color.normalize"]
        fields["color_field"] = user_grid_name(t["volplot.color.attribute"].attribute_name)
        fields["color_range"] = (cnorm.inputs[1].default_value, cnorm.inputs[2].default_value)
    if "volplot.gradient_ramp" in t:
        gnorm = t["volplot.gradient.normalize"]
        g0, g1 = gnorm.inputs[1].default_value, gnorm.inputs[2].default_value
        gpos, gval, _ = _read_ramp(t["volplot.gradient_ramp"], 1)
        fields["gradient_ramp"] = (g0 + gpos * (g1 - g0), gval)
    tf = TransferFunction.from_ramps(spec, vmin=vmin, vmax=vmax, unit_distance=unit_distance,
                                     outside=outside, **fields)
    return tf, unit_distance, t["volplot.attribute"].attribute_name


def read_mode(material) -> str:
    """The plot mode a volplot material was built for: ``"lit"`` (scattering) or
    ``"emission"`` (the emission–absorption integral)."""
    return "lit" if material.node_tree and "volplot.scatter" in material.node_tree.nodes \
        else "emission"


def read_clips(material) -> tuple[tuple, tuple | None]:
    """The clip planes ``((point, normal), ...)`` and clip box ``(lo, hi)`` of a volplot
    material, read from its inside-test nodes."""
    t = material.node_tree.nodes
    planes = []
    i = 0
    while f"volplot.plane{i}.dot" in t:
        n = np.array(t[f"volplot.plane{i}.dot"].inputs[1].default_value, float)
        offset = t[f"volplot.plane{i}.test"].inputs[1].default_value
        planes.append((tuple(n * offset), tuple(n)))
        i += 1
    box = None
    if "volplot.box0lo.test" in t:
        lo = [t[f"volplot.box{a}lo.test"].inputs[1].default_value for a in range(3)]
        hi = [-t[f"volplot.box{a}hi.test"].inputs[1].default_value for a in range(3)]
        box = (tuple(lo), tuple(hi))
    return tuple(planes), box


def _read_labels(t, hidden):
    """A label-map material's classes back as a TransferFunction; ``hidden`` classes (kept
    in the material's volplot property) come back transparent and black."""
    from .colorspace import linear_to_srgb
    from .transfer import TransferFunction

    ud = t["volplot.unit_distance"].outputs[0].default_value
    values, colors, alphas = [], [], []
    grid = next((n.attribute_name for n in t if n.name.endswith(".attribute")), None)
    for node in t:
        if node.name.startswith("volplot.class.") and node.name.endswith(".indicator"):
            k = int(node.name.split(".")[2])
            sigma = t[f"volplot.class.{k}.sigma"].inputs[1].default_value
            rgb = tuple(t[f"volplot.class.{k}.emission"].inputs["Color"].default_value)[:3]
            values.append(k)
            colors.append(np.clip(linear_to_srgb(np.asarray(rgb, float)), 0, 1))
            alphas.append(-np.expm1(-sigma * ud))
    for k in hidden:
        values.append(k)
        colors.append(np.zeros(3))
        alphas.append(0.0)
    tf = TransferFunction.from_classes(values, colors, alphas, unit_distance=ud)
    return tf, ud, grid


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
    obj.matrix_world = _to_blender_matrix(_translation(shift))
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


def _scene_role(scene, role: str):
    """volplot's camera or key light in ``scene`` (tagged by role), or None."""
    return next((o for o in scene.objects if o.get(ROLE_KEY) == role), None)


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


def add_key_light(direction=(-1.0, -0.5, -1.0), strength: float = 3.0, scene=None,
                  name: str = "volplot key light"):
    """A sun lamp shining along ``direction`` (world), created or updated, for lit plots."""
    from mathutils import Vector

    direction = np.asarray(direction, float)
    if direction.shape != (3,) or not np.all(np.isfinite(direction)) or not direction.any():
        raise SceneError(f"light={direction.tolist()} must be a non-zero direction (x, y, z): "
                         "where the sunlight shines to")
    scene = scene or bpy.context.scene
    obj = _scene_role(scene, "key light")
    if obj is None:
        obj = bpy.data.objects.new(name, bpy.data.lights.new(name, "SUN"))
        obj[ROLE_KEY] = "key light"
        scene.collection.objects.link(obj)
    obj.data.energy = float(strength)
    obj.rotation_mode = "QUATERNION"
    obj.rotation_quaternion = Vector(direction).normalized().to_track_quat("-Z", "Y")
    return obj


# ------------------------------------------------------------------ camera
def set_camera(camera, scene=None, name: str = "volplot camera"):
    """Create or update the scene camera from a :class:`volplot.camera.Camera`."""
    scene = scene or bpy.context.scene
    obj = _scene_role(scene, "camera")
    if obj is None:
        obj = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        obj[ROLE_KEY] = "camera"
        scene.collection.objects.link(obj)
    cam = obj.data
    cam.type = camera.projection
    cam.lens = camera.lens
    cam.sensor_width = camera.sensor_width
    cam.sensor_fit = camera.sensor_fit
    cam.ortho_scale = camera.ortho_scale
    cam.shift_x, cam.shift_y = camera.shift_x, camera.shift_y
    cam.clip_start, cam.clip_end = camera.clip_start, camera.clip_end
    obj.matrix_world = _to_blender_matrix(camera.matrix_world())
    w, h = (int(v) for v in camera.resolution)
    obj[FRAME_KEY] = [w, h, float(camera.pixel_aspect)]
    scene.camera = obj
    return obj


def camera_frame(scene=None) -> tuple[int, int, float]:
    """(width, height, pixel aspect) of the image the scene camera was framed for: the
    record volplot keeps on its camera (so the scene's own output settings need not
    change), else the scene's output resolution."""
    scene = scene or bpy.context.scene
    cam = scene.camera
    if cam is not None and FRAME_KEY in cam:
        w, h, aspect = cam[FRAME_KEY]
        return int(w), int(h), float(aspect)
    r = scene.render
    scale = r.resolution_percentage / 100.0
    return (int(r.resolution_x * scale), int(r.resolution_y * scale),
            r.pixel_aspect_x / r.pixel_aspect_y)


def _translation(offset) -> np.ndarray:
    """A 4×4 translation matrix (column vectors)."""
    m = np.eye(4)
    m[:3, 3] = offset
    return m


def _to_blender_matrix(m):
    from mathutils import Matrix

    return Matrix([list(map(float, row)) for row in np.asarray(m)])


def read_camera(scene=None):
    """The scene camera as a :class:`volplot.camera.Camera`, at the resolution it was
    framed for (:func:`camera_frame`)."""
    from .camera import Camera

    scene = scene or bpy.context.scene
    if scene.camera is None:
        raise SceneError("the scene has no camera; add one or pass camera=")
    cam = scene.camera.data
    w, h, aspect = camera_frame(scene)
    return Camera.from_matrix_world(
        np.array(scene.camera.matrix_world),
        projection=cam.type, lens=cam.lens, sensor_width=cam.sensor_width,
        sensor_fit=cam.sensor_fit, ortho_scale=cam.ortho_scale, shift_x=cam.shift_x,
        shift_y=cam.shift_y, clip_start=cam.clip_start, clip_end=cam.clip_end,
        resolution=(w, h), pixel_aspect=aspect,
    )


# ------------------------------------------------------------------ settings
def apply_settings(settings: RenderSettings | str, scene=None) -> RenderSettings:
    """Set everything the factory settings leave wrong for a plot (see render_settings).

    The resolution is the settings' own, else the one the scene camera was framed for
    (scaled down to ``max_side``). The device (CPU, CUDA, OptiX, HIP, Metal, oneAPI) is the
    user's and is left alone unless the settings name one; the world is not touched
    (renders use a world of their own, see :func:`use_background`). Renders call this
    inside :func:`volplot.scene_state.borrowed`, so the user's settings come back
    afterwards; the UI's Apply Render Preset keeps them.
    """
    settings = preset(settings)
    scene = scene or bpy.context.scene
    r = scene.render
    if r.engine != "CYCLES":  # setting it, even to itself, makes Cycles load every grid again
        r.engine = "CYCLES"
    c = scene.cycles
    if settings.device:
        c.device = settings.device
    c.samples = settings.samples  # per pixel (supersampled renders: over its k² centres)
    c.seed = settings.seed
    c.use_adaptive_sampling = settings.adaptive_threshold is not None
    if settings.adaptive_threshold is not None:  # figures: samples go where the noise is
        c.adaptive_threshold = settings.adaptive_threshold
        c.adaptive_min_samples = 0
    compat.set_denoising(c, settings.denoise)
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.pixel_filter_type = settings.pixel_filter
    c.filter_width = settings.filter_width
    c.film_exposure = 1.0  # a multiplier (the view exposure, in stops, is 0)
    c.volume_bounces = settings.volume_bounces  # 0 for emission–absorption plots
    c.transparent_max_bounces = 1024  # volume bounds count as transparent surfaces
    compat.set_volume_integration(c, settings.biased, settings.step_rate)
    compat.set_sampling_pattern(c, settings.sampling_pattern)
    view = scene.view_settings
    view.view_transform = "Standard"
    view.look = "None"
    view.exposure = 0.0
    view.gamma = 1.0
    view.use_curve_mapping = False
    if hasattr(view, "use_white_balance"):  # Blender 4.3+
        view.use_white_balance = False
    if scene.display_settings.display_device != "sRGB":  # as the engine: set only to change
        scene.display_settings.display_device = "sRGB"
    r.dither_intensity = 0.0  # 8-bit files are the exact rounding of the float image
    if settings.threads:
        r.threads_mode = "FIXED"
        r.threads = settings.threads
    else:
        r.threads_mode = "AUTO"
    w, h, aspect = camera_frame(scene)
    if settings.resolution:
        w, h = settings.resolution
    elif settings.max_side and max(w, h) > settings.max_side:
        scale = settings.max_side / max(w, h)
        w, h = max(1, round(w * scale)), max(1, round(h * scale))
    r.resolution_x, r.resolution_y = int(w), int(h)
    r.resolution_percentage = 100
    r.pixel_aspect_x, r.pixel_aspect_y = float(aspect), 1.0
    return settings


def use_background(scene, background, temporary: bool = True):
    """Point the scene at a world that is a plain background (linear RGB, or
    ``"transparent"``: black, with film transparency). The scene's own world is not edited;
    a ``temporary`` world is removed by :func:`volplot.scene_state.borrowed`. A temporary
    world already showing this background is kept: a new world makes Cycles load every
    grid again (volplot.cycles.render_series)."""
    transparent = isinstance(background, str)
    if transparent and background != "transparent":
        raise SceneError(f"background {background!r}: use an RGB triple or 'transparent'")
    colour = (0.0, 0.0, 0.0) if transparent else tuple(float(v) for v in background)
    key = [*colour, float(transparent)]
    world = scene.world
    if not (temporary and world is not None and world.get("volplot_temporary")
            and list(world.get("volplot_background", ())) == key):
        world = bpy.data.worlds.new("volplot background")
        if temporary:
            world["volplot_temporary"] = True
            world["volplot_background"] = key
        build_tree(compat.node_tree(world), [
            dict(name="background", type="ShaderNodeBackground",
                 label="Background (linear RGB)", loc=(0, 0),
                 inputs={"Color": (*colour, 1.0), "Strength": 1.0}),
            dict(name="output", type="ShaderNodeOutputWorld", label="Output", loc=(250, 0)),
        ], [("background", 0, "output", "Surface")])
        scene.world = world
    scene.render.film_transparent = transparent
    return world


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
