"""The volplot material as data: nodes and links, built from a TransferFunction.

No bpy here: ``material_spec`` describes the node tree (node_tree.build_tree turns it into
nodes), so the recipe can be read and tested on its own. The model, per design.md:
grid value s → t = (s − vmin)/(vmax − vmin) → Color Ramp c(t) and opacity ramp α(t) →
σ = −ln(1 − α)/unit_distance, then

* ``mode="emission"`` (the plot): Volume Absorption (colour black, density σ) + Emission
  (colour c, strength σ) — exactly the emission–absorption integral;
* ``mode="lit"`` (a shaded figure, not an integral plot): Volume Scatter (colour c,
  density σ) + Volume Absorption (colour c, density σ), i.e. extinction σ with albedo c.

>>> from volplot.transfer import TransferFunction
>>> nodes, links = material_spec(TransferFunction.from_colormap("gray", vmin=0, vmax=1),
...                              "density", unit_distance=0.1)
>>> sorted(n["name"] for n in nodes)[:3]
['absorption', 'add', 'alpha_max']
"""

from __future__ import annotations

import math

import numpy as np

from .caster.geometry import CLIP_RAMP_VOXELS
from .errors import SceneError
from .transfer import ALPHA_MAX

MODES = ("emission", "lit")
#: The grid a 2-D (value × gradient magnitude) transfer function reads.
GRADIENT_GRID = "gradient_magnitude"

def _math(name, op, label, loc, frame, **inputs):
    """A Math node description."""
    return dict(name=name, type="ShaderNodeMath", label=label, loc=loc, frame=frame,
                props={"operation": op}, inputs=inputs)


def _scale_nodes(tf) -> tuple[list, list, tuple]:
    """Nodes applying the TF's scale to the grid value: (nodes, links, output socket)."""
    if tf.scale == "log":  # values ≤ 0 fall below the range, as in TransferFunction
        return [_math("scale.floor", "MAXIMUM", "s ≥ 1e-30", (-1100, 200), "classify",
                      **{"1": 1e-30}),
                _math("scale.log", "LOGARITHM", "log10 s", (-1000, 200), "classify",
                      **{"1": 10.0})], [
            ("attribute", "Fac", "scale.floor", 0), ("scale.floor", 0, "scale.log", 0)], (
            "scale.log", 0)
    if tf.scale == "symlog":
        c = float(tf.linthresh)
        nodes = [
            _math("scale.abs", "ABSOLUTE", "|s|", (-1100, 300), "classify"),
            _math("scale.symlog", "DIVIDE", f"|s| / {c:g} (linthresh)", (-1000, 300),
                  "classify", **{"1": c}),
            _math("scale.plus1", "ADD", "1 + |s|/c", (-900, 300), "classify", **{"1": 1.0}),
            _math("scale.log", "LOGARITHM", "log10", (-800, 300), "classify", **{"1": 10.0}),
            _math("scale.sign", "SIGN", "sign s", (-900, 400), "classify"),
            _math("scale.out", "MULTIPLY", "symlog s", (-700, 300), "classify"),
        ]
        links = [("attribute", "Fac", "scale.abs", 0), ("scale.abs", 0, "scale.symlog", 0),
                 ("scale.symlog", 0, "scale.plus1", 0), ("scale.plus1", 0, "scale.log", 0),
                 ("attribute", "Fac", "scale.sign", 0), ("scale.log", 0, "scale.out", 0),
                 ("scale.sign", 0, "scale.out", 1)]
        return nodes, links, ("scale.out", 0)
    return [], [], ("attribute", "Fac")


def colour_ramp_name(piece: int) -> str:
    """The node name (without the ``volplot.`` prefix) of chained colour ramp ``piece``."""
    return "color_ramp" if piece == 0 else f"color_ramp.{piece}"


