"""Corpus: the scripting API without Blender — Volume constructors, expressions and
functions, transfer functions, cameras, the reference caster and render settings."""

import numpy as np

import volplot
from corpus import case, holds
from volplot.errors import (
    CameraError,
    ExpressionError,
    RenderError,
    TransferFunctionError,
    VDBError,
    VolplotError,
    VolumeError,
)

V = volplot.Volume
CUBE = ((0, 1),) * 3


def _call(fn, *args, **kwargs):
    return lambda tmp: (lambda: fn(*args, **kwargs))


def _array(a, **kw):
    return _call(V.from_array, a, **kw)


def _tf(**kw):
    return _call(volplot.TransferFunction.from_colormap, kw.pop("cmap", "viridis"), **kw)


# ------------------------------------------------------------------ Volume.from_array
for label, a, match in [
    ("2-D array", np.zeros((4, 4)), r"3-D"),
    ("1-D array", np.zeros(8), r"3-D"),
    ("5-D array", np.zeros((2, 2, 2, 2, 2)), r"3-D"),
    ("empty axis", np.zeros((4, 0, 4)), r"empty axis"),
    ("complex values", np.zeros((2, 2, 2), complex), r"not real numbers.*np.abs"),
    ("strings", np.full((2, 2, 2), "a"), r"not real numbers"),
    ("objects", np.full((2, 2, 2), None, object), r"not real numbers"),
    ("datetimes", np.zeros((2, 2, 2), "datetime64[s]"), r"not real numbers"),
    ("a NaN", np.where(np.eye(3)[None].repeat(3, 0) > 0, np.nan, 1.0), r"NaN.*nan="),
    ("an Inf", np.full((2, 2, 2), np.inf), r"NaN or Inf|infinite"),
    ("ragged nested lists", [[[1, 2], [3]], [[1, 2], [3, 4]]], r"ragged"),
    ("a scalar", 3.0, r"3-D"),
]:
    case(f"from_array: {label}", "raw-exception", raises=VolumeError, match=match)(
        _array(a))

for label, kw, match in [
    ("zero spacing", {"spacing": 0}, r"spacing must be positive"),
    ("negative spacing", {"spacing": (1, -1, 1)}, r"spacing must be positive"),
    ("NaN spacing", {"spacing": np.nan}, r"spacing must be three finite numbers"),
    ("two spacings", {"spacing": (1, 1)}, r"spacing must be three"),
    ("infinite origin", {"origin": (0, np.inf, 0)}, r"origin must be three finite"),
    ("text origin", {"origin": "centre"}, r"origin"),
    ("NaN background", {"background": np.nan}, r"background must be a finite number"),
    ("an empty name", {"name": ""}, r"grid name '' must be 1–64 printable"),
    ("a name with a newline", {"name": "a\nb"}, r"must be 1–64 printable"),
    ("a 65-character name", {"name": "n" * 65}, r"must be 1–64"),
    ("labels on floats", {"labels": True}, r"labels=True needs integer or bool"),
    ("an unknown nan policy", {"nan": "drop"}, r"nan"),
]:
    case(f"from_array: {label}", "parameters", raises=VolumeError, match=match)(
        _array(np.ones((2, 3, 4), np.float32), **kw))


def _exact(expected, dtype=None, **attrs):
    def check(v, tmp):
        assert v.shape == np.shape(expected)
        np.testing.assert_array_equal(v.array(), expected)
        if dtype is not None:
            assert v.array().dtype == dtype
        for name, value in attrs.items():
            assert getattr(v, name) == value, (name, getattr(v, name), value)
    return check


