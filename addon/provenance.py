"""Provenance sidecars: every output records how it was made, so that it can be remade.

A :class:`Recipe` holds the input (a file or folder with its size and SHA-256, an expression,
or the hash of an in-memory array), the transfer function, the camera, the render settings,
the figure layout, the software versions and a UTC timestamp. ``fig.pdf`` gets the sidecar
``fig.pdf.json`` (:func:`sidecar_path`), written atomically; PNG files can also carry the
recipe in a ``tEXt`` chunk named ``volplot`` (:func:`embed_png`), and PDF/SVG figures in
their ``Keywords`` metadata (:func:`pdf_metadata`).

Input paths are stored relative to the sidecar's folder (so a project folder holding data
and figures can move) and also absolute (so the figures alone can move);
:func:`resolve_input` tries both and checks that the input is still the same bytes.

>>> import pathlib, tempfile
>>> from volplot.camera import Camera
>>> from volplot.render_settings import preset
>>> from volplot.transfer import TransferFunction
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> recipe = Recipe(describe_input("x*y*z", folder, bounds=((-1, 1),) * 3, shape=(8, 8, 8)),
...                 TransferFunction.from_colormap("viridis", vmin=0, vmax=1),
...                 Camera(position=(0, -5, 0)), preset("check"))
>>> write_sidecar(folder / "fig.png", recipe).name
'fig.png.json'
>>> back = read_sidecar(folder / "fig.png")
>>> back == recipe, matches(back, recipe), back.remakeable
(True, True, True)
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import os
import platform
import struct
import sys
import warnings
import zlib
from datetime import UTC, datetime
from pathlib import Path, PurePath

import numpy as np

from .atomic import incomplete, replacing
from .errors import CameraError, ExpressionError, ProvenanceError, TransferFunctionError
from .file_checks import check_json
from .version import __version__

#: The sidecar format this volplot writes and reads (``"schema"`` in the JSON).
SCHEMA = 1
#: Bytes read at a time when hashing files and arrays.
CHUNK = 1 << 20
#: The PNG text-chunk keyword that holds the recipe.
PNG_KEY = "volplot"
#: The PDF/SVG metadata key that holds the full recipe JSON (accepted by both backends).
METADATA_KEY = "Keywords"

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_TEXT = (b"tEXt", b"zTXt", b"iTXt")
_GLOB = "*?["
_FIELDS = ("schema", "created", "versions", "input", "transfer_function", "camera", "render",
           "figure")
_REQUIRED = ("input", "transfer_function", "camera", "render")


# -- small type checks for validation ----------------------------------------------------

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
_CAMERA = {"position": _VEC3, "target": _VEC3, "up": _VEC3, "projection": _STR, "lens": _NUM,
           "sensor_width": _NUM, "sensor_height": _NUM, "sensor_fit": _STR,
           "ortho_scale": _NUM, "resolution": _INT2, "pixel_aspect": _NUM, "shift_x": _NUM,
           "shift_y": _NUM, "clip_start": _NUM, "clip_end": _NUM}
#: The RenderSettings fields of schema 1.
_RENDER = {"name": _STR, "samples": _INT, "pixel_filter": _STR, "filter_width": _NUM,
           "biased": ("true or false", lambda v: isinstance(v, bool)), "step_rate": _NUM,
           "volume_bounces": _INT, "resolution": ("two integers or null", _or_none(_INT2[1])),
           "max_side": _INT_NONE, "threads": _INT_NONE, "device": ("a string or null",
                                                                   _or_none(_is_str)),
           "sampling_pattern": _STR, "seed": _INT,
           "adaptive_threshold": ("a number or null", _or_none(_is_num)),
           "supersample": _INT,
           "background": ("three numbers or a string", lambda v: _is_str(v) or _VEC3[1](v)),
           "file_format": _STR, "color_depth": _STR}
#: Render settings that change how fast an image is made, not the image (ignored by matches).
_SPEED_ONLY = ("threads",)


# -- JSON-ready values ---------------------------------------------------------------------

def _plain(obj):
    """``obj`` with numpy values, tuples and paths made JSON types (other objects kept, so
    that writing them fails with a clear error)."""
    if isinstance(obj, dict):
        return {_key(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, PurePath):
        return str(obj)
    return obj


def _key(k):
    if isinstance(k, np.generic):
        k = k.item()
    return str(k) if isinstance(k, (PurePath, int, float, bool)) else k


def _json_default(obj):
    """``json.dump``'s hook for what :func:`_plain` did not convert."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, PurePath):
        return str(obj)
    text = repr(obj)
    raise TypeError(f"a {type(obj).__name__} ({text[:60]}{'…' if len(text) > 60 else ''}) "
                    "cannot be stored in JSON")