def _colour_chain(colour_t, ramps: int) -> tuple[list, list, tuple]:
    """Nodes of ``ramps`` chained colour ramps on the input ``colour_t``: ramp p reads its
    part [b_p, b_p+1] of the input through a clamped Map Range (``color.piece{p}``, filled
    by node_tree.build_material), and a Mix takes ramp p's colour where the input exceeds b_p.
    Returns (nodes, links, colour output)."""
    if ramps == 1:
        return [dict(name="color_ramp", type="ShaderNodeValToRGB", label="Colour c(t)",
                     loc=(-400, 150), frame="classify")], [(*colour_t, "color_ramp", 0)], (
            "color_ramp", "Color")
    nodes, links, out = [], [], None
    for p in range(ramps):
        y = 150 + 260 * p
        ramp, part = colour_ramp_name(p), f"color.piece{p}"
        nodes += [
            dict(name=part, type="ShaderNodeMapRange", label=f"Colour ramp {p + 1}'s part → 0…1",
                 loc=(-600, y + 450), frame="classify", inputs={3: 0.0, 4: 1.0},
                 props={"clamp": True, "interpolation_type": "LINEAR", "data_type": "FLOAT"}),
            dict(name=ramp, type="ShaderNodeValToRGB", label=f"Colour c(t), ramp {p + 1}",
                 loc=(-400, y + 450), frame="classify"),
        ]
        links += [(*colour_t, part, 0), (part, 0, ramp, 0)]
        if p == 0:
            out = (ramp, "Color")
            continue
        nodes += [_math(f"{part}.on", "GREATER_THAN", f"past ramp {p + 1}'s start",
                        (-250, y + 350), "classify"),
                  dict(name=f"{part}.mix", type="ShaderNodeMix", label=f"ramp {p + 1} from there",
                       loc=(-100, y + 450), frame="classify",
                       props={"data_type": "RGBA", "blend_type": "MIX", "clamp_factor": True})]
        # Mix (RGBA) sockets: 0 factor, 6 A, 7 B; output 2 the colour
        links += [(*colour_t, f"{part}.on", 0), (f"{part}.on", 0, f"{part}.mix", 0),
                  (*out, f"{part}.mix", 6), (ramp, "Color", f"{part}.mix", 7)]
        out = (f"{part}.mix", 2)
    return nodes, links, out


