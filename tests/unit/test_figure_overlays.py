"""Scale bars, axes and orientation letters land where the camera projects them, and
figures are sized in millimetres and written as PNG/TIFF/PDF/SVG (issue: figures)."""

import math
import re
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

from volplot.camera import Camera
from volplot.colorspace import linear_to_srgb
from volplot.errors import VolplotError
from volplot.figure import layout, overlays
from volplot.figure.layout import FigureError, Panel, compose, save

ORTHO = Camera(position=(0.3, -0.2, 10), target=(0.3, -0.2, 0), up=(0, 1, 0),
               projection="ORTHO", ortho_scale=4.0, resolution=(200, 100))
PERSP = Camera(position=(0, 0, 10), target=(0, 0, 0), up=(0, 1, 0), projection="PERSP",
               lens=50, sensor_width=36, resolution=(200, 100))


def image_axes(camera):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 2))
    ax = fig.add_axes((0, 0, 1, 1))
    w, h = camera.resolution
    overlays.show_render(ax, np.zeros((h, w, 3)))
    return fig, ax


@pytest.mark.parametrize("value", [0.0042, 0.01, 1.0, 3.7, 19.99, 20.0, 73.0, 999.0, 1e6])
def test_nice_length_is_the_largest_1_2_5_below(value):
    length = overlays.nice_length(value)
    mantissa = length / 10 ** math.floor(math.log10(length))
    assert length <= value * (1 + 1e-12) and round(mantissa, 9) in (1.0, 2.0, 5.0)
    following = {1.0: 2.0, 2.0: 5.0, 5.0: 10.0}[round(mantissa, 9)]
    assert length / mantissa * following > value


def test_nice_length_refuses_nonsense():
    with pytest.raises(Exception, match="positive"):
        overlays.nice_length(0)


def test_scalebar_orthographic_is_exact():
    fig, ax = image_axes(ORTHO)
    bar = overlays.draw_scalebar(ax, ORTHO, "mm")
    expected_ppu = 200 / 4.0  # the width is fitted: 200 px across ortho_scale
    assert bar["length"] == 1.0 and abs(bar["pixels"] - 1.0 * expected_ppu) < 1e-9
    x = bar["line"].get_xdata()
    assert abs(abs(x[1] - x[0]) - 1.0 * expected_ppu) <= 0.5
    assert bar["text"].get_text() == "1 mm"


@pytest.mark.parametrize("length, text", [(1, "1 voxel"), (2, "2 voxels")])
def test_a_scalebar_in_voxels_counts_them(length, text):
    fig, ax = image_axes(ORTHO)
    assert overlays.draw_scalebar(ax, ORTHO, "voxels", length=length)["text"].get_text() \
        == text


def _overlapping(ax, mine):
    """The texts of ``ax`` (other than ``mine``) whose boxes overlap one of ``mine``."""
    boxes = [a.get_window_extent() for a in mine]
    return [t.get_text() for t in ax.texts if t not in mine
            and any(t.get_window_extent().overlaps(b) for b in boxes)]


def test_a_scalebar_moves_to_a_free_corner():
    fig, ax = image_axes(ORTHO)
    taken = ax.text(195, 95, "a long axis name (mm)", ha="right", va="bottom", fontsize=7)
    bar = overlays.draw_scalebar(ax, ORTHO, "mm", avoid=[taken])
    assert bar["location"] == "lower left"
    assert not _overlapping(ax, [bar["line"], bar["text"]])
    assert len(ax.lines) == 1 and len(ax.texts) == 2  # the refused corner left nothing
    with pytest.raises(VolplotError, match="upper left"):
        overlays.draw_scalebar(ax, ORTHO, "mm", location="middle")


@pytest.mark.parametrize("projection", ["PERSP", "ORTHO"])
def test_a_figures_scalebar_keeps_off_the_axes_labels(projection):
    """Small three-quarter panels with box axes: the axes' labels fill the lower corners,
    and the scale bar goes where it covers none of them."""
    from volplot.transfer import TransferFunction

    bounds = ((-1, -1, -1), (1, 1, 1))
    cams = Camera.frame_views(bounds, ["figure", "iso"], projection=projection, margin=0.14,
                              resolution=(160, 160))
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
    panels = [Panel(np.zeros((160, 160, 4), np.float32), c, tf, bounds=bounds, units="mm")
              for c in cams]
    compose(panels, width="single", colorbar="shared", scalebar=True, axes=True)
    for p in panels:
        bar = p.overlays["scalebar"]
        assert not _overlapping(bar["text"].axes, [bar["line"], bar["text"]]), bar["location"]