_ints = np.arange(24, dtype=np.int64).reshape(2, 3, 4) * 1000
_big = np.array([2**24 + 1, 0, 5], np.int64).reshape(3, 1, 1)
_nan = np.array([np.nan, 1.0, 2.0]).reshape(3, 1, 1)
for label, a, kw, check in [
    ("bool", np.eye(2, dtype=bool)[None].repeat(2, 0), {},
     _exact(np.eye(2)[None].repeat(2, 0), np.float32)),
    ("int64 kept exactly", _ints, {}, _exact(_ints, np.float32, value_range=(0.0, 23000.0))),
    ("uint16 extremes", np.array([0, 65535], np.uint16).reshape(2, 1, 1), {},
     _exact(np.array([0, 65535]).reshape(2, 1, 1), np.float32)),
    ("labels beyond 2**24", _big, {"labels": True}, _exact(_big, np.int32)),
    ("one voxel", np.full((1, 1, 1), 7.0), {}, _exact(np.full((1, 1, 1), 7.0))),
    ("a Fortran-ordered array", np.asfortranarray(np.arange(24.0).reshape(2, 3, 4)), {},
     _exact(np.arange(24.0).reshape(2, 3, 4))),
    ("a reversed view", np.arange(24.0).reshape(2, 3, 4)[::-1, :, ::-1], {},
     _exact(np.arange(24.0).reshape(2, 3, 4)[::-1, :, ::-1])),
    ("NaN replaced by the background", _nan, {"nan": "background", "background": -1.0},
     _exact(np.array([-1.0, 1, 2]).reshape(3, 1, 1), background=-1.0)),
    ("NaN replaced by a value", _nan, {"nan": 9.0}, _exact(np.array([9.0, 1, 2]).reshape(3, 1, 1))),
    ("spacing and origin kept", np.ones((2, 2, 2)), {"spacing": (0.5, 2, 1e-3),
                                                     "origin": (-1, 0, 1e6)},
     _exact(np.ones((2, 2, 2)), spacing=(0.5, 2.0, 1e-3), origin=(-1.0, 0.0, 1e6))),
    ("a nested list", [[[1, 2]], [[3, 4]]], {}, _exact(np.array([[[1, 2]], [[3, 4]]]))),
]:
    case(f"from_array: {label}", "accepted", check=check)(_array(a, **kw))

case("from_array: int64 beyond float32's integers", "wrong-data", raises=VolumeError,
     match=r"labels=True")(_array(np.array([2**24 + 1, 0], np.int64).reshape(2, 1, 1)))
case("from_array: a broadcast view of 10¹⁵ voxels", "huge", raises=VolumeError,
     match="more than the budget", peak_mib=8)(
    _array(np.broadcast_to(np.float32(0), (10**5,) * 3)))
case("from_array: a memmap claiming 10¹² voxels", "huge", raises=VolumeError,
     match="more than the budget", peak_mib=8)(
    lambda tmp: (lambda: V.from_array(np.lib.stride_tricks.as_strided(
        np.zeros(1, np.float32), (10**4,) * 3, (0, 0, 0)))))

# ------------------------------------------------------------ expressions and functions
for label, text, match in [
    ("an import", "__import__('os').system('true')", r"not allowed|not a|unknown"),
    ("an attribute", "x.real", r"attribute|not allowed"),
    ("a lambda", "(lambda: 1)()", r"not allowed|lambda"),
    ("a string", "'a' * 3", r"not allowed|string"),
    ("a subscript", "x[0]", r"not allowed|subscript"),
    ("an unknown name", "w + 1", r"'w'"),
    ("an unknown function", "gamma(x)", r"gamma"),
    ("a syntax error", "x +* 2", r"syntax|invalid"),
    ("an empty expression", "", r"empty|syntax"),
    ("a comprehension", "[x for x in y]", r"not allowed|comprehension"),
    ("a keyword argument", "sin(x=1)", r"keyword|not allowed"),
    ("a walrus", "(a := x)", r"not allowed|:="),
    ("a huge power", "x ** 1000000000", r"power|exponent"),
    ("a 10 000-character expression", "x+" * 5000 + "x", r"long|characters"),
    ("deep nesting", "(" * 500 + "x" + ")" * 500, r"deep|nest|long"),
    ("a wrong argument count", "sin(x, y)", r"argument"),
]:
    case(f"expression: {label}", "raw-exception", raises=ExpressionError, match=match)(
        _call(V.from_expression, text, CUBE, (4, 4, 4)))

