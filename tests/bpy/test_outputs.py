"""render() writes PNG (8/16-bit), EXR and TIFF from one render, atomically, and returns
the float image with its wall time and settings."""

import bpy
import numpy as np
import pytest
from PIL import Image

import volplot
from volplot.colorspace import linear_to_srgb
from volplot.errors import RenderError, WriteError


def read_uint16(path) -> np.ndarray:
    """A 16-bit PNG's pixels as integers, row 0 at the top, read by Blender itself with no
    colour conversion."""
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        img.colorspace_settings.name = "Non-Color"
        w, h = img.size
        px = np.empty(w * h * img.channels, np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return np.round(px.reshape(h, w, -1)[::-1] * 65535).astype(np.uint16)


@pytest.fixture
def gaussian_plot(empty_scene):
    return volplot.plot("exp(-8*(x*x + y*y + z*z))", bounds=((-1, 1),) * 3, shape=(24,) * 3,
                        cmap="inferno", opacity="linear", resolution=(40, 30))


def test_files_from_one_render(gaussian_plot, tmp_path):
    paths = [tmp_path / "a.png", tmp_path / "b.exr", tmp_path / "c.tif"]
    result = volplot.render("check", paths=paths, color_depth="16")
    assert result.rgba.shape == (30, 40, 4) and result.rgba.dtype == np.float32
    assert result.seconds > 0 and result.settings.name == "check"
    assert [p.name for p in result.files] == ["a.png", "b.exr", "c.tif"]
    assert paths[0].read_bytes()[24] == 16  # PNG IHDR bit depth
    png16 = read_uint16(paths[0])[..., :3].astype(float)
    srgb = linear_to_srgb(np.clip(result.rgba[..., :3].astype(float), 0, 1))
    assert np.abs(png16 - np.round(srgb * 65535)).max() <= 1
    exr = volplot.cycles.read_exr(paths[1])
    np.testing.assert_array_equal(exr, result.rgba)
    tif = np.asarray(Image.open(paths[2]))
    assert tif.shape[:2] == (30, 40)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.exr", "c.tif"]


def test_eight_bit_png_is_the_rounded_float_image(gaussian_plot, tmp_path):
    result = volplot.render("check", paths=[tmp_path / "a.png"], color_depth="8")
    png = np.asarray(Image.open(tmp_path / "a.png").convert("RGB"), int)
    srgb = np.round(linear_to_srgb(np.clip(result.rgba[..., :3], 0, 1)) * 255)
    assert np.abs(png - srgb).max() <= 1


def test_unknown_suffix_is_refused_before_rendering(gaussian_plot, tmp_path):
    with pytest.raises(RenderError, match="unknown image type"):
        volplot.render("check", paths=[tmp_path / "a.jpeg2"])


def test_no_camera_is_a_clear_error(gaussian_plot):
    bpy.context.scene.camera = None
    with pytest.raises(RenderError, match="no camera"):
        volplot.render("check")


def test_white_background_equals_transparent_composited_over_white(gaussian_plot):
    over_white = volplot.render("check", background=(1.0, 1.0, 1.0)).rgba
    clear = volplot.render("check", background="transparent").rgba
    composited = clear[..., :3] + (1 - clear[..., 3:]) * 1.0
    np.testing.assert_allclose(over_white[..., :3], composited, atol=2e-4)
    assert clear[..., 3].max() > 0.3 and clear[0, 0, 3] == 0


@pytest.mark.parametrize("suffix", [".png", ".exr", ".tif"])
def test_a_full_disk_keeps_the_old_image(gaussian_plot, full_disk, suffix, monkeypatch):
    """Blender's image writer on a full disk: a WriteError naming the file; the old image
    is intact byte for byte and no temporary file is left."""
    target = full_disk.folder / f"figure{suffix}"
    volplot.render("check", resolution=(8, 6), paths=[target])
    good = target.read_bytes()
    full_disk.fill(free=4 << 10)
    save = volplot.cycles._save

    def save_on_a_full_disk(*args, **kwargs):  # without a tmpfs the limit holds for the writer
        with full_disk.limit(4 << 10):
            return save(*args, **kwargs)

    monkeypatch.setattr(volplot.cycles, "_save", save_on_a_full_disk)
    with pytest.raises(WriteError, match=f"figure\\{suffix}"):
        volplot.render("check", resolution=(120, 90), paths=[target], color_depth="16")
    assert target.read_bytes() == good
    assert sorted(p.name for p in full_disk.folder.iterdir()) == sorted(
        {target.name, "filler"} & {p.name for p in full_disk.folder.iterdir()})


def test_every_written_image_passes_its_check(gaussian_plot, tmp_path):
    """The checks that guard the rename accept what Blender writes whole, and refuse the
    same file cut short by one byte."""
    from volplot.file_checks import check_image

    for suffix in (".png", ".exr", ".tif"):
        path = tmp_path / f"a{suffix}"
        volplot.render("check", resolution=(40, 30), paths=[path])
        check_image(path, 40, 30)
        cut = tmp_path / f"cut{suffix}"
        cut.write_bytes(path.read_bytes()[:-1])
        with pytest.raises(WriteError):
            check_image(cut, 40, 30)


def test_a_full_temporary_folder_is_a_clear_error(gaussian_plot, full_disk, monkeypatch):
    """Cycles' own image goes to the temporary folder; cut short there, it is refused
    before Blender reads it (Blender 5.0's EXR reader crashes on a truncated file)."""
    import tempfile

    full_disk.fill(free=4 << 10)
    monkeypatch.setattr(tempfile, "tempdir", str(full_disk.folder))
    with full_disk.limit(4 << 10), pytest.raises(RenderError, match="could not write its image"):
        volplot.render("check", resolution=(120, 90))


def test_supersampled_files_hold_the_filtered_image(gaussian_plot, tmp_path):
    """The publication preset filters 2×2 pixel centres in numpy; its files are that image
    written through the same colour management as Blender's own render result."""
    paths = [tmp_path / "a.png", tmp_path / "b.exr"]
    result = volplot.render("publication", paths=paths)
    assert result.rgba.shape == (30, 40, 4) and result.settings.supersample == 2
    np.testing.assert_array_equal(volplot.cycles.read_exr(paths[1]), result.rgba)
    png16 = read_uint16(paths[0])[..., :3].astype(float)
    srgb = linear_to_srgb(np.clip(result.rgba[..., :3].astype(float), 0, 1))
    assert np.abs(png16 - np.round(srgb * 65535)).max() <= 1
    assert not [im for im in bpy.data.images if im.name.startswith("volplot supersampled")]