@pytest.mark.parametrize("margin, inside", [(None, True), (0.14, False)])
def test_box_axes_labels_stay_inside_small_panels(margin, inside):
    """Three perspective views across one column: framed with layout.axes_margin, every
    label of the box axes lies inside its own render (a fixed 14 % margin lets them run
    into the neighbouring panel), and no two tick labels of an axis overlap."""
    from volplot.transfer import TransferFunction

    bounds = ((0, 0, 0), (64, 64, 64))
    views = ["figure", "iso", (1, -1, 0.5)]
    margin = layout.axes_margin("single", len(views)) if margin is None else margin
    cams = Camera.frame_views(bounds, views, projection="PERSP", margin=margin,
                              resolution=(128, 128))
    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
    panels = [Panel(np.zeros((128, 128, 4), np.float32), c, tf, bounds=bounds, units="mm")
              for c in cams]
    fig = compose(panels, width="single", colorbar="shared", axes=True)
    fig.draw_without_rendering()
    spill = []
    for ax in fig.axes[:3]:
        frame = ax.get_window_extent()
        boxes = [(t.get_text(), t.get_window_extent()) for t in ax.texts]
        spill += [text for text, b in boxes if b.x0 < frame.x0 - 1 or b.x1 > frame.x1 + 1
                  or b.y0 < frame.y0 - 1 or b.y1 > frame.y1 + 1]
        if inside:
            assert not [(a, b) for (a, ba), (b, bb) in zip(boxes, boxes[1:])
                        if a[0].isdigit() and b[0].isdigit() and ba.overlaps(bb)]
    assert (not spill) == inside, spill


def test_scalebar_perspective_holds_at_the_target_depth():
    fig, ax = image_axes(PERSP)
    bar = overlays.draw_scalebar(ax, PERSP, "µm", fraction=0.3)
    ppu = 200 / (36 / 50 * 10)  # width / (sensor / lens · distance)
    assert abs(bar["pixels"] - bar["length"] * ppu) <= 0.5
    assert bar["length"] == overlays.nice_length(0.3 * 200 / ppu)
    assert bar["text"].get_text().endswith("µm (at centre)")


def test_axes_edges_and_ticks_land_on_the_projected_box():
    cam = Camera.frame(np.array([[-1.0, -2.0, 0.0], [3.0, 2.0, 1.5]]), view="iso",
                       projection="PERSP", resolution=(160, 120))
    fig, ax = image_axes(cam)
    lo, hi = np.array([-1.0, -2.0, 0.0]), np.array([3.0, 2.0, 1.5])
    drawn = overlays.draw_axes(ax, cam, (lo, hi), "mm")
    assert len(drawn["edges"]) == 12
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    cx, cy, _ = cam.project(corners)
    projected = {(round(float(a), 6), round(float(b), 6)) for a, b in zip(cx, cy)}
    ends = {(round(p[0], 6), round(p[1], 6)) for _, a, b in drawn["edges"] for p in (a, b)}
    assert ends == projected
    for axis, (values, px, py) in drawn["ticks"].items():
        assert len(values) >= 2 and all(lo[axis] <= v <= hi[axis] for v in values)
        steps = np.diff(values)
        assert np.allclose(steps, steps[0]) and overlays.nice_length(steps[0]) == steps[0]
        edge = next((a, b) for ax_, a, b in drawn["edges"]
                    if ax_ == axis and _on_segment(px[0], py[0], a, b))
        for x, y in zip(px, py):  # every tick lies on that projected edge
            assert _on_segment(x, y, *edge)


@pytest.mark.parametrize("projection", ["ORTHO", "PERSP"])
def test_axis_labels_grow_away_from_the_box(projection):
    """No tick label covers the box edge it labels (wide labels such as "-0.5" used to be
    centred across it), and each axis name overlaps no other text."""
    from matplotlib.figure import Figure

    lo, hi = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    cam = Camera.frame(np.stack([lo, hi]), view="iso", projection=projection,
                       resolution=(256, 256), margin=0.14)
    fig = Figure(figsize=(2.2, 2.2), dpi=300)
    ax = fig.add_axes((0, 0, 1, 1))
    overlays.show_render(ax, np.zeros((256, 256, 3)))
    drawn = overlays.draw_axes(ax, cam, (lo, hi), fontsize=5)
    boxes = {t: t.get_window_extent() for t in ax.texts}
    for _, px, py in drawn["ticks"].values():
        for x, y in ax.transData.transform(np.column_stack([px, py])):
            assert not any(b.contains(x, y) for b in boxes.values())
    names = [t for t in ax.texts if t.get_text() in "xyz"]
    assert len(names) == 3
    for name in names:
        others = [b for t, b in boxes.items() if t is not name]
        assert not any(boxes[name].overlaps(b) for b in others), name.get_text()


