"""Corpus: damaged files that hang or exhaust a C library (OpenVDB's tree reader, libhdf5's
global heap), which no Python bound can stop: volplot reads them in a child process
(readers.isolated), so each ends in a ReaderError within the read's time limit and the
process that asked keeps its memory. Found by tools/fuzz.py."""

import struct

import numpy as np

import volplot
from corpus import case
from corpus._readers import call
from volplot.errors import ReaderError

LIMIT = {"env": {"VOLPLOT_READ_SECONDS": "5"}, "seconds": 30, "peak_mib": 16}
TIMED_OUT = r"reading it did not finish in 5 s \(its {} library hangs on some damaged files\)"


def _vdb(tmp, damage):
    path = tmp / "t.vdb"
    volplot.write_vdb(path, volplot.Volume.from_array(
        np.arange(24, dtype=np.float32).reshape(4, 3, 2), spacing=(0.5, 0.7, 1.1),
        origin=(1, 2, 3)))  # a ScaleTranslateMap transform
    data = bytearray(path.read_bytes())
    damage(data)
    path.write_bytes(bytes(data))
    return path


def _tile_count(data):
    """The root node's tile count (after the transform's six Vec3d, the buffer count and
    the background): 0 → 0x89000000."""
    at = data.index(b"ScaleTranslateMap") + len(b"ScaleTranslateMap") + 6 * 24
    assert data[at:at + 4] == struct.pack("<i", 1)
    data[at + 8:at + 12] = struct.pack("<I", 0x89000000)


def _delayed_load_count(data):
    """The entry count of OpenVDB's own delayed-load metadata: 1 → 4194305."""
    at = data.index(b"__delayedload") + len(b"__delayedload") + 4
    data[at + 2] = 64


for label, damage in (("a damaged root tile count", _tile_count),
                      ("a damaged delayed-load entry count", _delayed_load_count)):
    for entry in ("load", "info") if damage is _delayed_load_count else ("load",):
        case(f"vdb: {label} (OpenVDB hangs or allocates; {entry})", "native",
             raises=ReaderError, match=r"t\.vdb: (" + TIMED_OUT.format("vdb") +
             r"|its vdb library ran out of memory|its vdb library crashed)", **LIMIT)(
            lambda tmp, damage=damage, entry=entry: call(entry, _vdb(tmp, damage)))


def _h5(tmp):
    import h5py

    path = tmp / "h.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("v", data=np.zeros((2, 3, 4), np.uint8)).attrs["units"] = "mm"
    data = bytearray(path.read_bytes())
    heap = data.index(b"GCOL")  # the global heap collection that holds "mm"
    data[heap + 48:heap + 56] = bytes(8)  # its free-space object's size: 0
    path.write_bytes(bytes(data))
    return path


for entry in ("load", "info"):
    case(f"hdf5: a string attribute's heap with a zero-size free object (libhdf5 loops; "
         f"{entry})", "native", raises=ReaderError,
         match=r"h\.h5: " + TIMED_OUT.format("hdf5"), **LIMIT)(
        lambda tmp, entry=entry: call(entry, _h5(tmp)))
