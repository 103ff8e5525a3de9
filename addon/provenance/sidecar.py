"""Sidecar files: ``fig.pdf`` gets ``fig.pdf.json``, written atomically and read back
validated."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..atomic import replacing
from ..errors import ProvenanceError
from ..file_checks import check_json
from .inputs import relative
from .jsonable import json_default
from .recipe import Recipe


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
        d = {**d, "input": {**inp, "path": relative(Path(inp["absolute"]),
                                                     Path(os.path.abspath(path.parent)))}}
    with replacing(path, check=check_json) as tmp, open(tmp, "w", encoding="utf-8") as f:
        try:
            json.dump(d, f, indent=1, allow_nan=False, default=json_default)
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