def _on_segment(x, y, a, b, tol=1e-6):
    a, b, p = np.asarray(a), np.asarray(b), np.array([x, y])
    d = b - a
    t = np.dot(p - a, d) / np.dot(d, d)
    return -tol <= t <= 1 + tol and np.linalg.norm(a + t * d - p) < 1e-4 * max(1, np.linalg.norm(d))


def test_orientation_letters_of_an_axial_view():
    """Looking down −z with +y up, in RAS: R points right, A up the screen, S at the viewer."""
    fig, ax = image_axes(ORTHO)
    arms = overlays.draw_orientation(ax, ORTHO, "RAS")
    assert arms["R"][0] > 0.9 and abs(arms["R"][1]) < 1e-6
    assert arms["A"][1] < -0.9  # screen y grows downwards
    assert arms["S"] == (0.0, 0.0)
    lps = overlays.draw_orientation(ax, ORTHO, "LPS")
    assert lps["L"][0] > 0.9 and lps["P"][1] < -0.9


def test_widths_in_journal_units():
    assert layout.width_inches("single") * 25.4 == pytest.approx(89)
    assert layout.width_inches("double") * 25.4 == pytest.approx(183)
    assert layout.width_inches("85mm") * 25.4 == pytest.approx(85)
    assert layout.width_inches("3.5in") == pytest.approx(3.5)
    assert layout.width_inches(120) * 25.4 == pytest.approx(120)
    for bad in ("wide", -3, "xmm"):
        with pytest.raises(FigureError, match="width"):
            layout.width_inches(bad)


def test_display_image_composites_in_linear_light():
    rgba = np.array([[[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 1.0], [0.25, 0.0, 0.0, 0.5]]])
    shown = layout.display_image(rgba, background=(1.0, 1.0, 1.0))
    np.testing.assert_allclose(shown[0, 0], [1, 1, 1])
    np.testing.assert_allclose(shown[0, 1], linear_to_srgb(np.array([0.5, 0, 0])))
    np.testing.assert_allclose(shown[0, 2], linear_to_srgb(np.array([0.75, 0.5, 0.5])))
    clear = layout.display_image(rgba, background=None)  # straight alpha for transparency
    np.testing.assert_allclose(clear[0, 2], [*linear_to_srgb(np.array([0.5, 0, 0])), 0.5])


def _panel(k=0):
    rng = np.random.default_rng(k)
    img = np.zeros((100, 200, 4), np.float32)
    img[30:70, 60:140] = [*rng.random(3), 1.0]
    return Panel(img, ORTHO, bounds=((-1, -1, -1), (1, 1, 1)), units="mm", title=f"view {k}")


def test_figure_is_sized_in_millimetres_with_letters():
    fig = compose([_panel(0), _panel(1)], width="double", colorbar=None, scalebar=True,
                  axes=True, title="two views")
    assert fig.get_figwidth() * 25.4 == pytest.approx(183)
    texts = [t.get_text() for t in fig.texts]
    assert "a" in texts and "b" in texts
    assert fig.get_figheight() < fig.get_figwidth()  # two 2:1 panels side by side


def test_png_and_tiff_carry_the_dpi(tmp_path):
    fig = compose([_panel()], width="single", colorbar=None, scalebar=True)
    png = save(fig, tmp_path / "fig.png", dpi=300)
    data = png.read_bytes()
    i = data.index(b"pHYs")
    ppm = int.from_bytes(data[i + 4:i + 8], "big")
    assert ppm == round(300 / 0.0254)
    from PIL import Image

    with Image.open(png) as im:
        assert im.size[0] == round(fig.get_figwidth() * 300)
    tif = save(fig, tmp_path / "fig.tif", dpi=300)
    with Image.open(tif) as im:
        assert round(im.info["dpi"][0]) == 300