def _compact(d) -> str:
    """One-line ASCII JSON (PNG tEXt is Latin-1, PDF strings stay ASCII)."""
    try:
        return json.dumps(d, separators=(",", ":"), allow_nan=False, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise ProvenanceError(f"the recipe cannot be stored as JSON: {exc}") from None


# -- versions and the recipe ---------------------------------------------------------------

def versions() -> dict:
    """volplot's, Python's and numpy's versions, and Blender's and Cycles' where ``bpy`` is
    already imported (else None; this never imports bpy).

    Cycles is built into Blender and has no version of its own: where its module is loaded
    it is recorded as ``"built into Blender <version>"``.

    >>> v = versions()
    >>> v["volplot"] == __version__ and v["python"] == platform.python_version()
    True
    """
    out = {"volplot": __version__, "blender": None, "cycles": None,
           "python": platform.python_version(), "numpy": np.__version__}
    bpy = sys.modules.get("bpy")
    app = getattr(bpy, "app", None)
    if app is not None:
        blender = getattr(app, "version_string", None)
        out["blender"] = str(blender) if blender else None
        build = getattr(app, "build_hash", None)
        if build:
            out["blender_build"] = build.decode() if isinstance(build, bytes) else str(build)
        cycles = sys.modules.get("_cycles")
        if cycles is not None:
            version = getattr(cycles, "version", None)
            out["cycles"] = str(version) if version else f"built into Blender {out['blender']}"
    return out


def _now() -> str:
    return datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclasses.dataclass
class Recipe:
    """Everything needed to remake an output: input, classification, view, render, layout.

    ``input`` comes from :func:`describe_input`. ``transfer_function``, ``camera`` and
    ``render`` are JSON-ready dicts; a TransferFunction, Camera or RenderSettings passed in
    is converted (``to_dict()``, every Camera field, every RenderSettings field).
    ``figure`` holds a figure's layout options (any JSON-able dict), ``versions`` what
    :func:`versions` says, ``created`` an ISO 8601 UTC time.
    """

    input: dict
    transfer_function: dict
    camera: dict
    render: dict
    figure: dict | None = None
    versions: dict = dataclasses.field(default_factory=lambda: versions())
    created: str = dataclasses.field(default_factory=_now)

    def __post_init__(self):
        from .camera import Camera
        from .render_settings import RenderSettings
        from .transfer import TransferFunction

        if isinstance(self.transfer_function, TransferFunction):
            self.transfer_function = self.transfer_function.to_dict()
        if isinstance(self.camera, Camera):
            self.camera = {f.name: getattr(self.camera, f.name)
                           for f in dataclasses.fields(Camera)}
        if isinstance(self.render, RenderSettings):
            self.render = dataclasses.asdict(self.render)
        for name in _FIELDS[1:]:
            setattr(self, name, _plain(getattr(self, name)))

    @property
    def remakeable(self) -> bool:
        """Whether the input can be found again: a file, a folder or an expression (an
        in-memory array or a Python function cannot)."""
        return isinstance(self.input, dict) and ("path" in self.input
                                                 or "expression" in self.input)

    def to_dict(self) -> dict:
        """The sidecar's JSON object (``"schema": 1`` first).

        >>> from volplot.camera import Camera
        >>> from volplot.render_settings import preset
        >>> from volplot.transfer import TransferFunction
        >>> r = Recipe({"expression": "x", "bounds": [[0, 1]] * 3, "shape": [2, 2, 2]},
        ...            TransferFunction.from_colormap("gray", vmin=0, vmax=1), Camera(),
        ...            preset("check"))
        >>> list(r.to_dict())[:3]
        ['schema', 'created', 'versions']
        """
        return {"schema": SCHEMA, **{name: getattr(self, name) for name in _FIELDS[1:]}}

    @classmethod
    def from_dict(cls, d, source: str = "<dict>") -> Recipe:
        """The inverse of :meth:`to_dict`, validated: a missing or mistyped key, or a sidecar
        of a newer schema, raises :class:`ProvenanceError` naming the key and ``source``."""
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
        unknown = sorted(set(d) - set(_FIELDS))
        if unknown:
            raise ProvenanceError(f"{source}: unknown key(s) {unknown} in a schema {SCHEMA} "
                                  "sidecar")
        for key in _REQUIRED:
            if key not in d:
                raise ProvenanceError(f"{source}: key {key!r} is missing")
        _check_input(d["input"], source)
        _check_fields(d["camera"], _CAMERA, "camera", source)
        _check_fields(d["render"], _RENDER, "render", source)
        for key, what, test in (("figure", "an object or null", _or_none(_is_dict)),
                                ("versions", "an object", _is_dict),
                                ("created", "a string", _is_str)):
            if key in d and not test(d[key]):
                raise ProvenanceError(f"{source}: key {key!r} should be {what}, "
                                      f"got {_short(d[key])}")
        recipe = cls(d["input"], d["transfer_function"], d["camera"], d["render"],
                     figure=d.get("figure"), versions=d.get("versions", {}),
                     created=d.get("created", ""))
        recipe._source = source
        recipe.transfer()  # the objects must build: errors name the file now, not later
        recipe.to_camera()
        recipe.settings()
        return recipe

    def _where(self) -> str:
        return getattr(self, "_source", "the recipe")

    def transfer(self):
        """The :class:`~volplot.transfer.TransferFunction`."""
        from .transfer import TransferFunction

        try:
            return TransferFunction.from_dict(self.transfer_function, f"{self._where()} "
                                              "(key 'transfer_function')")
        except TransferFunctionError as exc:
            raise ProvenanceError(str(exc)) from None

    def to_camera(self):
        """The :class:`~volplot.camera.Camera`."""
        from .camera import Camera

        try:
            return Camera(**self.camera)
        except (CameraError, TypeError, ValueError) as exc:
            raise ProvenanceError(f"{self._where()}: key 'camera': {exc}") from None

    def settings(self):
        """The :class:`~volplot.render_settings.RenderSettings` (every field as recorded)."""
        from .render_settings import RenderSettings

        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in self.render.items()}
        try:
            return RenderSettings(**fields)
        except TypeError as exc:
            raise ProvenanceError(f"{self._where()}: key 'render': {exc}") from None


