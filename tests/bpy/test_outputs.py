"""render() writes PNG (8/16-bit), EXR and TIFF from one render, atomically, and returns
the float image with its wall time and settings."""

import bpy
import numpy as np
import pytest
from PIL import Image

import volplot
from volplot.colorspace import linear_to_srgb
from volplot.errors import RenderError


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