def test_pdf_and_svg_keep_text_vector_and_the_render_raster(tmp_path):
    fig = compose([_panel()], width="single", colorbar=None, scalebar=True, axes=True)
    svg = save(fig, tmp_path / "fig.svg")
    root = ET.parse(svg).getroot()
    texts = ["".join(t.itertext()) for t in root.iter() if t.tag.endswith("text")]
    assert "1 mm" in texts and any(t.startswith("x (mm)") for t in texts)
    assert any(e.tag.endswith("image") for e in root.iter())
    pdf = save(fig, tmp_path / "fig.pdf", metadata={"Title": "volplot test"}).read_bytes()
    assert b"/Subtype /Image" in pdf and b"/FontFile2" in pdf  # embedded TrueType
    assert b"volplot test" in pdf
    streams = [zlib.decompress(m) for m in re.findall(rb"stream\r?\n(.*?)endstream", pdf, re.S)
               if m[:1] == b"x"]
    assert any(b"Tj" in s or b"TJ" in s for s in streams)  # text drawn as text


def test_bad_figure_requests_are_clear(tmp_path):
    with pytest.raises(FigureError, match="at least one panel"):
        compose([])
    with pytest.raises(FigureError, match="transfer function"):
        compose([_panel()], colorbar="shared")
    with pytest.raises(FigureError, match="bounds"):  # a perspective view draws the box
        compose([Panel(np.zeros((10, 10, 4)), PERSP)], colorbar=None, axes=True)
    with pytest.raises(FigureError, match="one of"):
        save(compose([_panel()], colorbar=None), tmp_path / "fig.jpg")


def _view_from(position, up):
    return Camera(position=position, target=(1.0, 2.0, 3.0), up=up, projection="ORTHO",
                  ortho_scale=40.0, resolution=(160, 120))


@pytest.mark.parametrize("name, position, up, across, upward", [
    ("lateral", (11, 2, 3), (0, 0, 1), (1, 1), (2, 1)),   # from +x: y to the right, z up
    ("top", (1, 2, 13), (0, 1, 0), (0, 1), (1, 1)),       # from +z: x right, y up
    ("front", (1, 12, 3), (0, 0, 1), (0, -1), (2, 1)),    # from +y: x falls to the right
])
def test_frame_axes_ticks_are_where_the_camera_projects_them(name, position, up, across,
                                                              upward):
    cam = _view_from(position, up)
    assert overlays.axis_aligned(cam) == (across, upward)
    fig, ax = image_axes(cam)
    drawn = overlays.draw_frame_axes(ax, cam, "mm")
    for key, (axis, values, pixels) in drawn.items():
        assert len(values) >= 3 and overlays.nice_length(values[1] - values[0]) == pytest.approx(
            values[1] - values[0])
        points = np.tile(np.asarray(cam.target, float), (len(values), 1))
        points[:, axis] = values
        px, py, _ = cam.project(points)
        np.testing.assert_allclose(pixels, px if key == "x" else py, atol=1e-6)
    assert ax.get_xlabel().startswith("← ") == (across[1] < 0)
    assert not ax.get_ylabel().endswith("↓")


def test_side_letters_of_the_three_standard_views():
    letters = {name: overlays.draw_side_letters(image_axes(cam)[1], cam, "RAS")
               for name, cam in (("lateral", _view_from((11, 2, 3), (0, 0, 1))),
                                 ("top", _view_from((1, 2, 13), (0, 1, 0))),
                                 ("front", _view_from((1, 12, 3), (0, 0, 1))))}
    assert letters["lateral"] == {"left": "P", "right": "A"}
    assert letters["top"] == {"left": "L", "right": "R"}
    assert letters["front"] == {"left": "R", "right": "L"}
    with pytest.raises(Exception, match="orthographic view along a world axis"):
        overlays.draw_side_letters(image_axes(PERSP)[1], PERSP)


def _gradient_panel():
    """A render whose values fall between 8-bit levels (a slow ramp)."""
    img = np.zeros((100, 200, 4), np.float32)
    img[..., 0] = np.linspace(0.2, 0.21, 200)[None, :]  # less than three 8-bit levels
    img[..., 3] = 1.0
    return Panel(img, ORTHO, units="mm")