def _is_dict(v) -> bool:
    return isinstance(v, dict)


def _short(v) -> str:
    text = json.dumps(v) if isinstance(v, (dict, list, str, int, float, bool)) else repr(v)
    return text if len(text) <= 60 else text[:57] + "…"


def _check_fields(d, spec: dict, name: str, source: str) -> None:
    if not isinstance(d, dict):
        raise ProvenanceError(f"{source}: key {name!r} should be an object, got {_short(d)}")
    for key, (what, test) in spec.items():
        if key not in d:
            raise ProvenanceError(f"{source}: key '{name}.{key}' is missing")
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


# -- describing an input -------------------------------------------------------------------

def file_sha256(path) -> str:
    """The SHA-256 hex digest of a file, read in 1 MiB chunks.

    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a"
    >>> _ = p.write_bytes(b"abc")
    >>> file_sha256(p)[:16]
    'ba7816bf8f01cfea'
    """
    return _file_digest(path).hexdigest()


def _file_digest(path):
    h = hashlib.sha256()
    buf = bytearray(CHUNK)
    view = memoryview(buf)
    with open(path, "rb", buffering=0) as f:
        while n := f.readinto(buf):
            h.update(view[:n])
    return h


def _members_digest(files, base: Path) -> tuple[str, int]:
    """(SHA-256 over each file's relative name and content digest, total size)."""
    h = hashlib.sha256(b"volplot folder 1\0")
    total = 0
    for f in files:
        rel = Path(os.path.relpath(f, base)).as_posix()
        h.update(rel.encode("utf-8") + b"\0" + _file_digest(f).digest())
        total += os.path.getsize(f)
    return h.hexdigest(), total