for label, args, match, kind in [
    ("a zero-width box", ("x", ((0, 0), (0, 1), (0, 1)), (4, 4, 4)), r"bounds", "parameters"),
    ("an inverted box", ("x", ((1, 0), (0, 1), (0, 1)), (4, 4, 4)), r"bounds", "parameters"),
    ("a NaN bound", ("x", ((0, np.nan), (0, 1), (0, 1)), (4, 4, 4)), r"bounds", "parameters"),
    ("a shape of 0", ("x", CUBE, (0, 4, 4)), r"shape", "parameters"),
    ("a fractional shape", ("x", CUBE, (2.5, 4, 4)), r"shape", "parameters"),
    ("a huge shape", ("x + y", CUBE, (10**5,) * 3), r"more than the budget", "huge"),
    ("a constant", ("1", CUBE, (4, 4, 4)), None, "accepted"),
    ("0/0", ("0/(x-x)", CUBE, (3, 3, 3)), r"'0/\(x-x\)' is NaN or infinite at x=0", "message"),
    ("log of a negative", ("log(x - 2)", CUBE, (3, 3, 3)), r"'log\(x - 2\)' is NaN", "message"),
]:
    if kind == "accepted":
        case(f"expression: {label}", kind,
             check=_exact(np.ones((4, 4, 4))))(_call(V.from_expression, *args))
    else:
        case(f"expression: {label}", kind, raises=VolumeError, match=match, peak_mib=8)(
            _call(V.from_expression, *args))


def _raises_inside(x, y, z):
    raise KeyError("inner")


for label, f, match in [
    ("a function that raises", _raises_inside, r"the function .*_raises_inside.* raised KeyError"),
    ("a function of the wrong shape", lambda x, y, z: np.zeros(5),
     r"returned an array of shape \(5,\)"),
    ("a function returning text", lambda x, y, z: "a", r"not real numbers|returned"),
    ("a function of two arguments", lambda x, y: x, r"x, y, z|arguments"),
    ("not a function", 3.0, r"callable|function"),
]:
    case(f"function: {label}", "raw-exception", raises=VolumeError, match=match)(
        _call(V.from_function, f, CUBE, (3, 3, 3)))

case("function: a huge grid", "huge", raises=VolumeError, match="more than the budget",
     peak_mib=8)(_call(V.from_function, lambda x, y, z: x, CUBE, (4096, 4096, 4096 * 64)))

for label, source, kw, match in [
    ("an expression without bounds' shape", "x*y", {"shape": (0, 2, 2)}, r"shape"),
    ("a number", 3.5, {}, r"needs a Volume, a 3-D array, .* got float 3.5"),
    ("None", None, {}, r"needs a Volume, a 3-D array, .* got NoneType"),
    ("a list of Volumes without frame", [V.from_array(np.ones((2, 2, 2)))] * 2, {},
     r"2 frames.*frame="),
    ("a frame beyond the series", [V.from_array(np.ones((2, 2, 2)))] * 2, {"frame": 5},
     r"frame=5 is not a frame of this 2-frame time series; use 0 to 1"),
]:
    case(f"as_volume: {label}", "parameters", raises=VolumeError, match=match)(
        _call(volplot.as_volume, source, **kw))

