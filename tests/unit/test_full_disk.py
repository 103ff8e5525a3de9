"""Every writer on a full disk and in a read-only folder: a WriteError that names the path
and the cause, the old file intact byte for byte, no temporary file left (issue: do no
harm). OpenVDB itself reports nothing when the disk fills up; volplot.file_checks does."""

import numpy as np
import pytest

import volplot
from volplot.errors import VolplotError, WriteError
from volplot.metrics import save_comparison
from volplot.transfer import TransferFunction


def big_volume(n=48) -> volplot.Volume:
    """Noise does not compress: about 4·n³ bytes on disk."""
    return volplot.Volume.from_array(np.random.default_rng(0).random((n, n, n), np.float32))


def small_volume() -> volplot.Volume:
    return volplot.Volume.from_array(np.arange(64, dtype=np.float32).reshape(4, 4, 4))


def leftovers(folder, keep) -> list:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def test_vdb_on_a_full_disk_keeps_the_old_grid(full_disk):
    target = full_disk.folder / "grid.vdb"
    volplot.write_vdb(target, small_volume())
    good = target.read_bytes()
    full_disk.fill(free=64 << 10)
    with full_disk.limit(64 << 10), pytest.raises(WriteError) as err:
        volplot.write_vdb(target, big_volume())
    assert isinstance(err.value, VolplotError) and "grid.vdb" in str(err.value)
    assert "disk is full" in str(err.value) or "incompletely" in str(err.value)
    assert target.read_bytes() == good
    np.testing.assert_array_equal(volplot.read_vdb(target).array(), small_volume().array())
    assert leftovers(full_disk.folder, {"grid.vdb", "filler"}) == []


def test_a_new_vdb_on_a_full_disk_does_not_appear(full_disk):
    full_disk.fill(free=64 << 10)
    with full_disk.limit(64 << 10), pytest.raises(WriteError, match="new.vdb"):
        volplot.write_vdb(full_disk.folder / "new.vdb", big_volume())
    assert leftovers(full_disk.folder, {"filler"}) == []


def test_json_on_a_full_disk_keeps_the_old_file(full_disk):
    target = full_disk.folder / "tf.json"
    TransferFunction.from_colormap("gray", vmin=0, vmax=1).to_json(target)
    good = target.read_bytes()
    full_disk.fill(free=0)
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1, opacity="sigmoid")
    with full_disk.limit(16), pytest.raises(WriteError, match="tf.json"):
        tf.to_json(target)
    assert target.read_bytes() == good
    assert leftovers(full_disk.folder, {"tf.json", "filler"}) == []


def test_comparison_images_on_a_full_disk_keep_the_old_files(full_disk):
    a = np.random.default_rng(1).random((200, 200, 3))
    save_comparison(a * 0, a * 0, full_disk.folder, "old")
    before = {p.name: p.read_bytes() for p in full_disk.folder.iterdir()}
    full_disk.fill(free=0)
    with full_disk.limit(16), pytest.raises(WriteError):
        save_comparison(a, a[::-1], full_disk.folder, "old")
    after = {p.name: p.read_bytes() for p in full_disk.folder.iterdir() if p.name != "filler"}
    assert after == before


@pytest.mark.parametrize("writer", ["vdb", "json"])
def test_a_read_only_folder_is_named_as_such(read_only_folder, writer):
    path = read_only_folder / f"out.{writer}"
    with pytest.raises(WriteError, match="not writable") as err:
        if writer == "vdb":
            volplot.write_vdb(path, small_volume())
        else:
            TransferFunction.from_colormap("gray", vmin=0, vmax=1).to_json(path)
    assert str(read_only_folder) in str(err.value)
    assert "read-only" in str(err.value) or "permission denied" in str(err.value)
    assert list(read_only_folder.iterdir()) == []
