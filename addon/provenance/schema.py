"""What a provenance sidecar's JSON must hold (schema 1), checked key by key so that an
error names the key and the file."""

from __future__ import annotations

import json

from ..errors import ProvenanceError
from ..version import __version__

#: The sidecar format this volplot writes and reads (``"schema"`` in the JSON).
SCHEMA = 1
#: The recipe's keys in the order a sidecar holds them.
FIELDS = ("schema", "created", "versions", "input", "transfer_function", "camera", "render",
          "figure")
_REQUIRED = ("input", "transfer_function", "camera", "render")


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _seq(n, test):
    return lambda v: isinstance(v, list) and len(v) == n and all(test(x) for x in v)


def _or_none(test):
    return lambda v: v is None or test(v)


def _is_str(v) -> bool:
    return isinstance(v, str)


_VEC3 = ("three numbers", _seq(3, _is_num))
_INT2 = ("two integers", _seq(2, _is_int))
_NUM = ("a number", _is_num)
_STR = ("a string", _is_str)
_INT = ("an integer", _is_int)
_INT_NONE = ("an integer or null", _or_none(_is_int))
_SHA = ("a SHA-256 hex digest",
        lambda v: isinstance(v, str) and len(v) == 64 and all(c in "0123456789abcdef" for c in v))

#: The Camera fields of schema 1 (all required; a field added later may be absent).
CAMERA_FIELDS = {"position": _VEC3, "target": _VEC3, "up": _VEC3, "projection": _STR,
                 "lens": _NUM, "sensor_width": _NUM, "sensor_height": _NUM,
                 "sensor_fit": _STR, "ortho_scale": _NUM, "resolution": _INT2,
                 "pixel_aspect": _NUM, "shift_x": _NUM, "shift_y": _NUM, "clip_start": _NUM,
                 "clip_end": _NUM}
#: The RenderSettings fields of schema 1.
RENDER_FIELDS = {
    "name": _STR, "samples": _INT, "pixel_filter": _STR, "filter_width": _NUM,
    "biased": ("true or false", lambda v: isinstance(v, bool)), "step_rate": _NUM,
    "volume_bounces": _INT, "resolution": ("two integers or null", _or_none(_INT2[1])),
    "max_side": _INT_NONE, "threads": _INT_NONE,
    "device": ("a string or null", _or_none(_is_str)), "sampling_pattern": _STR, "seed": _INT,
    "adaptive_threshold": ("a number or null", _or_none(_is_num)), "supersample": _INT,
    "background": ("three numbers or a string", lambda v: _is_str(v) or _VEC3[1](v)),
    "file_format": _STR, "color_depth": _STR}
#: RenderSettings fields added after schema 1's first sidecars (absent in those).
RENDER_ADDED = {"denoise": ("true or false", lambda v: isinstance(v, bool))}


def _is_dict(v) -> bool:
    return isinstance(v, dict)


def _short(v) -> str:
    text = json.dumps(v) if isinstance(v, (dict, list, str, int, float, bool)) else repr(v)
    return text if len(text) <= 60 else text[:57] + "…"


def _check_fields(d, spec: dict, name: str, source: str, added: dict | None = None) -> None:
    if not isinstance(d, dict):
        raise ProvenanceError(f"{source}: key {name!r} should be an object, got {_short(d)}")
    for key, (what, test) in {**spec, **(added or {})}.items():
        if key not in d:
            if key in spec:
                raise ProvenanceError(f"{source}: key '{name}.{key}' is missing")
            continue
        if not test(d[key]):
            raise ProvenanceError(f"{source}: key '{name}.{key}' should be {what}, "
                                  f"got {_short(d[key])}")


_INPUT_FORMS = {
    "path": {"path": _STR, "kind": ("'file', 'folder' or 'pattern'",
                                    lambda v: v in ("file", "folder", "pattern")),
             "size": _INT, "sha256": _SHA, "options": ("an object", _is_dict),
             "frame": _INT_NONE},
    "expression": {"expression": _STR, "bounds": ("three [low, high] pairs",
                                                  _seq(3, _seq(2, _is_num))),
                   "shape": ("three integers", _seq(3, _is_int))},
    "array": {"array": ("an object with sha256, shape and dtype",
                        lambda v: _is_dict(v) and _SHA[1](v.get("sha256"))
                        and isinstance(v.get("shape"), list) and _is_str(v.get("dtype")))},
    "function": {"function": ("an object with the function's name", _is_dict)},
}


def _check_input(d, source: str) -> None:
    if not isinstance(d, dict):
        raise ProvenanceError(f"{source}: key 'input' should be an object, got {_short(d)}")
    forms = [form for form in _INPUT_FORMS if form in d]
    if len(forms) != 1:
        raise ProvenanceError(f"{source}: key 'input' should hold exactly one of "
                              f"{sorted(_INPUT_FORMS)}, got keys {sorted(d)}")
    _check_fields(d, _INPUT_FORMS[forms[0]], "input", source)
    if forms[0] == "path" and d["kind"] != "file":
        _check_fields(d, {"files": _INT}, "input", source)


def validate(d, source: str) -> None:
    """Raise :class:`ProvenanceError` naming ``source`` and the key where ``d`` is not a
    sidecar this volplot reads: not an object, no or a newer schema, an unknown, missing or
    mistyped key."""
    if not isinstance(d, dict):
        raise ProvenanceError(f"{source} is not a volplot provenance sidecar: it holds a "
                              f"JSON {type(d).__name__}, not an object")
    if "schema" not in d:
        raise ProvenanceError(f"{source} is not a volplot provenance sidecar: key "
                              "'schema' is missing")
    schema = d["schema"]
    if not _is_int(schema) or schema < 1:
        raise ProvenanceError(f"{source}: key 'schema' should be a positive integer, "
                              f"got {schema!r}")
    if schema > SCHEMA:
        raise ProvenanceError(f"{source} was written by a newer volplot (sidecar schema "
                              f"{schema}; volplot {__version__} reads schema {SCHEMA}): "
                              "upgrade volplot to remake it")
    unknown = sorted(set(d) - set(FIELDS))
    if unknown:
        raise ProvenanceError(f"{source}: unknown key(s) {unknown} in a schema {SCHEMA} "
                              "sidecar")
    for key in _REQUIRED:
        if key not in d:
            raise ProvenanceError(f"{source}: key {key!r} is missing")
    _check_input(d["input"], source)
    _check_fields(d["camera"], CAMERA_FIELDS, "camera", source)
    _check_fields(d["render"], RENDER_FIELDS, "render", source, RENDER_ADDED)
    for key, what, test in (("figure", "an object or null", _or_none(_is_dict)),
                            ("versions", "an object", _is_dict),
                            ("created", "a string", _is_str)):
        if key in d and not test(d[key]):
            raise ProvenanceError(f"{source}: key {key!r} should be {what}, "
                                  f"got {_short(d[key])}")