@pytest.mark.parametrize("suffix", [".png", ".tif"])
def test_sixteen_bit_figures_keep_the_renders_precision(tmp_path, suffix):
    import tifffile
    from PIL import Image

    fig = compose([_gradient_panel()], width="single", colorbar=None, scalebar=True,
                  background=(1.0, 1.0, 1.0))
    eight = np.asarray(Image.open(save(fig, tmp_path / "f8.png", dpi=150)).convert("RGBA"),
                       float)
    path = save(fig, tmp_path / f"f16{suffix}", dpi=150, depth=16)
    if suffix == ".tif":
        deep = tifffile.imread(path).astype(float)
        with tifffile.TiffFile(path) as tif:
            assert tif.pages.first.tags["XResolution"].value == (150, 1)
    else:
        deep = _read_png16(path)
        data = path.read_bytes()
        assert data[24] == 16 and data[25] == 6  # 16-bit RGBA
        assert int.from_bytes(data[data.index(b"pHYs") + 4:][:4], "big") == round(150 / 0.0254)
    assert deep.shape == eight.shape
    # the same figure: Agg blends antialiased marks over the render in 8 bits, deep in floats
    assert np.abs(deep / 257 - eight).max() <= 2 and np.mean(np.abs(deep / 257 - eight) > 1) < 1e-3
    inside = deep[20:-20, 20:-20, 0]  # in the render: more shades than 8 bits can hold
    assert len(np.unique(inside)) > 3 * len(np.unique(np.round(inside / 257)))


def _read_png16(path):
    """The pixels of the unfiltered 16-bit RGBA PNG that deep.write_png16 writes."""
    data = path.read_bytes()
    w, h = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    i = data.index(b"IDAT")
    n = int.from_bytes(data[i - 4:i], "big")
    raw = np.frombuffer(zlib.decompress(data[i + 4:i + 4 + n]), np.uint8).reshape(h, -1)
    assert (raw[:, 0] == 0).all()  # filter type 0 on every row
    return raw[:, 1:].copy().view(">u2").reshape(h, w, 4).astype(float)


def test_depth_is_8_or_16(tmp_path):
    with pytest.raises(FigureError, match="8 or 16"):
        save(compose([_panel()], colorbar=None), tmp_path / "f.png", depth=12)


def test_a_transparent_figure_keeps_the_renders_alpha(tmp_path):
    from PIL import Image

    img = np.zeros((100, 200, 4), np.float32)
    img[40:60, 80:120] = [0.25, 0.0, 0.0, 0.5]  # premultiplied, as Cycles' film gives it
    fig = compose([Panel(img, ORTHO, units="mm")], colorbar=None, background=None)
    with Image.open(save(fig, tmp_path / "clear.png", dpi=100)) as im:
        rgba = np.asarray(im.convert("RGBA"), float)
    assert rgba[2, 2, 3] == 0  # no figure background
    ax = fig.axes[0].get_position()
    h, w = rgba.shape[:2]
    row = int((1 - (ax.y0 + ax.y1) / 2) * h)
    col = int((ax.x0 + ax.x1) / 2 * w)
    assert rgba[row, col, 3] == pytest.approx(127.5, abs=1)  # the render's own alpha
    straight = linear_to_srgb(np.array([0.5]))[0] * 255  # 0.25 / 0.5, shown in sRGB
    assert rgba[row, col, 0] == pytest.approx(straight, abs=1.5)
    corner = rgba[int((1 - ax.y1) * h) + 3, int(ax.x0 * w) + 3]
    assert corner[3] == 0  # transparent render pixels stay transparent


def test_panel_camera_matches_the_image_and_the_data_depth():
    """A camera read back from a scene (target one unit ahead) and rendered smaller than it
    was framed for still gives the scale bar of the framed camera (issue: the UI's Export
    Figure drew its bar off the image, at the wrong scale)."""
    from dataclasses import replace

    from volplot.figure.overlays import pixels_per_unit
    from volplot.render_job import panel_camera

    bounds = ((-40.0, -40.0, -40.0), (40.0, 40.0, 40.0))
    framed = Camera.frame(bounds, "iso", projection="PERSP", resolution=(1920, 1080))
    eye = np.asarray(framed.position)
    ahead = np.asarray(framed.target) - eye
    read_back = replace(framed, target=tuple(eye + ahead / np.linalg.norm(ahead)))
    image = np.zeros((144, 256, 4), np.float32)
    shown = panel_camera(read_back, image, bounds)
    assert shown.resolution == (256, 144)
    assert pixels_per_unit(shown) == pytest.approx(pixels_per_unit(framed) * 256 / 1920,
                                                   rel=1e-6)


