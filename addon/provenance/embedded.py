"""Recipes inside the outputs: a PNG's ``volplot`` text chunk (added to an existing PNG
byte for byte, atomically) and a PDF's or SVG's ``Keywords`` metadata."""

from __future__ import annotations

import json
import os
import struct
import zlib
from pathlib import Path

from ..atomic import incomplete, replacing
from ..errors import ProvenanceError
from ..version import __version__
from .inputs import CHUNK
from .jsonable import compact
from .recipe import Recipe

#: The PNG text-chunk keyword that holds the recipe.
PNG_KEY = "volplot"
#: The PDF/SVG metadata key that holds the full recipe JSON (accepted by both backends).
METADATA_KEY = "Keywords"

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_TEXT = (b"tEXt", b"zTXt", b"iTXt")


def png_text_chunks(recipe: Recipe) -> dict[str, str]:
    """``{"volplot": compact JSON}``: the text chunk for a PNG writer (PIL's ``PngInfo``,
    matplotlib's ``metadata=``), ASCII so it fits a Latin-1 ``tEXt`` chunk."""
    return {PNG_KEY: compact(recipe.to_dict())}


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
            METADATA_KEY: compact(recipe.to_dict())}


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