def material_spec(tf, grid: str, unit_distance: float, clip_planes=(), clip_box=None,
                  domain_box=None, mode: str = "emission", colour_ramps: int = 1,
                  voxel: float = 1.0) -> tuple[list, list]:
    """The material as ``(nodes, links)``. Each node: name, type, label, loc, frame,
    inputs {socket: value}, props {attr: value}; each link: (node, output, node, input).
    ``colour_ramps`` > 1 chains that many colour ramps (RampSpec.color_breaks)."""
    if mode not in MODES:
        raise SceneError(f"material mode {mode!r} is not one of {MODES}")
    if not unit_distance > 0 or not np.isfinite(unit_distance):
        raise SceneError(f"unit distance must be positive, got {unit_distance}")
    f0, f1 = (float(v) for v in tf._forward(np.array([tf.vmin, tf.vmax], float)))
    nodes, links, value = _scale_nodes(tf)
    nodes += [
        dict(name="attribute", type="ShaderNodeAttribute", label=f"Grid '{grid}'",
             loc=(-1300, 0), frame="sample", props={"attribute_type": "GEOMETRY",
                                                    "attribute_name": grid}),
        dict(name="normalize", type="ShaderNodeMapRange",
             label=f"Data range {tf.vmin:g}…{tf.vmax:g} → 0…1", loc=(-600, 0),
             frame="classify", inputs={1: f0, 2: f1, 3: 0.0, 4: 1.0},
             props={"clamp": True, "interpolation_type": "LINEAR", "data_type": "FLOAT"}),
        dict(name="opacity_ramp", type="ShaderNodeValToRGB", label="Opacity α(t)",
             loc=(-400, -150), frame="classify"),
        _math("alpha_max", "MINIMUM", "α ≤ 1 − 1e-6", (-100, -150), "extinction",
              **{"1": ALPHA_MAX}),
        _math("transmit", "SUBTRACT", "1 − α", (80, -150), "extinction", **{"0": 1.0}),
        _math("log", "LOGARITHM", "ln(1 − α)", (260, -150), "extinction", **{"1": math.e}),
        _math("sigma", "MULTIPLY", "σ = −ln(1 − α) / unit distance", (440, -150),
              "extinction", **{"1": -1.0 / unit_distance}),
        *_medium_nodes(mode),
        dict(name="output", type="ShaderNodeOutputMaterial", label="Output", loc=(1300, 0)),
    ]
    light = "emission" if mode == "emission" else "scatter"
    colour_t = ("normalize", 0)
    if tf.color_field:
        c0, c1 = tf.color_range
        nodes += [
            dict(name="color.attribute", type="ShaderNodeAttribute",
                 label=f"Colour grid '{tf.color_field}'", loc=(-1300, 400), frame="sample",
                 props={"attribute_type": "GEOMETRY", "attribute_name": tf.color_field}),
            dict(name="color.normalize", type="ShaderNodeMapRange",
                 label=f"Colour range {c0:g}…{c1:g} → 0…1", loc=(-600, 300),
                 frame="classify", inputs={1: c0, 2: c1, 3: 0.0, 4: 1.0},
                 props={"clamp": True, "interpolation_type": "LINEAR", "data_type": "FLOAT"}),
        ]
        links.append(("color.attribute", "Fac", "color.normalize", 0))
        colour_t = ("color.normalize", 0)
    chain_nodes, chain_links, colour = _colour_chain(colour_t, colour_ramps)
    nodes += chain_nodes
    links += chain_links
    links += [
        (*value, "normalize", 0),
        ("normalize", 0, "opacity_ramp", 0),
        (*colour, light, "Color"),
        ("absorption", 0, "add", 0),
        (light, 0, "add", 1),
        ("add", 0, "output", "Volume"),
        ("alpha_max", 0, "transmit", 1),
        ("transmit", 0, "log", 0),
        ("log", 0, "sigma", 0),
    ]
    alpha = ("opacity_ramp", "Alpha")
    if tf.outside == "transparent":
        nodes += [
            dict(name="unclamped", type="ShaderNodeMapRange", label="t unclamped",
                 loc=(-600, -300), frame="classify", inputs={1: f0, 2: f1, 3: 0.0, 4: 1.0},
                 props={"clamp": False, "interpolation_type": "LINEAR", "data_type": "FLOAT"}),
            _math("outside.below", "LESS_THAN", "t < 0", (-400, -350), "classify",
                  **{"1": 0.0}),
            _math("outside.above", "GREATER_THAN", "t > 1", (-400, -450), "classify",
                  **{"1": 1.0}),
            _math("outside", "MAXIMUM", "outside the range", (-250, -400), "classify"),
            _math("outside.keep", "SUBTRACT", "inside", (-100, -400), "classify",
                  **{"0": 1.0}),
            _math("outside.alpha", "MULTIPLY", "α, 0 outside the range", (-100, -250),
                  "classify"),
        ]
        links += [(*value, "unclamped", 0), ("unclamped", 0, "outside.below", 0),
                  ("unclamped", 0, "outside.above", 0), ("outside.below", 0, "outside", 0),
                  ("outside.above", 0, "outside", 1), ("outside", 0, "outside.keep", 1),
                  (*alpha, "outside.alpha", 0), ("outside.keep", 0, "outside.alpha", 1)]
        alpha = ("outside.alpha", 0)
    if tf.gradient_ramp is not None:
        g0, g1 = (float(v) for v in (tf.gradient_ramp[0][0], tf.gradient_ramp[0][-1]))
        nodes += [
            dict(name="gradient.attribute", type="ShaderNodeAttribute",
                 label=f"Grid '{GRADIENT_GRID}'", loc=(-1300, -600), frame="sample",
                 props={"attribute_type": "GEOMETRY", "attribute_name": GRADIENT_GRID}),
            dict(name="gradient.normalize", type="ShaderNodeMapRange",
                 label=f"|∇f| {g0:g}…{g1:g} → 0…1", loc=(-600, -600), frame="classify",
                 inputs={1: g0, 2: g1, 3: 0.0, 4: 1.0},
                 props={"clamp": True, "interpolation_type": "LINEAR", "data_type": "FLOAT"}),
            dict(name="gradient_ramp", type="ShaderNodeValToRGB",
                 label="Gradient factor g(|∇f|)", loc=(-400, -600), frame="classify"),
            _math("gradient.alpha", "MULTIPLY", "α · g (2-D transfer function)", (-250, -250),
                  "classify"),
        ]
        links += [("gradient.attribute", "Fac", "gradient.normalize", 0),
                  ("gradient.normalize", 0, "gradient_ramp", 0),
                  (*alpha, "gradient.alpha", 0), ("gradient_ramp", "Alpha", "gradient.alpha", 1)]
        alpha = ("gradient.alpha", 0)
    links.append((*alpha, "alpha_max", 0))
    sigma_out = ("sigma", 0)
    clips = _clip_nodes(clip_planes, clip_box, domain_box, voxel)
    if clips:
        mask_nodes, mask_links, mask_out = clips
        nodes += mask_nodes
        links += mask_links
        nodes.append(_math("clipped", "MULTIPLY", "σ × inside", (660, -150), "clip"))
        links += [(*sigma_out, "clipped", 0), (*mask_out, "clipped", 1)]
        sigma_out = ("clipped", 0)
    links.append((*sigma_out, "absorption", "Density"))
    links.append((*sigma_out, light, "Strength" if mode == "emission" else "Density"))
    if mode == "lit":
        links.append((*colour, "absorption", "Color"))
    return nodes, links