# ------------------------------------------------------------------ transfer functions
for label, kw, match in [
    ("an unknown colormap", {"cmap": "viridiss", "vmin": 0, "vmax": 1}, r"viridiss.*viridis"),
    ("vmin above vmax", {"vmin": 2, "vmax": 1}, r"vmin.*vmax"),
    ("vmin equal to vmax", {"vmin": 1, "vmax": 1}, r"vmin.*vmax"),
    ("a NaN vmax", {"vmin": 0, "vmax": np.nan}, r"finite|vmax"),
    ("log scale from 0", {"vmin": 0, "vmax": 1, "scale": "log"}, r"log.*> 0|positive"),
    ("an unknown scale", {"vmin": 0, "vmax": 1, "scale": "sqrt"}, r"scale"),
    ("an unknown opacity preset", {"vmin": 0, "vmax": 1, "opacity": "rampish"}, r"rampish"),
    ("opacity 2", {"vmin": 0, "vmax": 1, "opacity": 2.0}, r"within 0 … 1|\[0, 1\]"),
    ("negative opacity", {"vmin": 0, "vmax": 1, "opacity": -0.1}, r"within 0 … 1|\[0, 1\]"),
    ("an opacity list above 1", {"vmin": 0, "vmax": 1, "opacity": [0, 5]}, r"0 … 1|\[0, 1\]"),
    ("NaN opacity", {"vmin": 0, "vmax": 1, "opacity": [0, np.nan]}, r"finite|NaN|0 … 1"),
    ("a negative unit distance", {"vmin": 0, "vmax": 1, "unit_distance": -1}, r"unit"),
    ("no range and no data", {}, r"vmin|data"),
]:
    case(f"transfer function: {label}", "parameters", raises=TransferFunctionError,
         match=match)(_tf(**kw))

case("transfer function: constant data without a range", "parameters",
     raises=TransferFunctionError, match=r"constant")(
    _tf(data=np.full((3, 3, 3), 2.0)))
case("labels: no classes", "parameters", raises=TransferFunctionError, match="at least one")(
    _call(volplot.TransferFunction.labels, []))
case("labels: a palette too short", "parameters", warns=UserWarning,
     warn_match=r"'tab10' palette has 10 colours; classes 11–12",
     check=lambda tf, tmp: holds(len(tf.colors) == 12))(
    _call(volplot.TransferFunction.labels, 12, palette="tab10"))


def _json(text):
    def make(tmp):
        path = tmp / "tf.json"
        path.write_text(text)
        return lambda: volplot.TransferFunction.from_json(path)
    return make


for label, text, match in [
    ("not JSON", "{nope", r"tf.json.*JSON"),
    ("a JSON list", "[1, 2]", r"tf.json"),
    ("another schema", '{"schema": "napari.colormap"}', r"tf.json' is not a volplot transfer"),
    ("missing fields", '{"schema": "volplot.transfer_function", "version": 1, "vmin": 0}',
     r"tf.json' lacks or mistypes 'color'"),
    ("a newer version", '{"schema": "volplot.transfer_function", "version": 99}',
     r"tf.json' has schema version 99; this volplot reads version 1"),
    ("text where numbers go", '{"schema": "volplot.transfer_function", "version": 1, '
     '"color": {"positions": "abc", "srgb": [[0, 0, 0]]}, "opacity": {"positions": [0, 1], '
     '"values": [0, 1]}, "vmin": 0, "vmax": 1}', r"tf.json"),
]:
    case(f"transfer function JSON: {label}", "corrupt", raises=TransferFunctionError,
         match=match)(_json(text))

# ----------------------------------------------------------------------------- cameras
for label, kw, match in [
    ("target at the position", {"position": (0, 0, 0), "target": (0, 0, 0)}, r"position"),
    ("up along the view", {"position": (0, -5, 0), "up": (0, 1, 0)}, r"up"),
    ("an unknown projection", {"projection": "FISHEYE"}, r"projection"),
    ("a zero lens", {"lens": 0}, r"lens"),
    ("a zero resolution", {"resolution": (0, 4)}, r"resolution"),
    ("a NaN position", {"position": (np.nan, 0, 0)}, r"position|finite"),
    ("clip end before start", {"clip_start": 5, "clip_end": 1}, r"clip"),
    ("a negative ortho scale", {"projection": "ORTHO", "ortho_scale": -1}, r"ortho"),
]:
    case(f"camera: {label}", "parameters", raises=CameraError, match=match)(
        _call(volplot.Camera, **kw))


def _cast(**kw):
    def make(tmp):
        vol = V.from_array(np.ones((4, 4, 4), np.float32))
        tf = volplot.TransferFunction.from_colormap("gray", 0.0, 1.0)
        cam = volplot.Camera(position=(1.5, -8, 1.5), target=(1.5, 1.5, 1.5),
                             resolution=(8, 8))
        return lambda: volplot.raycast(vol, tf, cam, **kw)
    return make


