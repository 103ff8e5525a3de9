"""Hypothesis strategies for test_properties.py: expression trees (whitelisted and hostile),
volumes, transfer functions and cameras, all small enough for a 2-core CI runner."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from volplot.volume import MAX_LABEL

# ----------------------------------------------------------------------- expressions
#: The whitelist as documented in volplot.expression (the test checks the module agrees).
VARIABLES = ("x", "y", "z")
NAMED_CONSTANTS = {"pi": math.pi, "e": math.e}
UNARY = ["sin", "cos", "tan", "arcsin", "arccos", "arctan", "sinh", "cosh", "tanh", "exp", "log",
         "log10", "log2", "sqrt", "abs", "floor", "ceil", "sign"]
FUNCTIONS = {name: 1 for name in UNARY} | {
    "minimum": 2, "maximum": 2, "arctan2": 2, "hypot": 2, "clip": 3, "where": 3}
ARITHMETIC = ("+", "-", "*", "/", "%", "**")
COMPARISONS = ("<", "<=", ">", ">=", "==", "!=")


@dataclass(frozen=True)
class Tree:
    """An expression as generated: ``op`` is 'var', 'const', 'name', 'neg', 'pos', an
    arithmetic symbol, 'call' (value: the function), 'cmp' (value: the operators), '&', '|'
    or '~'. ``text`` renders it fully parenthesised, so Python parses it as this tree."""

    op: str
    args: tuple[Tree, ...] = ()
    value: object = None

    @property
    def text(self) -> str:
        a = [t.text for t in self.args]
        if self.op in ("var", "name"):
            return self.value
        if self.op == "const":
            v = self.value
            return f"({v!r})" if v < 0 or math.copysign(1, v) < 0 else repr(v)
        if self.op == "neg":
            return f"(-{a[0]})"
        if self.op == "pos":
            return f"(+{a[0]})"
        if self.op == "call":
            return f"{self.value}({', '.join(a)})"
        if self.op == "cmp":
            parts = [a[0]]
            for symbol, operand in zip(self.value, a[1:]):
                parts += [symbol, operand]
            return f"({' '.join(parts)})"
        if self.op == "~":
            return f"(~{a[0]})"
        return f"({a[0]} {self.op} {a[1]})"


def _number(v) -> Tree:
    return Tree("const", value=float(v))


CONSTANTS = st.one_of(
    st.sampled_from([0.0, 1.0, 2.0, 0.5, 3.0, 10.0, 0.1, 1e-3, 100.0, 1.5, 0.25]),
    st.integers(-8, 12).map(float),
    st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, allow_subnormal=False),
).map(_number)
LEAVES = st.one_of(
    st.sampled_from(VARIABLES).map(lambda v: Tree("var", value=v)),
    st.sampled_from(VARIABLES).map(lambda v: Tree("var", value=v)),
    CONSTANTS,
    st.sampled_from(sorted(NAMED_CONSTANTS)).map(lambda n: Tree("name", value=n)),
)
#: exponents that take every path of ``x ** p``: 0, ±1, small integers (multiplications),
#: halves and a third (np.power), and 64, the largest allowed (65 is in the hostile set).
EXPONENTS = st.sampled_from([0, 1, -1, 2, 3, 4, 5, 7, -2, -3, 0.5, 1.5, -0.5, 2.5, 1 / 3, 64])


def _extend(children):
    symbol = st.sampled_from(COMPARISONS)
    comparison = st.one_of(
        st.tuples(children, symbol, children),
        st.tuples(children, symbol, children, symbol, children),  # chained: a < b <= c
    ).map(lambda t: Tree("cmp", t[::2], t[1::2]))
    boolean = st.one_of(
        comparison,
        st.tuples(st.sampled_from("&|"), comparison, comparison).map(lambda t: Tree(t[0], t[1:])),
        comparison.map(lambda t: Tree("~", (t,))),
    )
    arithmetic = st.tuples(st.sampled_from(ARITHMETIC), children, children).map(
        lambda t: Tree(t[0], t[1:]))
    unary = st.tuples(st.sampled_from(UNARY), children).map(
        lambda t: Tree("call", t[1:], t[0]))
    branches = [  # (strategy, weight)
        (boolean, 2), (arithmetic, 4), (unary, 4),
        (st.tuples(st.sampled_from(("neg", "pos")), children).map(
            lambda t: Tree(t[0], (t[1],))), 1),
        (st.tuples(children, EXPONENTS).map(lambda t: Tree("**", (t[0], _number(t[1])))), 1),
        (st.tuples(st.sampled_from(["minimum", "maximum", "arctan2", "hypot"]), children,
                   children).map(lambda t: Tree("call", t[1:], t[0])), 2),
        (st.tuples(children, children, children).map(lambda t: Tree("call", t, "clip")), 1),
        (st.tuples(st.one_of(children, boolean), children, children).map(
            lambda t: Tree("call", t, "where")), 1),
    ]
    # one_of flattens nested one_ofs and drops repeats: distinct wrappers keep the weights
    return st.one_of([s.map(_same) for s, weight in branches for _ in range(weight)])


def _same(tree: Tree) -> Tree:
    return tree


#: Whitelisted expression trees of up to 10 leaves (well inside MAX_LENGTH and MAX_DEPTH).
expressions = st.recursive(LEAVES, _extend, max_leaves=10)
_small_expressions = st.recursive(LEAVES, _extend, max_leaves=4)

# A function the hostile expressions call: if any of them were ever evaluated, it would run.
CANARY = "volplot_test_canary"

_IDENTIFIERS = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,7}", fullmatch=True).filter(
    lambda s: s not in VARIABLES and s not in NAMED_CONSTANTS and s not in FUNCTIONS)
_HOSTILE = [
    # attribute access, also as the way to reach builtins
    "({a}).real", "x.__class__", "({a}).__class__.__bases__[0].__subclasses__()",
    "np.sin({a})", "x.y.z",
    # calls of names that are not whitelisted
    "__import__('os').system('true')", "__import__({a})", "open({a})", "eval('{c}()')",
    "exec({a})", "getattr(x, 'real')", "globals()", "{c}({a})", "{n}({a})", "breakpoint()",
    "compile('1', '', 'eval')", "sin(x)(y)", "({a})()",
    # functions and comprehensions
    "(lambda: {c}())()", "(lambda q: q)({a})", "[{c}() for q in (1,)]",
    "{{{c}() for q in (1,)}}", "{{q: {c}() for q in (1,)}}", "minimum({c}() for q in (1,))",
    # subscripts, slices and displays
    "[{a}][0]", "x[0]", "({a})[1:2]", "x[::2]", "({a}, {a})", "[{a}]", "{{{a}}}",
    "{{1: {a}}}",
    # strings, bytes, f-strings and other literals
    "'{a}'", "b'1'", "f'{{{c}()}}'", "'x' + {a}", "True", "None", "...", "1j", "{a} + 2j",
    "1e400", "x + 1e301",
    # keyword and starred arguments, walrus, conditional expression
    "sin(x={a})", "clip({a}, 0, hi=1)", "sin(*[{a}])", "hypot(*({a}, 1))",
    "sin(**{{'x': {a}}})", "(q := {a})", "sin(x := {c}())", "{a} if x > 0 else y",
    # boolean keywords and operators the whitelist leaves out
    "({a}) and y", "x or ({a})", "not ({a})", "({a}) // 2", "({a}) @ x", "({a}) ^ x",
    "({a}) << 1", "({a}) >> 1", "(({a}) + 0) & x", "~(({a}) + 0)", "({a}) in x",
    "({a}) is x", "({a}) is not y", "({a}) not in y",
    # names that are not variables, functions named but not called, wrong argument counts
    "{n} + ({a})", "{n}", "sin", "sin + ({a})", "where", "sin({a}, {a})", "where({a})",
    "hypot({a})", "clip()", "(x + ({a})) ** 65", "(y - ({a})) ** -100",
    # statements, await, yield, several lines
    "await x", "(yield x)", "x = 1", "import os", "x; y", "({a})\nimport os", "lambda: 0",
    # sizes: too long, too deep
    "x + " * 700 + "x", "-" * 150 + "x", "sin(" * 110 + "x" + ")" * 110,
    # empty
    "", "   ", "\n",
]


@st.composite
def hostile_expressions(draw, depth=1):
    """Text outside the whitelist: a construct it refuses, filled in with whitelisted
    expressions, unknown names and calls of the canary, sometimes nested in a valid one."""
    template = draw(st.sampled_from(_HOSTILE))
    text = template.format(a=draw(_small_expressions).text, n=draw(_IDENTIFIERS), c=CANARY)
    if depth and draw(st.booleans()):
        outer = draw(_small_expressions).text
        text = draw(st.sampled_from(["sin({o} + ({t}))", "where({o}, {t}, x)", "({t}) * {o}"]
                                    )).format(o=outer, t=draw(hostile_expressions(depth - 1)))
    return text


# --------------------------------------------------------------------------- volumes
def _magnitude(lo, hi):
    """Positive floats spread over the decades 10**lo … 10**hi."""
    return st.tuples(st.floats(1.0, 9.99), st.integers(lo, hi)).map(lambda t: t[0] * 10.0**t[1])


#: 1 to 12 voxels a side
SHAPES = st.tuples(*[st.integers(1, 12)] * 3)
#: Spacings from 1e-4 to 1e6. OpenVDB refuses a transform whose determinant is below about
#: 1e-14 (isotropic spacings up to 1.5e-5 give ArithmeticError from vdb._transform, reported
#: as a bug), so every axis stays at or above 1e-4.
SPACINGS = st.tuples(*[_magnitude(-4, 5)] * 3)
ORIGINS = st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=False)] * 3)
NAMES = st.text(st.characters(codec="utf-8", categories=("L", "N", "P", "S", "Zs")),
                min_size=1, max_size=64).filter(str.isprintable)
UNITS = st.text(max_size=24)


def _array_of(dtype, shape):
    dtype = np.dtype(dtype)
    if dtype.kind == "b":
        elements = st.booleans()
    elif dtype.kind in "iu":  # integers beyond 2**24 are refused (not exact in float32)
        info = np.iinfo(dtype)
        elements = st.integers(max(info.min, -2**24), min(info.max, 2**24))
    elif dtype.itemsize == 8:  # float64 beyond the float32 range is refused
        elements = st.floats(-3e38, 3e38, allow_nan=False, allow_infinity=False)
    else:
        elements = st.floats(width=8 * dtype.itemsize, allow_nan=False, allow_infinity=False)
    sparse = st.one_of(st.just(0), elements)  # mostly background: inactive, pruned voxels
    return hnp.arrays(dtype, shape, elements=st.one_of(elements, sparse))


@st.composite
def volume_arrays(draw):
    """(array, labels): any real dtype Volume.from_array accepts, or integer labels."""
    shape = draw(SHAPES)
    if draw(st.integers(0, 4)) == 0:
        dtype = draw(st.sampled_from([np.int8, np.uint8, np.int16, np.int32, np.int64]))
        info = np.iinfo(dtype)
        # volume.MAX_LABEL: labels lie within ±2**29, so that OpenVDB's int32 differences
        # between a value, the background and the shell's sentinel cannot overflow (beyond
        # it from_array refuses the classes, a case of tests/corpus/cases_api.py)
        elements = st.integers(max(info.min, -MAX_LABEL), min(info.max, MAX_LABEL))
        return draw(hnp.arrays(dtype, shape, elements=elements)), True
    dtype = draw(st.sampled_from([np.bool_, np.uint8, np.int8, np.uint16, np.int16, np.int32,
                                  np.uint32, np.int64, np.uint64, np.float16, np.float32,
                                  np.float64]))
    return draw(_array_of(dtype, shape)), False


# ------------------------------------------------------------------ transfer functions
@st.composite
def opacity_specs(draw, vmin, vmax):
    """Every form from_colormap accepts for ``opacity``."""
    kind = draw(st.sampled_from(["preset", "params", "number", "list", "pairs"]))
    t = st.floats(0.0, 1.0)
    if kind == "preset":
        return draw(st.sampled_from(["linear", "power", "linear_r", "inverse", "flat"]))
    if kind == "params":
        return draw(st.one_of(
            st.tuples(st.just("sigmoid"), st.fixed_dictionaries(
                {"center": t, "width": st.floats(0.01, 0.5)})),
            st.tuples(st.just("threshold"), st.fixed_dictionaries(
                {"at": t, "above": t, "ramp": st.booleans()})),
            st.tuples(st.just("tent"), st.fixed_dictionaries(
                {"centers": st.lists(t, min_size=1, max_size=3), "widths": st.floats(0.02, 0.4)})),
            st.tuples(st.just("gaussian"), st.fixed_dictionaries(
                {"centers": t, "widths": st.floats(0.02, 0.4), "peaks": t})),
            st.tuples(st.just("power"), st.fixed_dictionaries(
                {"exponent": st.floats(0.2, 5.0), "high": t})),
            st.tuples(st.just("linear"), st.fixed_dictionaries({"low": t, "high": t})),
        ))
    if kind == "number":
        return draw(t)
    if kind == "list":
        return draw(st.lists(t, min_size=2, max_size=6))
    positions = sorted(draw(st.lists(st.floats(vmin, vmax), min_size=2, max_size=6)))
    return [(p, draw(t)) for p in positions]


@st.composite
def transfer_functions(draw):
    """Transfer functions as scientists build them: a colormap over a range (linear, log or
    symlog) with an opacity curve, or a label map."""
    from volplot.colormaps import colormap_names
    from volplot.transfer import TransferFunction

    unit_distance = draw(st.one_of(st.none(), _magnitude(-3, 2)))
    if draw(st.integers(0, 5)) == 0:
        classes = draw(st.one_of(st.integers(1, 12), st.lists(
            st.integers(-1000, 1000), min_size=1, max_size=8, unique=True)))
        n = classes if isinstance(classes, int) else len(classes)
        palettes = ["tab10", "Set1_r", "viridis"] if n <= 9 else ["glasbey", "tab20"]
        return TransferFunction.labels(
            classes, draw(st.sampled_from(palettes)), alpha=draw(st.floats(0.0, 1.0)),
            hidden=draw(st.lists(st.integers(-2, 12), max_size=3)), unit_distance=unit_distance)
    name = draw(st.sampled_from(colormap_names()))
    cmap = name + "_r" if draw(st.booleans()) else name
    scale = draw(st.sampled_from(["linear", "log", "symlog"]))
    if scale == "log":
        vmin = draw(_magnitude(-6, 4))
        vmax = vmin * draw(st.floats(1.01, 1e6))
    else:
        vmin = draw(st.floats(-1e6, 1e6, allow_subnormal=False))
        vmax = vmin + draw(_magnitude(-3, 6))
    fields = {}
    if draw(st.booleans()):
        fields["opacity_from"] = draw(st.floats(vmin, vmax))
    if draw(st.integers(0, 3)) == 0:
        n = draw(st.integers(2, 4))
        fields["gradient_ramp"] = (
            sorted(draw(st.lists(st.floats(0, 100), min_size=n, max_size=n))),
            draw(st.lists(st.floats(0, 1), min_size=n, max_size=n)))
    if draw(st.integers(0, 3)) == 0:
        lo = draw(st.floats(-100, 100))
        fields["color_field"] = draw(st.sampled_from(["temperature", "speed"]))
        fields["color_range"] = (lo, lo + draw(_magnitude(-2, 3)))
    return TransferFunction.from_colormap(
        cmap, vmin=vmin, vmax=vmax, opacity=draw(opacity_specs(vmin, vmax)), scale=scale,
        linthresh=draw(_magnitude(-3, 3)), outside=draw(st.sampled_from(["clamp",
                                                                          "transparent"])),
        unit_distance=unit_distance, name=draw(st.one_of(st.none(), st.text(max_size=12))),
        **fields)


# --------------------------------------------------------------------------- cameras
def _vectors(scale):
    return st.tuples(*[st.floats(-scale, scale, allow_nan=False, allow_subnormal=False)] * 3)


@st.composite
def cameras(draw, max_pixels=24):
    """Any camera the class accepts: both projections, every sensor fit, pixel aspect,
    lens shift and clip range, at up to ``max_pixels`` a side."""
    from volplot.camera import Camera

    scale = 10.0 ** draw(st.integers(-2, 3))
    position = np.array(draw(_vectors(scale)))
    offset = np.array(draw(_vectors(1.0)))
    distance = np.linalg.norm(offset)
    if not distance > 1e-3:
        offset, distance = np.array([0.0, 1.0, 0.0]), 1.0
    target = position + offset / distance * scale * draw(st.floats(0.01, 10.0))
    up = np.array(draw(_vectors(1.0)))
    forward = offset / distance
    sine = np.linalg.norm(np.cross(forward, up)) / max(np.linalg.norm(up), 1e-300)
    if not sine > 0.05:  # up nearly along the view: refused, or an ill-conditioned rotation
        up = np.cross(forward, [1.0, 0.0, 0.0] if abs(forward[0]) < 0.9 else [0.0, 1.0, 0.0])
    clip_start = scale * draw(st.floats(1e-3, 1.0))
    return Camera(
        position=tuple(position), target=tuple(target), up=tuple(up),
        projection=draw(st.sampled_from(["PERSP", "ORTHO"])),
        lens=draw(st.floats(5.0, 300.0)), sensor_width=draw(st.floats(5.0, 70.0)),
        sensor_height=draw(st.floats(5.0, 70.0)),
        sensor_fit=draw(st.sampled_from(["AUTO", "HORIZONTAL", "VERTICAL"])),
        ortho_scale=scale * draw(st.floats(0.05, 20.0)),
        resolution=(draw(st.integers(1, max_pixels)), draw(st.integers(1, max_pixels))),
        pixel_aspect=draw(st.floats(0.25, 4.0)), shift_x=draw(st.floats(-1.0, 1.0)),
        shift_y=draw(st.floats(-1.0, 1.0)), clip_start=clip_start,
        clip_end=clip_start * draw(st.floats(2.0, 1e4)),
    )


# ---------------------------------------------------------------- caster scenes
@st.composite
def sparse_volumes(draw, max_side=16):
    """Small volumes that are mostly empty (the background) with a few boxes of values:
    constant, random, or a ramp, at random anisotropic spacing and origin."""
    from volplot import Volume

    shape = draw(st.tuples(*[st.integers(2, max_side)] * 3))
    background = draw(st.sampled_from([0.0, 0.0, -1.0, 0.25]))
    data = np.full(shape, background, np.float32)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    for _ in range(draw(st.integers(0, 4))):
        lo = [draw(st.integers(0, n - 1)) for n in shape]
        hi = [draw(st.integers(a + 1, min(n, a + max(1, n // 2)))) for a, n in zip(lo, shape)]
        box = tuple(slice(a, b) for a, b in zip(lo, hi))
        kind = draw(st.sampled_from(["constant", "random", "ramp"]))
        size = tuple(b - a for a, b in zip(lo, hi))
        if kind == "constant":
            data[box] = draw(st.floats(-1.0, 2.0, width=32))
        elif kind == "random":
            data[box] = rng.uniform(-0.5, 1.5, size).astype(np.float32)
        else:
            data[box] = np.linspace(0.0, 1.0, size[0], dtype=np.float32)[:, None, None]
    spacing = tuple(draw(st.floats(0.2, 2.0)) for _ in range(3))
    origin = draw(_vectors(5.0))
    return Volume.from_array(data, spacing=spacing, origin=origin, background=background)


@st.composite
def sparse_transfer_functions(draw, min_span=0.1):
    """Colormaps whose opacity is zero over part of the range (so blocks can be empty),
    over at least ``min_span``."""
    from volplot.transfer import TransferFunction

    vmin = draw(st.floats(-1.0, 0.5))
    vmax = vmin + draw(st.floats(min_span, max(2.0, 2 * min_span)))
    opacity = draw(st.one_of(
        st.tuples(st.just("threshold"), st.fixed_dictionaries(
            {"at": st.floats(0.0, 1.0), "ramp": st.booleans()})),
        st.tuples(st.just("tent"), st.fixed_dictionaries(
            {"centers": st.floats(0.0, 1.0), "widths": st.floats(0.05, 0.5)})),
        st.just("linear"), st.just("power"),
        st.lists(st.sampled_from([0.0, 0.0, 0.3, 1.0]), min_size=2, max_size=6),
    ))
    return TransferFunction.from_colormap(
        draw(st.sampled_from(["viridis", "gray", "magma", "RdBu"])), vmin=vmin, vmax=vmax,
        opacity=opacity, outside=draw(st.sampled_from(["clamp", "transparent"])),
        unit_distance=draw(st.one_of(st.none(), st.floats(0.05, 5.0))))


@st.composite
def scene_cameras(draw, bounds):
    """Cameras on a volume: framing it from any direction (zoomed and shifted) or placed
    anywhere near or inside it, looking anywhere; up to 24 pixels a side."""
    from volplot.camera import Camera

    lo, hi = np.asarray(bounds)
    resolution = (draw(st.integers(1, 24)), draw(st.integers(1, 24)))
    projection = draw(st.sampled_from(["PERSP", "ORTHO"]))
    if draw(st.booleans()):  # axis-parallel and nearly axis-parallel views included
        component = st.one_of(st.floats(-1, 1), st.sampled_from([0.0, 1e-41, -1e-20]))
        view = np.array(draw(st.tuples(*[component] * 3)))
        assume(np.linalg.norm(view) > 0.1)
        cam = Camera.frame(bounds, view=tuple(view), projection=projection,
                           resolution=resolution, margin=draw(st.floats(0.0, 0.3)))
        zoom = draw(st.floats(0.5, 2.0))
        return cam.replace(ortho_scale=cam.ortho_scale / zoom, lens=cam.lens * zoom,
                           shift_x=draw(st.floats(-0.3, 0.3)), shift_y=draw(st.floats(-0.3, 0.3)))
    size = hi - lo + 1
    where = np.array(draw(st.tuples(*[st.floats(-0.5, 1.5)] * 3)))
    look = np.array(draw(st.tuples(*[st.floats(0.0, 1.0)] * 3)))
    position, target = lo + where * size, lo + look * size
    assume(np.linalg.norm(target - position) > 1e-2 * np.linalg.norm(size))
    forward = (target - position) / np.linalg.norm(target - position)
    up = (0, 0, 1) if abs(forward[2]) < 0.9 else (0, 1, 0)
    return Camera(position=tuple(position), target=tuple(target), up=up,
                  projection=projection, resolution=resolution,
                  ortho_scale=float(np.linalg.norm(size)) * draw(st.floats(0.2, 1.5)),
                  lens=draw(st.floats(10, 80)), clip_start=draw(st.sampled_from([1e-3, 0.5])))