def _folder_files(folder: Path) -> list[Path]:
    """Every regular file under ``folder``, sorted by relative path (a stable order)."""
    out = []
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        out += [Path(root, f) for f in files if os.path.isfile(os.path.join(root, f))]
    return sorted(out, key=lambda p: Path(os.path.relpath(p, folder)).as_posix())


def _pattern_files(pattern: str) -> list[Path]:
    from .readers._common import natural_sorted

    return [p for p in natural_sorted(glob.glob(pattern)) if p.is_file()]


def _pattern_base(pattern: str) -> Path:
    """The folder part of a glob pattern before its first wildcard."""
    parts = Path(pattern).parts
    keep = []
    for part in parts[:-1]:
        if any(c in part for c in _GLOB):
            break
        keep.append(part)
    return Path(*keep) if keep else Path(".")


def _fingerprint(path: Path, kind: str) -> dict:
    """size, sha256 (and files) of a file, a folder or a glob pattern's matches."""
    if kind == "file":
        return {"size": path.stat().st_size, "sha256": file_sha256(path)}
    if kind == "folder":
        files, base = _folder_files(path), path
    else:
        files, base = _pattern_files(str(path)), _pattern_base(str(path))
    digest, total = _members_digest(files, base)
    return {"files": len(files), "size": total, "sha256": digest}


def _relative(path: Path, folder: Path) -> str:
    """``path`` relative to ``folder`` when they share a folder below the file-system root
    (POSIX separators), else absolute."""
    try:
        rel = os.path.relpath(path, folder)
        common = os.path.commonpath([path, folder])
    except ValueError:  # different drives
        return Path(path).as_posix()
    if Path(common).parent == Path(common):  # only the root in common
        return Path(path).as_posix()
    return Path(rel).as_posix()


def _describe_path(path: Path, kind: str, folder: Path, frame, options) -> dict:
    absolute = Path(os.path.abspath(path))
    return {"path": _relative(absolute, folder), "absolute": absolute.as_posix(),
            "kind": kind, **_fingerprint(absolute, kind), "options": _plain(options),
            "frame": None if frame is None else int(frame)}