for label, kw, match in [
    ("a zero step", {"step": 0.0}, r"step"),
    ("a negative step", {"step": -1.0}, r"step"),
    ("early termination above 1", {"early_termination": 1.5}, r"early_termination"),
    ("an unknown mode", {"mode": "xray"}, r"mode 'xray' is not one of"),
    ("a two-value background", {"background": (0, 0)}, r"background"),
    ("zero workers", {"workers": 0}, r"workers"),
]:
    case(f"raycast: {label}", "parameters", raises=VolplotError, match=match)(_cast(**kw))

# ----------------------------------------------------------------------- render settings
for change in ({"preset": "ultra"}, {"samples": -3}, {"resolution": (64,)},
               {"resolution": (10**6, 10**6)}, {"pixel_filter": "lanczos9"},
               {"background": (1, 0)}, {"color_depth": "12"}):
    name = next(iter(change))

    def make(tmp, change=change):
        from volplot.render_settings import preset

        args = dict(change)
        return lambda: preset(args.pop("preset", "preview"), **args)
    case(f"render settings: {name}={change[name]!r}", "parameters", raises=RenderError,
         match=name if name != "preset" else "ultra")(make)

# ------------------------------------------------------------------------ grid files
for label, vol, match in [
    ("a spacing OpenVDB cannot hold", lambda: V.from_array(np.ones((2, 2, 2)), spacing=1e-5),
     r"OpenVDB cannot hold spacing .*µm rather than m"),
    ("an origin of 1e300", lambda: V.from_array(np.ones((2, 2, 2)), origin=(-1e300, 0, 0)),
     r"OpenVDB cannot hold"),
]:
    def make(tmp, vol=vol):
        v = vol()
        return lambda: volplot.write_vdb(tmp / "g.vdb", v)
    case(f"write vdb: {label}", "raw-exception", raises=VDBError, match=match)(make)


def _round_trip(a, **kw):
    def make(tmp):
        v = V.from_array(a, **kw)
        return lambda: (volplot.write_vdb(tmp / "g.vdb", v, shell=True),
                        volplot.read_vdb(tmp / "g.vdb"))[1]
    return make


def _same(a, **attrs):
    def check(v, tmp):
        np.testing.assert_array_equal(v.array(), a)
        for name, value in attrs.items():
            holds(getattr(v, name) == value, (name, getattr(v, name), value))
    return check


_lab = np.array([2**29, -2**29, 3]).reshape(3, 1, 1)
_f32 = np.array([-3.4e38, 3.4e38, 0], np.float32).reshape(3, 1, 1)
for label, a, kw, check in [
    ("labels at ±2**29 with a shell", _lab, {"labels": True, "background": -1},
     _same(_lab, background=-1.0)),
    ("float32 extremes with a shell", _f32, {}, _same(_f32)),
    ("a background of 0.1 exactly", np.ones((2, 2, 2)), {"background": 0.1},
     _same(np.ones((2, 2, 2)), background=0.1)),
]:
    case(f"vdb round trip: {label}", "accepted", check=check)(_round_trip(a, **kw))

case("from_array: labels beyond 2**29", "parameters", raises=VolumeError,
     match=r"label values reach 2147483647; volplot keeps classes within ±2\*\*29")(
    _array(np.full((1, 1, 1), 2**31 - 1), labels=True))
case("from_array: a label background of 0.5", "parameters", raises=VolumeError,
     match=r"a label map's background must be a class")(
    _array(np.ones((2, 2, 2), np.int32), labels=True, background=0.5))
case("transfer function: a colour field's stops do not set the value range", "accepted",
     check=lambda tf, tmp: holds((tf.vmin, tf.vmax) == (0.0, 1.0), (tf.vmin, tf.vmax)))(
    _call(volplot.TransferFunction, [100, 500], [[0, 0, 0], [1, 1, 1]], [0, 1], [0, 1],
          color_field="t"))
