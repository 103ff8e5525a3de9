"""Recipe values as JSON: numpy values, tuples and paths made JSON types, and errors that
name what cannot be stored."""

from __future__ import annotations

import json
from pathlib import PurePath

import numpy as np

from ..errors import ProvenanceError


def plain(obj):
    """``obj`` with numpy values, tuples and paths made JSON types (other objects kept, so
    that writing them fails with a clear error)."""
    if isinstance(obj, dict):
        return {_key(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, PurePath):
        return str(obj)
    return obj


def _key(k):
    if isinstance(k, np.generic):
        k = k.item()
    return str(k) if isinstance(k, (PurePath, int, float, bool)) else k


def json_default(obj):
    """``json.dump``'s hook for what :func:`plain` did not convert."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, PurePath):
        return str(obj)
    text = repr(obj)
    raise TypeError(f"a {type(obj).__name__} ({text[:60]}{'…' if len(text) > 60 else ''}) "
                    "cannot be stored in JSON")


def compact(d) -> str:
    """One-line ASCII JSON (PNG tEXt is Latin-1, PDF strings stay ASCII)."""
    try:
        return json.dumps(d, separators=(",", ":"), allow_nan=False, default=json_default)
    except (TypeError, ValueError) as exc:
        raise ProvenanceError(f"the recipe cannot be stored as JSON: {exc}") from None
