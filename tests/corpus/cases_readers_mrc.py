"""Corpus: MRC/CCP4 maps (``.mrc``, ``.map``) — truncated, huge and negative header sizes,
unknown modes, bad axis maps and voxel sizes, other formats named ``.mrc``, and header
origins, start indices, axis permutations and big-endian files read exactly."""

import mrcfile
import numpy as np

from corpus import case
from corpus._readers import call, exact, frames, patched
from volplot.errors import ReaderError

A = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # [x, y, z]


def _mrc(tmp, name="v.mrc", a=A, voxel=(0.5, 2.0, 3.0), **header):
    """``a`` ([x, y, z]) as an MRC map ([z, y, x] sections), with header fields set."""
    path = tmp / name
    with mrcfile.new(path, overwrite=True) as m:
        m.set_data(np.ascontiguousarray(a.transpose(2, 1, 0)))
        m.voxel_size = voxel
        for key, value in header.items():
            setattr(m.header, key, value)
    return path


def _int32s(*values) -> bytes:
    return np.array(values, "<i4").tobytes()


def _edited(tmp, offset, new, **kw):
    path = _mrc(tmp, **kw)
    path.write_bytes(patched(path.read_bytes(), offset, new))
    return path


for entry in ("load", "info"):
    @case(f"mrc: a map cut short in its data ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.mrc is truncated: its header claims 2×3×4 voxels of mode 2, 1120 bytes "
                r"with the header, but the file holds 1064")
    def _(tmp, entry=entry):
        path = _mrc(tmp)
        path.write_bytes(path.read_bytes()[:1064])
        return call(entry, path)

    @case(f"mrc: a header claiming 10^15 voxels ({entry})", "huge", peak_mib=32,
          raises=ReaderError, match=r"v\.mrc is truncated: its header claims "
                                    r"100000×100000×100000 voxels")
    def _(tmp, entry=entry):
        return call(entry, _edited(tmp, 0, _int32s(10**5, 10**5, 10**5)))

    @case(f"mrc: a negative size in the header ({entry})", "corrupt", raises=ReaderError,
          match=r"v\.mrc: the MRC header's sizes nx, ny, nz = \(-2, 3, 4\) must be ≥ 1")
    def _(tmp, entry=entry):
        return call(entry, _edited(tmp, 0, _int32s(-2, 3, 4)))


@case("mrc: a file cut inside its header", "corrupt", raises=ReaderError,
      match=r"v\.mrc: not a readable MRC file .*enough bytes for MRC header")
def _(tmp):
    path = _mrc(tmp)
    path.write_bytes(path.read_bytes()[:500])
    return call("load", path)


@case("mrc: random bytes named .map", "corrupt", raises=ReaderError,
      match=r"noise\.map: not a readable MRC file .*Map ID string not found")
def _(tmp):
    (tmp / "noise.map").write_bytes(np.random.default_rng(3).bytes(2000))
    return call("load", tmp / "noise.map")


@case("mrc: an unknown mode", "corrupt", raises=ReaderError,
      match=r"v\.mrc: not a readable MRC file .*Unrecognised mode '99'")
def _(tmp):
    return call("info", _edited(tmp, 12, _int32s(99)))


@case("mrc: an axis map that is no permutation", "corrupt", raises=ReaderError,
      match=r"v\.mrc: header axis map mapc/mapr/maps = \[1, 1, 3\] is not a permutation")
def _(tmp):
    return call("load", _edited(tmp, 64, _int32s(1, 1, 3)))


@case("mrc: a zero sampling grid (mx = my = mz = 0)", "message", raises=ReaderError,
      match=r"v\.mrc: the file gives spacing \[inf, inf, inf\], not three positive numbers; "
            r"pass spacing=")
def _(tmp):
    return call("load", _edited(tmp, 28, _int32s(0, 0, 0)))


@case("mrc: a NaN header origin", "message", raises=ReaderError,
      match=r"v\.mrc: the file gives origin \[nan, 0\.0, 0\.0\], not three finite numbers")
def _(tmp):
    return call("load", _edited(tmp, 196, np.array([np.nan, 0, 0], "<f4").tobytes()))


@case("mrc: a voxel size of 0, overridden with spacing=", "accepted",
      check=exact(A, spacing=(1, 1, 1), units="Å"))
def _(tmp):
    return call("load", _mrc(tmp, voxel=0.0), spacing=(1, 1, 1))


@case("mrc: a NIfTI file named .mrc", "wrong-data", raises=ReaderError,
      match=r"scan\.mrc: not a readable MRC file .*\(its content looks like a NIfTI-1 file: "
            r"rename it to end in \.nii\)")
def _(tmp):
    import nibabel

    nibabel.save(nibabel.Nifti1Image(A, np.eye(4)), tmp / "scan.nii")
    return call("load", (tmp / "scan.nii").rename(tmp / "scan.mrc"))


@case("mrc: a 2-D image", "wrong-data", raises=ReaderError,
      match=r"v\.mrc: a volume needs 3-D data, this file holds shape \(3, 4\)")
def _(tmp):
    path = tmp / "v.mrc"
    with mrcfile.new(path) as m:
        m.set_data(np.ones((3, 4), np.float32))
    return call("load", path)


@case("mrc: a NaN-filled map", "wrong-data", raises=ReaderError,
      match=r"v\.mrc: 24 of 24 values are NaN or Inf")
def _(tmp):
    return call("load", _mrc(tmp, a=np.full((2, 3, 4), np.nan, np.float32)))


@case("mrc: header origin and voxel size", "accepted",
      check=exact(A, spacing=(0.5, 2, 3), origin=(1, 2, 3), units="Å"))
def _(tmp):
    return call("load", _mrc(tmp, origin=(1.0, 2.0, 3.0)))


@case("mrc: int16 with start indices as the origin", "accepted",
      check=exact(A, spacing=(2, 2, 2), origin=(2, 4, 6)))
def _(tmp):
    return call("load", _mrc(tmp, a=A.astype(np.int16), voxel=2.0, nxstart=1, nystart=2,
                             nzstart=3))


@case("mrc: columns along z (mapc, mapr, maps = 3, 1, 2)", "accepted",
      check=exact(A.transpose(1, 2, 0), spacing=(0.5, 2, 3)))
def _(tmp):
    return call("load", _mrc(tmp, mapc=3, mapr=1, maps=2))


@case("mrc: a big-endian map", "accepted", check=exact(A, spacing=(0.5, 2, 3)))
def _(tmp):
    return call("load", _mrc(tmp, a=A.astype(">f4")))


@case("mrc: a stack of two volumes is a series", "accepted", check=frames(A, A + 1))
def _(tmp):
    path = tmp / "stack.mrc"
    with mrcfile.new(path) as m:
        m.set_data(np.stack([A.transpose(2, 1, 0), A.transpose(2, 1, 0) + 1]))
        m.voxel_size = 1.0
    return call("load", path)