def _medium_nodes(mode: str) -> list:
    """Emission + black absorption (the integral), or scatter + absorption (lit)."""
    if mode == "emission":
        return [
            dict(name="absorption", type="ShaderNodeVolumeAbsorption", label="Absorption σ",
                 loc=(900, -150), frame="medium", inputs={"Color": (0.0, 0.0, 0.0, 1.0)}),
            dict(name="emission", type="ShaderNodeEmission", label="Emission c·σ",
                 loc=(900, 100), frame="medium"),
            dict(name="add", type="ShaderNodeAddShader", label="Emission + absorption",
                 loc=(1100, 0), frame="medium"),
        ]
    return [
        dict(name="absorption", type="ShaderNodeVolumeAbsorption",
             label="Absorption σ·(1 − c)", loc=(900, -150), frame="medium"),
        dict(name="scatter", type="ShaderNodeVolumeScatter", label="Scatter σ·c (albedo c)",
             loc=(900, 100), frame="medium"),
        dict(name="add", type="ShaderNodeAddShader", label="Scatter + absorption: extinction σ",
             loc=(1100, 0), frame="medium"),
    ]


def _clip_nodes(clip_planes, clip_box, domain_box=None, voxel: float = 1.0):
    """Inside weight of the sample's world position (world, not object, coordinates:
    Blender 4.x needs the object shifted): the product over the clip planes and box faces
    of clamp((n·p − n·p0) / w + ½, 0, 1), a ramp w = CLIP_RAMP_VOXELS × ``voxel`` wide
    across each surface (volplot.caster.geometry: the reference's own); the data's domain
    box is a hard test (n·p ≥ n·p0)."""
    width = CLIP_RAMP_VOXELS * float(voxel)
    tests = []
    for i, (point, normal) in enumerate(clip_planes or ()):
        n = np.asarray(normal, float)
        n = n / np.linalg.norm(n)
        offset = float(np.dot(n, np.asarray(point, float)))
        tests.append((f"plane{i}", tuple(n), offset, False))
    for key, box in (("box", clip_box), ("domain", domain_box)):
        if box is None:
            continue
        lo, hi = (np.asarray(v, float) for v in box)
        for axis in range(3):
            e = np.zeros(3)
            e[axis] = 1.0
            tests.append((f"{key}{axis}lo", tuple(e), float(lo[axis]), key == "domain"))
            tests.append((f"{key}{axis}hi", tuple(-e), float(-hi[axis]), key == "domain"))
    if not tests:
        return None
    nodes = [dict(name="coords", type="ShaderNodeNewGeometry", label="Sample position (world)",
                  loc=(-1200, -500), frame="clip")]
    links = []
    prev = None
    for k, (name, normal, offset, hard) in enumerate(tests):
        y = -500 - 160 * k
        nodes += [
            dict(name=f"{name}.dot", type="ShaderNodeVectorMath", label=f"n·p, n={normal}",
                 loc=(-1000, y), frame="clip", props={"operation": "DOT_PRODUCT"},
                 inputs={1: normal}),
            dict(name=f"{name}.test", type="ShaderNodeMath",
                 label=f"n·p ≥ {offset:g}" if hard else f"n·p − {offset:g}", loc=(-800, y),
                 frame="clip", props={"operation": "GREATER_THAN" if hard else "SUBTRACT"},
                 inputs={1: offset}),
        ]
        links += [("coords", "Position", f"{name}.dot", 0),
                  (f"{name}.dot", "Value", f"{name}.test", 0)]
        out = (f"{name}.test", 0)
        if not hard:
            nodes.append(dict(name=f"{name}.ramp", type="ShaderNodeMath",
                              label=f"inside: ramp {width:g} wide", loc=(-700, y - 60),
                              frame="clip", props={"operation": "MULTIPLY_ADD",
                                                   "use_clamp": True},
                              inputs={1: 1.0 / width, 2: 0.5}))
            links.append((*out, f"{name}.ramp", 0))
            out = (f"{name}.ramp", 0)
        if prev is None:
            prev = out
        else:
            nodes.append(dict(name=f"{name}.and", type="ShaderNodeMath", label="and",
                              loc=(-600, y), frame="clip", props={"operation": "MULTIPLY"}))
            links += [(*prev, f"{name}.and", 0), (*out, f"{name}.and", 1)]
            prev = (f"{name}.and", 0)
    return nodes, links, prev


