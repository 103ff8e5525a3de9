"""The volplot material in Blender: its node tree built from material.py's description (the
only module that builds node trees) and read back into a TransferFunction, edits included.

The model is the reference paper's optical model: grid value s → t = (s − vmin)/(vmax −
vmin) → Color Ramp c(t) and opacity ramp α(t) → σ = −ln(1 − α)/unit_distance → Volume
Absorption (colour black, density σ) + Emission (colour c, strength σ). Cycles then
integrates L = ∫ c σ T ds + T · background.
"""

from __future__ import annotations

import json

import bpy
import numpy as np

from . import compat
from .errors import SceneError
from .grid_names import user_grid_name
from .material import FRAMES, colour_ramp_name, labels_spec, material_spec
from .ramp_fit import off_window, on_window
from .version import __version__

#: The custom property holding what volplot recorded on its volume objects and materials.
PROP_KEY = "volplot"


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
