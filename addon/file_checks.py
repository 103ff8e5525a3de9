"""Is a freshly written file whole? Cheap structural checks, read from the file's own index.

Atomic writes (volplot.atomic) run one of these on the temporary file before it replaces
the target, because some writers do not report a full disk: OpenVDB's ``write`` returns
normally after the disk filled up, leaving a truncated file. Each check reads a few
kilobytes, not the voxels or pixels:

- ``.vdb``: the header, each grid's descriptor and metadata; the last grid must end where
  the file ends (OpenVDB records every grid's end offset after writing it).
- ``.png``: the IHDR size and the closing IEND chunk.
- ``.exr`` (single-part scan lines, as Blender writes them): the data window and the last
  chunk of the offset table, which must end where the file ends.
- ``.tif``: every strip or tile of the first page lies inside the file.
- ``.pdf``: the header and the closing ``%%EOF``; ``.svg``: the XML parses.
- ``.json``: the text parses.

Each raises :class:`volplot.errors.WriteError` (via ``volplot.atomic.incomplete``).

>>> import pathlib, tempfile
>>> p = pathlib.Path(tempfile.mkdtemp()) / "t.json"
>>> _ = p.write_text('{"a": 1')
>>> check_json(p)
Traceback (most recent call last):
...
volplot.errors.WriteError: the file was written incompletely ...
"""

from __future__ import annotations

import json
import os
import struct
from pathlib import Path

from .atomic import incomplete

_VDB_MAGIC = 0x56444220
_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_PNG_END = b"\x00\x00\x00\x00IEND\xaeB`\x82"
_EXR_MAGIC = 20000630
#: Scan lines per chunk by EXR compression code (NONE, RLE, ZIPS, ZIP, PIZ, PXR24, B44,
#: B44A, DWAA, DWAB, HTJ2K).
_EXR_LINES = {0: 1, 1: 1, 2: 1, 3: 16, 4: 32, 5: 16, 6: 32, 7: 32, 8: 32, 9: 256, 10: 16}


class _ShortFileError(Exception):
    """The file ended before its index said it would."""


def _reader(f):
    size = os.fstat(f.fileno()).st_size

    def take(n: int) -> bytes:
        if n > size:  # a garbage length: never allocate it
            raise _ShortFileError
        b = f.read(n)
        if len(b) != n:
            raise _ShortFileError
        return b

    return take


def check_vdb(path, names=None) -> None:
    """The OpenVDB file at ``path`` is whole and holds grids ``names`` (in order, if given)."""
    path = Path(path)
    size = os.path.getsize(path)
    found = []
    try:
        with open(path, "rb") as f:
            take = _reader(f)
            u32 = lambda: struct.unpack("<I", take(4))[0]  # noqa: E731
            text = lambda: take(u32()).decode("utf-8", "replace")  # noqa: E731
            magic, version, _major, _minor = struct.unpack("<qIII", take(20))
            if magic != _VDB_MAGIC:
                raise _ShortFileError
            take(1 + 36)  # has-grid-offsets flag, UUID
            for _ in range(u32()):  # file metadata: name, type, value
                text(), text(), take(u32())
            count = u32()
            end = f.tell()
            for _ in range(count):
                name = text().split("\x1e")[0]  # unique names carry a suffix after RS
                text(), text()  # grid type, instance parent
                grid_pos, block_pos, end = struct.unpack("<qqq", take(24))
                if not 0 < grid_pos <= block_pos <= end <= size:
                    raise _ShortFileError
                found.append(name)
                if version >= 222:  # the grid's compression flags, then its metadata
                    f.seek(grid_pos + 4)
                    for _ in range(u32()):
                        text(), text(), take(u32())
                    if f.tell() > block_pos:
                        raise _ShortFileError
                f.seek(end)
    except (_ShortFileError, struct.error, OSError):
        raise incomplete(path) from None
    if end != size or (names is not None and found != list(names)):
        raise incomplete(path)


def check_image(path, width: int | None = None, height: int | None = None) -> None:
    """The PNG, EXR, TIFF, PDF or SVG at ``path`` is whole (and, for the raster formats,
    ``width`` × ``height`` where given)."""
    path = Path(path)
    suffix = path.suffix.lower()
    try:
        ok = {".png": _png_whole, ".exr": _exr_whole, ".tif": _tiff_whole,
              ".tiff": _tiff_whole, ".pdf": _pdf_whole, ".svg": _svg_whole}[suffix](
            path, width, height)
    except (_ShortFileError, struct.error, OSError, ValueError):
        ok = False
    if not ok:
        raise incomplete(path)


def check_json(path) -> None:
    """The file at ``path`` holds one whole JSON document."""
    try:
        json.loads(Path(path).read_text(encoding="utf-8"))
    except (ValueError, OSError):
        raise incomplete(path) from None


def _png_whole(path: Path, width: int, height: int) -> bool:
    with open(path, "rb") as f:
        head = f.read(24)
        f.seek(-len(_PNG_END), os.SEEK_END)
        tail = f.read()
    size = struct.unpack(">II", head[16:24])
    return head[:8] == _PNG_MAGIC and head[12:16] == b"IHDR" and tail == _PNG_END \
        and _size_ok(size, width, height)


def _size_ok(size, width, height) -> bool:
    return width is None or tuple(size) == (width, height)


def _pdf_whole(path: Path, width, height) -> bool:
    with open(path, "rb") as f:
        head = f.read(5)
        f.seek(max(0, os.path.getsize(path) - 1024))
        tail = f.read()
    return head == b"%PDF-" and b"%%EOF" in tail


def _svg_whole(path: Path, width, height) -> bool:
    import xml.etree.ElementTree as ET

    try:
        return ET.parse(path).getroot().tag.endswith("svg")
    except ET.ParseError:
        return False


def _exr_whole(path: Path, width: int, height: int) -> bool:
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        take = _reader(f)
        magic, version = struct.unpack("<ii", take(8))
        if magic != _EXR_MAGIC:
            return False
        if version & 0x1A00:  # tiled, deep or multi-part: only the magic is checked
            return True
        attributes = {}
        while True:
            name = _c_string(take)
            if not name:
                break
            _c_string(take)
            (n,) = struct.unpack("<i", take(4))
            attributes[name.decode("latin-1")] = take(n)
        x0, y0, x1, y1 = struct.unpack("<iiii", attributes["dataWindow"])
        lines = _EXR_LINES.get(attributes["compression"][0], 1)
        chunks = -(-(y1 - y0 + 1) // lines)
        take(8 * (chunks - 1))
        (last,) = struct.unpack("<q", take(8))
        f.seek(last)
        _y, n = struct.unpack("<ii", take(8))
    return _size_ok((x1 - x0 + 1, y1 - y0 + 1), width, height) and last + 8 + n == size


def _c_string(take) -> bytes:
    out = b""
    while (c := take(1)) != b"\x00":
        out += c
    return out


def _tiff_whole(path: Path, width: int, height: int) -> bool:
    import tifffile

    size = os.path.getsize(path)
    with tifffile.TiffFile(path) as tif:
        page = tif.pages.first
        ends = [o + n for o, n in zip(page.dataoffsets, page.databytecounts)]
        return bool(ends) and max(ends) <= size and all(n > 0 for n in page.databytecounts) \
            and _size_ok(page.shape[1::-1], width, height)
