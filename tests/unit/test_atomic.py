"""Atomic replacement: the target changes only on success and nothing is left behind."""

import pytest

from volplot.atomic import replacing
from volplot.errors import WriteError


def test_the_temporary_path_is_new_and_replaces_the_target(tmp_path):
    target = tmp_path / "figure.png"
    target.write_bytes(b"old")
    with replacing(target) as tmp:
        assert not tmp.exists()  # the writer creates it: no truncation of an existing file
        assert tmp.parent == tmp_path and tmp.suffix == target.suffix
        tmp.write_bytes(b"new")
        assert target.read_bytes() == b"old"
    assert target.read_bytes() == b"new"
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]


def test_a_failed_write_leaves_the_target_and_no_temporary_files(tmp_path):
    target = tmp_path / "grid.vdb"
    target.write_bytes(b"good")
    with pytest.raises(OSError, match="disk full"), replacing(target) as tmp:
        tmp.write_bytes(b"half")
        raise OSError("disk full")
    assert target.read_bytes() == b"good"
    assert [p.name for p in tmp_path.iterdir()] == ["grid.vdb"]


def test_a_writer_that_writes_nothing_fails_and_keeps_the_target(tmp_path):
    target = tmp_path / "a.json"
    target.write_text("{}")
    with pytest.raises(WriteError, match="no file.*a.json is unchanged"), replacing(target):
        pass
    assert target.read_text() == "{}"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_a_new_target_appears_only_when_the_write_succeeds(tmp_path):
    target = tmp_path / "new.vdb"
    with pytest.raises(RuntimeError), replacing(target) as tmp:
        assert tmp != target
        tmp.write_bytes(b"half")
        assert not target.exists()
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_permissions_and_symbolic_links_are_kept(tmp_path):
    import os

    target = tmp_path / "private.json"
    target.write_text("old")
    target.chmod(0o600)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    with replacing(link) as tmp:
        tmp.write_text("new")
    assert link.is_symlink() and target.read_text() == "new"
    assert os.stat(target).st_mode & 0o777 == 0o600