@pytest.mark.parametrize("colorbar", ["shared", "each"])
def test_no_figure_text_is_below_the_journal_minimum(colorbar):
    """Every text a figure draws (tick labels of the opacity axis included) is at least
    5 pt, journals' smallest."""
    from matplotlib.text import Text

    from volplot.transfer import TransferFunction

    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
    panels = [Panel(_panel(k).image, ORTHO, tf, bounds=((-1, -1, -1), (1, 1, 1)), units="mm",
                    title=f"view {k}") for k in range(2)]
    fig = compose(panels, width="single", colorbar=colorbar, scalebar=True, axes=True,
                  title="two views")
    fig.draw_without_rendering()  # makes the tick labels
    sizes = {t.get_text(): t.get_fontsize() for t in fig.findobj(Text)
             if t.get_visible() and t.get_text().strip()}
    assert "opacity" in sizes and "1" in sizes
    small = {text: size for text, size in sizes.items() if size < layout.MIN_FONT_PT}
    assert not small, small


@pytest.mark.parametrize("alpha, figure_bg, expected", [
    (1.0, (1.0, 1.0, 1.0), "white"),   # a render on black: white overlays
    (0.0, (1.0, 1.0, 1.0), "black"),   # a transparent render on a white figure
    (0.0, None, "black"),              # ... on a transparent figure (a white page)
])
def test_overlays_stand_out_on_the_render_as_shown(alpha, figure_bg, expected):
    from matplotlib.colors import to_rgb

    img = np.zeros((100, 200, 4), np.float32)
    img[..., 3] = alpha
    panel = Panel(img, ORTHO, bounds=((-1, -1, -1), (1, 1, 1)), units="mm", space="RAS")
    compose([panel], colorbar=None, scalebar=True, background=figure_bg)
    bar = panel.overlays["scalebar"]
    assert to_rgb(bar["line"].get_color()) == to_rgb(expected)
    assert to_rgb(bar["text"].get_color()) == to_rgb(expected)


def _texts_outside(fig):
    """Visible texts that reach past the figure's edges."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.text import Text

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer, frame = canvas.get_renderer(), fig.bbox
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip():
            box = t.get_window_extent(renderer)
            if box.x0 < frame.x0 - 1 or box.x1 > frame.x1 + 1 or box.y0 < frame.y0 - 1 \
                    or box.y1 > frame.y1 + 1:
                out.append(t.get_text())
    return out, renderer


def test_a_narrow_figure_keeps_its_text_inside_and_its_ticks_apart():
    """Three views in a single column: the shared colorbar goes under the panels (beside
    them it would be too short for its label), nothing reaches past the figure's edges,
    and the axes' tick labels do not run into each other."""
    from volplot.transfer import TransferFunction

    tf = TransferFunction.from_colormap("viridis", vmin=0, vmax=1)
    cam = Camera(position=(1200, 1200, 10), target=(1200, 1200, 0), up=(0, 1, 0),
                 projection="ORTHO", ortho_scale=2400.0, resolution=(100, 100))
    panels = [Panel(np.zeros((100, 100, 4), np.float32), cam, tf,
                    bounds=((0, 0, 0), (2400, 2400, 2400)), units="µm", title=f"view {k}",
                    label="signal (counts per second)", value_range=(0.0, 2.0))
              for k in range(3)]
    fig = compose(panels, width="single", colorbar="shared", scalebar=True, axes=True)
    outside, renderer = _texts_outside(fig)
    assert not outside, outside
    bar = fig.axes[-1]
    assert bar.get_position().width > bar.get_position().height  # across, under the panels
    for ax in fig.axes[:3]:
        boxes = sorted((t.get_window_extent(renderer) for t in ax.get_xticklabels()
                        if t.get_text()), key=lambda b: b.x0)
        assert all(a.x1 < b.x0 for a, b in zip(boxes, boxes[1:])), [b.x0 for b in boxes]


def test_a_legend_is_as_wide_as_its_longest_name():
    from volplot.transfer import TransferFunction

    tf = TransferFunction.labels([1, 2])
    panel = Panel(np.zeros((100, 100, 4), np.float32), ORTHO, tf,
                  names={1.0: "cortex", 2.0: "white matter of the left hemisphere"})
    fig = compose([panel], width="single", colorbar="shared")
    outside, _ = _texts_outside(fig)
    assert not outside, outside