FRAMES = {
    "sample": "1 Sample the grid",
    "classify": "2 Classify: transfer function",
    "extinction": "3 Extinction from opacity",
    "clip": "Clipping (inside test)",
    "medium": "4 Emission–absorption medium",
}


#: Classes per indicator grid: three share one vector grid (a component each), so Cycles
#: makes one lookup per three classes (docs/benchmarks.md, "Label maps").
CLASSES_PER_GRID = 3


def class_grids(classes) -> list[tuple[str, tuple[int, ...]]]:
    """The indicator grids of label classes ``classes`` (in that order): ``(name, ks)``
    per grid, component c of grid ``name`` being 1 inside class ``ks[c]``, 0 elsewhere.

    >>> class_grids([1, 2, 5, 7])
    [('classes_1_2_5', (1, 2, 5)), ('classes_7', (7,))]
    """
    ks = [int(k) for k in classes]
    return [("classes_" + "_".join(str(k) for k in ks[i:i + CLASSES_PER_GRID]),
             tuple(ks[i:i + CLASSES_PER_GRID])) for i in range(0, len(ks), CLASSES_PER_GRID)]


def labels_spec(classes, unit_distance: float, clip_planes=(), clip_box=None,
                voxel: float = 1.0) -> tuple[list, list]:
    """A label map as data: each visible class ``(value, rgb_linear, alpha)`` reads its own
    indicator (a component of a vector grid, class_grids), so the trilinear fall-off between
    two classes never passes through the colours of the classes numbered in between. Per
    class k: extinction σ_k·[label = k] with σ_k = −ln(1 − α_k)/d and emission
    c_k·σ_k·[label = k]; the absorption is their sum.
    """
    if not unit_distance > 0 or not np.isfinite(unit_distance):
        raise SceneError(f"unit distance must be positive, got {unit_distance}")
    if not classes:
        raise SceneError("a label map needs at least one visible class (opacity > 0)")
    nodes = [
        dict(name="unit_distance", type="ShaderNodeValue", label="Opacity unit distance d",
             loc=(-1300, 300), frame="extinction", outputs={0: float(unit_distance)}),
        dict(name="absorption", type="ShaderNodeVolumeAbsorption", label="Absorption Σσ_k",
             loc=(900, -300), frame="medium", inputs={"Color": (0.0, 0.0, 0.0, 1.0)}),
        dict(name="output", type="ShaderNodeOutputMaterial", label="Output", loc=(1300, 0)),
    ]
    links = []
    clips = _clip_nodes(clip_planes, clip_box, voxel=voxel)
    if clips:
        mask_nodes, mask_links, mask = clips
        nodes += mask_nodes
        links += mask_links
    component = {}
    for j, (grid, ks) in enumerate(class_grids(value for value, _, _ in classes)):
        y = 200 - 660 * j
        nodes += [
            dict(name=f"classes.{j}.attribute", type="ShaderNodeAttribute",
                 label=f"Grid '{grid}'", loc=(-1300, y), frame="sample",
                 props={"attribute_type": "GEOMETRY", "attribute_name": grid}),
            dict(name=f"classes.{j}.split", type="ShaderNodeSeparateXYZ",
                 label=f"[label = {', '.join(map(str, ks))}]", loc=(-1100, y), frame="sample"),
        ]
        links.append((f"classes.{j}.attribute", "Vector", f"classes.{j}.split", 0))
        component.update({k: (f"classes.{j}.split", c) for c, k in enumerate(ks)})
    shader, total = ("absorption", 0), None
    for i, (value, rgb, alpha) in enumerate(classes):
        k, y = int(value), 200 - 220 * i
        sigma = -math.log1p(-min(float(alpha), ALPHA_MAX)) / unit_distance
        name = f"class.{k}"
        nodes += [
            # min(·, 1) changes nothing on an indicator but keeps the lookup deterministic
            _math(f"{name}.indicator", "MINIMUM", f"[label = {k}]", (-900, y), "classify",
                  **{"1": 1.0}),
            _math(f"{name}.sigma", "MULTIPLY", f"σ_{k} = {sigma:.4g} (α {float(alpha):.3g})",
                  (-700, y), "extinction", **{"1": sigma}),
            dict(name=f"{name}.emission", type="ShaderNodeEmission",
                 label=f"Class {k} emission c·σ", loc=(500, y), frame="medium",
                 inputs={"Color": (*(float(c) for c in rgb), 1.0)}),
            dict(name=f"{name}.add", type="ShaderNodeAddShader", label=f"+ class {k}",
                 loc=(700, y), frame="medium"),
        ]
        links += [(*component[k], f"{name}.indicator", 0),
                  (f"{name}.indicator", 0, f"{name}.sigma", 0)]
        out = (f"{name}.sigma", 0)
        if clips:
            nodes.append(_math(f"{name}.clipped", "MULTIPLY", "× inside", (-500, y), "clip"))
            links += [(*out, f"{name}.clipped", 0), (*mask, f"{name}.clipped", 1)]
            out = (f"{name}.clipped", 0)
        links += [(*out, f"{name}.emission", "Strength"), (*shader, f"{name}.add", 0),
                  (f"{name}.emission", 0, f"{name}.add", 1)]
        shader = (f"{name}.add", 0)
        if total is None:
            total = out
        else:
            nodes.append(_math(f"sigma.sum.{k}", "ADD", "Σσ", (100, y), "extinction"))
            links += [(*total, f"sigma.sum.{k}", 0), (*out, f"sigma.sum.{k}", 1)]
            total = (f"sigma.sum.{k}", 0)
    links += [(*total, "absorption", "Density"), (*shader, "output", "Volume")]
    return nodes, links