def _array_digest(a) -> str:
    """SHA-256 of an array's elements in C order, hashed slab by slab (no full copy)."""
    h = hashlib.sha256()
    shape = tuple(np.shape(a))
    if not shape or shape[0] == 0:
        h.update(np.ascontiguousarray(np.asarray(a)).tobytes())
        return h.hexdigest()
    row = max(1, int(np.prod(shape[1:], dtype=np.int64)) * np.dtype(a.dtype).itemsize)
    step = max(1, CHUNK // row)
    for i in range(0, shape[0], step):
        h.update(np.ascontiguousarray(np.asarray(a[i:i + step])))
    return h.hexdigest()


def describe_input(source, sidecar_folder, *, frame: int | None = None, bounds=None,
                   shape=None, **reader_options) -> dict:
    """The recipe's ``input`` for ``source``.

    - A file: its path relative to ``sidecar_folder`` where they share a folder (else
      absolute), also its absolute path, size and SHA-256 (streamed in 1 MiB chunks), the
      reader options and ``frame``.
    - A folder (a DICOM series, TIFF slices, a .zarr store): every file under it, sorted
      by relative name; the SHA-256 covers each file's name and content; ``files`` counts
      them and ``size`` is their total. A glob pattern: the files it matches, the same way.
    - An expression string: the text, ``bounds`` and ``shape`` (both required) and options.
      For a file, ``shape`` and ``bounds`` are reader options like the others (raw files
      take ``shape=``).
    - An array (or Volume, memmap, zarr or dask array): SHA-256, shape and dtype only; such
      a recipe is not remakeable (the data is not on disk), nor is one from a function.

    >>> describe_input("x + y", ".", bounds=((0, 1),) * 3, shape=(4, 4, 4))["shape"]
    [4, 4, 4]
    >>> d = describe_input(np.zeros((2, 2, 2), np.float32), ".")
    >>> d["array"]["shape"], d["array"]["dtype"]
    ([2, 2, 2], 'float32')
    """
    from .volume import Volume

    folder = Path(os.path.abspath(sidecar_folder))
    if isinstance(source, os.PathLike) or (isinstance(source, str) and _is_path(source)):
        extra = {k: v for k, v in (("bounds", bounds), ("shape", shape)) if v is not None}
        return _describe_existing(source, folder, frame, {**extra, **reader_options})
    if isinstance(source, str):
        return _describe_expression(source, bounds, shape, reader_options)
    if isinstance(source, Volume):
        return {"array": _array_info(source.data), "volume": _plain(source.provenance),
                "note": _NOT_REMAKEABLE}
    if callable(source):
        return {"function": {"name": getattr(source, "__qualname__", repr(source)),
                             "module": getattr(source, "__module__", None)},
                "bounds": _plain(bounds), "shape": _plain(shape), "note": _NOT_REMAKEABLE}
    if not hasattr(source, "shape") or not hasattr(source, "dtype"):
        source = np.asarray(source)
    return {"array": _array_info(source), "options": _plain(reader_options),
            "note": _NOT_REMAKEABLE}


_NOT_REMAKEABLE = ("an in-memory input: this output cannot be remade from its sidecar "
                   "alone; save the data to a file and plot the file to make it remakeable")


def _array_info(a) -> dict:
    return {"sha256": _array_digest(a), "shape": [int(n) for n in np.shape(a)],
            "dtype": str(np.dtype(a.dtype))}


def _is_path(text: str) -> bool:
    from .readers import SUFFIXES

    return (os.path.exists(text) or text.lower().endswith(SUFFIXES)
            or (any(c in text for c in _GLOB) and bool(glob.glob(text))))


def _describe_existing(source, folder: Path, frame, options) -> dict:
    text = os.fspath(source)
    if os.path.isdir(text):
        return _describe_path(Path(text), "folder", folder, frame, options)
    if os.path.isfile(text):
        return _describe_path(Path(text), "file", folder, frame, options)
    if any(c in text for c in _GLOB):
        if not _pattern_files(text):
            raise ProvenanceError(f"no files match {text}")
        return _describe_path(Path(text), "pattern", folder, frame, options)
    raise ProvenanceError(f"the input {text} does not exist")


def _describe_expression(text: str, bounds, shape, options) -> dict:
    from .expression import compile_expression

    try:
        compile_expression(text)
    except ExpressionError as exc:
        raise ProvenanceError(f"{text!r} is neither an existing file or folder nor a valid "
                              f"expression ({exc})") from None
    if bounds is None or shape is None:
        raise ProvenanceError(f"the expression {text!r} needs bounds=((x0, x1), (y0, y1), "
                              "(z0, z1)) and shape=(nx, ny, nz) to be recorded")
    return {"expression": text, "bounds": _plain(bounds), "shape": _plain(shape),
            "options": _plain(options)}


# -- sidecar files -------------------------------------------------------------------------

def sidecar_path(output) -> Path:
    """The sidecar of ``output``: its full name plus ``.json``.

    >>> sidecar_path("figs/fig.pdf").as_posix()
    'figs/fig.pdf.json'
    """
    output = Path(output)
    return output.with_name(output.name + ".json")


def write_sidecar(output, recipe: Recipe) -> Path:
    """Write ``recipe`` next to ``output`` (:func:`sidecar_path`) atomically: the JSON is
    checked whole before it replaces an existing sidecar, which stays as it was on any
    error (a value that cannot be stored in JSON raises :class:`ProvenanceError`). The
    input's relative path is recomputed for the sidecar's own folder."""
    path = sidecar_path(output)
    d = recipe.to_dict()
    inp = d.get("input") if isinstance(d, dict) else None
    if isinstance(inp, dict) and isinstance(inp.get("absolute"), str):
        d = {**d, "input": {**inp, "path": _relative(Path(inp["absolute"]),
                                                     Path(os.path.abspath(path.parent)))}}
    with replacing(path, check=check_json) as tmp, open(tmp, "w", encoding="utf-8") as f:
        try:
            json.dump(d, f, indent=1, allow_nan=False, default=_json_default)
        except (TypeError, ValueError) as exc:
            raise ProvenanceError(f"cannot write {path}: {exc}; {path.name} is "
                                  "unchanged") from None
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    return path


def _sidecar_of(path) -> Path:
    """A sidecar path given either the sidecar or its output."""
    path = Path(path)
    if path.name.endswith(".json") and not sidecar_path(path).exists():
        return path
    return sidecar_path(path)


def read_sidecar(path) -> Recipe:
    """The Recipe in a sidecar; ``path`` is the sidecar or the output it belongs to.

    A missing file, text that is not JSON, a sidecar from a newer volplot or a missing or
    mistyped key raise :class:`ProvenanceError` naming the file.
    """
    sidecar = _sidecar_of(path)
    try:
        text = sidecar.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ProvenanceError(f"no provenance sidecar {sidecar}: the output was not made by "
                              "volplot, or its sidecar was not copied along with it") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProvenanceError(f"cannot read the provenance sidecar {sidecar}: {exc}") from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ProvenanceError(f"{sidecar} is not valid JSON ({exc}); the sidecar is "
                              "damaged") from None
    return Recipe.from_dict(d, str(sidecar))


def resolve_input(recipe: Recipe, sidecar_folder, allow_changed: bool = False) -> Path:
    """The recipe's input file, folder or pattern as an absolute path: first relative to
    ``sidecar_folder``, then the recorded absolute path.

    Its size and SHA-256 (for folders and patterns also the file count) must match the
    recipe, else :class:`ProvenanceError` says it was modified; ``allow_changed=True``
    warns and returns it anyway. A missing input, an expression or an in-memory array
    (nothing on disk) raise :class:`ProvenanceError`.
    """
    inp, where = recipe.input, recipe._where()
    if "expression" in inp:
        raise ProvenanceError(f"the input of {where} is the expression "
                              f"{inp['expression']!r}, not a file; remake it from the "
                              "expression with the recorded bounds and shape")
    if "path" not in inp:
        raise ProvenanceError(f"the input of {where} was {_NOT_REMAKEABLE}")
    folder = Path(os.path.abspath(sidecar_folder))
    recorded = Path(inp["path"])
    candidates = [recorded] if recorded.is_absolute() else [folder / recorded]
    if isinstance(inp.get("absolute"), str) and Path(inp["absolute"]) not in candidates:
        candidates.append(Path(inp["absolute"]))
    kind = inp.get("kind", "file")
    found = next((c for c in candidates if _exists(c, kind)), None)
    if found is None:
        looked = " or ".join(str(c) for c in candidates)
        raise ProvenanceError(f"the input {inp['path']} of {where} is missing (looked for "
                              f"{looked}); put it back or pass its new location")
    found = Path(os.path.normpath(found))
    if kind == "file" and found.stat().st_size != inp["size"]:  # no need to hash
        now = {"size": found.stat().st_size, "sha256": None}
    else:
        now = _fingerprint(found, kind)
    changed = [k for k in ("files", "size", "sha256") if k in inp and now[k] != inp[k]]
    if changed:
        what = ", ".join(f"{k} {inp[k]} then, {now[k]} now" for k in changed
                         if k != "sha256" and now[k] is not None)
        message = (f"{found} was modified since the figure was made (sha256 "
                   f"{inp['sha256'][:16]}… recorded{'; ' + what if what else ''}); pass "
                   "--allow-changed-input (allow_changed=True) to remake anyway")
        if not allow_changed:
            raise ProvenanceError(message)
        warnings.warn(message, stacklevel=2)
    return found


def _exists(path: Path, kind: str) -> bool:
    if kind == "folder":
        return path.is_dir()
    if kind == "pattern":
        return bool(_pattern_files(str(path)))
    return path.is_file()


def matches(recipe_a: Recipe, recipe_b: Recipe) -> bool:
    """Whether two recipes describe the same job: the same input content (hash, options,
    frame; not where it lies), transfer function and camera (to 1e-9), render settings
    (except ``threads``, which changes only the speed) and figure layout. ``created`` and
    ``versions`` are ignored.
    """
    def job_input(d):
        return {k: v for k, v in d.items() if k not in ("path", "absolute", "note")}

    def job_render(d):
        return {k: v for k, v in d.items() if k not in _SPEED_ONLY}

    return (job_input(recipe_a.input) == job_input(recipe_b.input)
            and job_render(recipe_a.render) == job_render(recipe_b.render)
            and recipe_a.figure == recipe_b.figure
            and recipe_a.transfer().isclose(recipe_b.transfer())
            and recipe_a.to_camera().isclose(recipe_b.to_camera()))


# -- embedding in images and figures -------------------------------------------------------

def png_text_chunks(recipe: Recipe) -> dict[str, str]:
    """``{"volplot": compact JSON}``: the text chunk for a PNG writer (PIL's ``PngInfo``,
    matplotlib's ``metadata=``), ASCII so it fits a Latin-1 ``tEXt`` chunk."""
    return {PNG_KEY: _compact(recipe.to_dict())}


def pdf_metadata(recipe: Recipe, format: str = "pdf") -> dict[str, str]:
    """matplotlib ``savefig(metadata=...)`` for a PDF (or, with ``format="svg"``, an SVG):
    ``Creator`` names volplot, ``Subject`` (SVG: ``Description``) says in words what was
    plotted, and ``Keywords`` holds the full recipe JSON (the one key that both backends
    accept as one string)."""
    inp = recipe.input
    what = (inp.get("path") or inp.get("expression")
            or ("an in-memory array" if "array" in inp else "a Python function"))
    tf = recipe.transfer_function.get("name") or "a transfer function"
    summary = (f"volume plot of {what}, {tf}, render preset "
               f"{recipe.render.get('name', '?')}; made by volplot on {recipe.created}")
    if format not in ("pdf", "svg"):
        raise ProvenanceError(f"format must be 'pdf' or 'svg', got {format!r}")
    return {"Creator": f"volplot {__version__}",
            "Subject" if format == "pdf" else "Description": summary,
            METADATA_KEY: _compact(recipe.to_dict())}


def _png_chunk(ctype: bytes, data: bytes) -> bytes:
    return struct.pack(">I4s", len(data), ctype) + data + struct.pack(
        ">I", zlib.crc32(data, zlib.crc32(ctype)))


def _damaged(path, what: str) -> ProvenanceError:
    return ProvenanceError(f"{path} is not a whole PNG file: {what}")


def _png_start(f, path) -> tuple[int, int]:
    """Read the signature and IHDR (left for the chunk walk); width and height."""
    head = f.read(24)
    if len(head) < 24 or head[:8] != _PNG_SIGNATURE or head[12:16] != b"IHDR":
        raise _damaged(path, "it does not start with a PNG signature and IHDR chunk")
    f.seek(8)
    return struct.unpack(">II", head[16:24])


def _check_png(path, width: int, height: int, written: dict) -> None:
    """The rewritten PNG starts as the original did, holds every byte written and ends with
    IEND (unless the original had bytes after its IEND); works for any file name."""
    with open(path, "rb") as f:
        try:
            whole = _png_start(f, path) == (width, height)
        except ProvenanceError:
            whole = False
        size = f.seek(0, os.SEEK_END)
        f.seek(max(0, size - 12))
        whole = whole and size == written.get("size") and (
            written.get("trailing") or f.read() == _png_chunk(b"IEND", b""))
    if not whole:
        raise incomplete(path)


def _chunk_head(f, path) -> tuple[int, bytes]:
    head = f.read(8)
    if len(head) < 8:
        raise _damaged(path, "it ends before its IEND chunk")
    return struct.unpack(">I4s", head)


def _chunk_data(f, length: int, ctype: bytes, path) -> bytes:
    data, crc = f.read(length), f.read(4)
    if len(data) < length or len(crc) < 4:
        raise _damaged(path, f"its {ctype.decode('latin-1')} chunk is cut short")
    if struct.unpack(">I", crc)[0] != zlib.crc32(data, zlib.crc32(ctype)):
        raise _damaged(path, f"the CRC of its {ctype.decode('latin-1')} chunk does not match")
    return data


def _copy_chunk(src, dst, length: int, ctype: bytes, path) -> None:
    """Copy one chunk's data and CRC byte for byte (in 1 MiB pieces), checking the CRC."""
    dst.write(struct.pack(">I4s", length, ctype))
    crc, left = zlib.crc32(ctype), length
    while left:
        piece = src.read(min(left, CHUNK))
        if not piece:
            raise _damaged(path, f"its {ctype.decode('latin-1')} chunk is cut short")
        crc = zlib.crc32(piece, crc)
        dst.write(piece)
        left -= len(piece)
    stored = src.read(4)
    if len(stored) < 4 or struct.unpack(">I", stored)[0] != crc:
        raise _damaged(path, f"the CRC of its {ctype.decode('latin-1')} chunk does not match")
    dst.write(stored)


def _text_of(ctype: bytes, data: bytes) -> tuple[str, str | None]:
    """(keyword, text) of a tEXt, zTXt or iTXt chunk (text None where undecodable)."""
    key, _, rest = data.partition(b"\0")
    keyword = key.decode("latin-1")
    try:
        if ctype == b"tEXt":
            return keyword, rest.decode("latin-1")
        if ctype == b"zTXt":
            return keyword, zlib.decompress(rest[1:]).decode("latin-1")
        compressed = rest[:1] == b"\x01"
        _lang, _, rest = rest[2:].partition(b"\0")
        _translated, _, text = rest.partition(b"\0")
        return keyword, (zlib.decompress(text) if compressed else text).decode("utf-8")
    except (zlib.error, UnicodeDecodeError):
        return keyword, None


def embed_png(path, recipe: Recipe) -> None:
    """Add the recipe to an existing PNG as a ``tEXt`` chunk named ``volplot`` just before
    its first IDAT chunk (replacing an older ``volplot`` chunk), atomically: every other
    byte is copied unchanged, CRCs are checked, and the file changes only when the new one
    is whole."""
    path = Path(path)
    text = png_text_chunks(recipe)[PNG_KEY]
    chunk = _png_chunk(b"tEXt", PNG_KEY.encode("latin-1") + b"\0" + text.encode("latin-1"))
    with open(path, "rb") as f:
        width, height = _png_start(f, path)
    written = {}
    with replacing(path, check=lambda p: _check_png(p, width, height, written)) as tmp, \
            open(path, "rb") as src, open(tmp, "wb") as dst:
        _png_start(src, path)
        dst.write(_PNG_SIGNATURE)
        inserted = False
        while True:
            length, ctype = _chunk_head(src, path)
            if ctype in _PNG_TEXT:
                data = _chunk_data(src, length, ctype, path)
                if _text_of(ctype, data)[0] != PNG_KEY:
                    dst.write(_png_chunk(ctype, data))
                continue
            if ctype == b"IDAT" and not inserted:
                dst.write(chunk)
                inserted = True
            _copy_chunk(src, dst, length, ctype, path)
            if ctype == b"IEND":
                break
        if not inserted:
            raise _damaged(path, "it has no IDAT (image data) chunk")
        while piece := src.read(CHUNK):  # anything after IEND stays as it was
            dst.write(piece)
            written["trailing"] = True
        dst.flush()
        os.fsync(dst.fileno())
        written["size"] = dst.tell()


def read_png_recipe(path) -> Recipe | None:
    """The recipe in a PNG's ``volplot`` text chunk (tEXt, zTXt or iTXt), or None."""
    path = Path(path)
    with open(path, "rb") as f:
        _png_start(f, path)
        while True:
            length, ctype = _chunk_head(f, path)
            if ctype == b"IEND":
                return None
            if ctype not in _PNG_TEXT:
                f.seek(length + 4, os.SEEK_CUR)
                continue
            keyword, text = _text_of(ctype, _chunk_data(f, length, ctype, path))
            if keyword != PNG_KEY:
                continue
            source = f"the {PNG_KEY!r} text chunk of {path}"
            try:
                d = json.loads(text) if text is not None else None
            except json.JSONDecodeError as exc:
                raise ProvenanceError(f"{source} is not valid JSON ({exc})") from None
            return Recipe.from_dict(d, source)


__all__ = ["CHUNK", "METADATA_KEY", "PNG_KEY", "SCHEMA", "Recipe", "describe_input",
           "embed_png", "file_sha256", "matches", "pdf_metadata", "png_text_chunks",
           "read_png_recipe", "read_sidecar", "resolve_input", "sidecar_path", "versions",
           "write_sidecar"]
