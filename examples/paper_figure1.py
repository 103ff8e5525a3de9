"""The reference paper's Figure 1: its implicit function f = x² + y² + z² − x⁴ − y⁴ − z⁴ on
[−1, 1]³ plotted four ways, (a) contours and (b) a density plot of the slice z = 0, (c) an
isosurface and (d) a volume rendering with the paper's threshold transfer function; the
volume rendering checked against the reference caster.

    .venv/bin/python examples/paper_figure1.py [--out out/paper_figure1.png] [--quick]
    blender -b --python examples/paper_figure1.py -- [--out out/paper_figure1.png] [--quick]

(the second line inside Blender with the extension installed). ``--out`` may end in .pdf or
.svg for vector text and lines.
"""

import argparse
import sys

import numpy as np

import volplot
from volplot.figure.colorbar import draw_colorbar
from volplot.figure.layout import display_image, save, width_inches
from volplot.look import default_transfer_function
from volplot.scene_camera import add_key_light
from volplot.transfer import TransferFunction

FUNCTION = "x**2 + y**2 + z**2 - x**4 - y**4 - z**4"
BOUNDS = ((-1.0, 1.0),) * 3
#: The isosurface's level: between the slice's saddles (0.25) and its maximum (0.5), so the
#: surface is one piece with a tunnel along each axis (above 0.5 it falls into 8 blobs).
ISO = 0.4
#: The paper's threshold: values below 180/255 of the maximum are transparent.
THRESHOLD = 180 / 255
GOLD = (0.9, 0.8, 0.5)  # sRGB albedo of the isosurface
LIGHT = (-0.4, -1.0, -0.6)  # the sun shines along this (world), from behind the viewer


def f(x, y, z):
    return x**2 + y**2 + z**2 - x**4 - y**4 - z**4


def isosurface(volume: volplot.Volume, size: int) -> volplot.Plot:
    """A shaded isosurface: opacity jumps from 0 to 1 across ``ISO`` and the unit distance
    is half a voxel, so the level set is an opaque, scattering skin lit by a sun."""
    top = volume.value_range[1]
    tf = TransferFunction([0.0, top], [GOLD, GOLD], [0.0, ISO - 0.01, ISO, top],
                          [0.0, 0.0, 1.0, 1.0], 0.0, top, unit_distance=0.01,
                          outside="transparent")
    p = volplot.plot(volume, cmap=tf, view="figure", projection="PERSP",
                     resolution=(size, size), empty=True, mode="lit", light=LIGHT)
    add_key_light(LIGHT, strength=6.0, scene=p.scene)
    return p


def volume_rendering(volume: volplot.Volume, size: int) -> volplot.Plot:
    """The paper's transfer function: transparent below 180/255 of the maximum, colour and
    opacity rising above it in volplot's default look (as ``volplot demo`` draws it)."""
    top = volume.value_range[1]
    tf = default_transfer_function(volume, "viridis", vmin=top * THRESHOLD, vmax=top,
                                   outside="transparent")
    return volplot.plot(volume, cmap=tf, view="figure", projection="PERSP",
                        resolution=(size, size), empty=True)


def figure(iso_rgba, vr_rgba, vr_tf, slice_n: int):
    """The four panels side by side, a double-column figure (matplotlib)."""
    from matplotlib.figure import Figure

    fs = 7.0
    w = width_inches("double")
    pt = 1 / 72
    side = 1.26  # inches: each panel's square
    left_2d, bar = 0.30, 0.09  # room for y tick labels; a colorbar's width
    gap_2d, gap_3d = 0.16, 0.10
    bar_room = 0.62  # a colorbar, its tick labels and its label
    x0 = (w - (2 * (left_2d + side) + gap_2d + bar_room + 2 * side + gap_3d + bar_room)) / 2
    bottom, head = 0.36, fs * 2.4 * pt
    h = bottom + side + head + 0.05
    fig = Figure(figsize=(w, h))
    fig.patch.set_facecolor("white")
    lefts = [x0 + left_2d]
    lefts.append(lefts[0] + side + gap_2d + left_2d)
    lefts.append(lefts[1] + side + bar_room)
    lefts.append(lefts[2] + side + gap_3d)
    axes = [fig.add_axes((x / w, bottom / h, side / w, side / h)) for x in lefts]

    s = np.linspace(-1, 1, slice_n)
    x, y = np.meshgrid(s, s, indexing="xy")
    fz = f(x, y, 0.0)
    levels = np.linspace(0.05, 0.45, 9)
    a, b, c, d = axes
    a.contour(x, y, fz, levels=levels, cmap="viridis", vmin=0, vmax=0.5, linewidths=0.7)
    a.contour(x, y, fz, levels=[ISO], colors="black", linewidths=1.2)
    image = b.imshow(fz, extent=(-1, 1, -1, 1), origin="lower", cmap="viridis", vmin=0,
                     vmax=0.5, interpolation="bilinear")
    for ax in (a, b):
        ax.set_aspect("equal")
        ax.set_xlim(-1, 1)
        ax.set_ylim(-1, 1)
        ax.set_xticks([-1, 0, 1])
        ax.set_yticks([-1, 0, 1])
        ax.tick_params(labelsize=fs - 1, length=2, pad=1.5, width=0.6)
        ax.set_xlabel("x", fontsize=fs, labelpad=1)
        ax.set_ylabel("y", fontsize=fs, labelpad=0)
        for spine in ax.spines.values():
            spine.set_linewidth(0.6)
    cb = fig.colorbar(image, cax=fig.add_axes(((lefts[1] + side + 0.07) / w, bottom / h,
                                               bar / w, side / h)))
    cb.set_ticks([0, 0.25, 0.5])
    cb.ax.tick_params(labelsize=fs - 1, length=2, pad=1.5, width=0.6)
    cb.outline.set_linewidth(0.6)
    cb.set_label("f(x, y, 0)", fontsize=fs, labelpad=2)
    for ax, rgba in ((c, iso_rgba), (d, vr_rgba)):  # on black, as the emission glows
        ax.imshow(display_image(rgba, (0.0, 0.0, 0.0)), interpolation="none")
        ax.set_xticks([])
        ax.set_yticks([])
    tf_ax = fig.add_axes(((lefts[3] + side + 0.07) / w, bottom / h, bar / w, side / h))
    draw_colorbar(tf_ax, vr_tf, label="f(x, y, z)")
    tf_ax.tick_params(axis="y", labelsize=fs - 1, length=2, pad=1.5, width=0.6)
    tf_ax.tick_params(axis="x", labelsize=fs - 2, length=1.5, pad=1)
    tf_ax.yaxis.label.set_fontsize(fs)
    tf_ax.xaxis.label.set_fontsize(fs - 2)

    titles = ["contours of f(x, y, 0)", "density plot of f(x, y, 0)",
              f"isosurface f = {ISO:g}", "volume rendering of f"]
    for k, (ax, title) in enumerate(zip(axes, titles)):
        ax.set_title(title, fontsize=fs, pad=3)
        edge = lefts[k] - (left_2d if k < 2 else 0.0)
        fig.text(edge / w, 1 - 0.04 / h, "abcd"[k], fontsize=fs + 2, fontweight="bold",
                 ha="left", va="top")
    notes = {c: "the level of the thick\ncontours in a",
             d: f"transparent below\n{THRESHOLD * 255:.0f}/255 of max f"}
    for ax, note in notes.items():
        ax.text(0.5, -0.03, note, transform=ax.transAxes, ha="center", va="top",
                fontsize=fs - 1.5)
    return fig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/paper_figure1.png")
    ap.add_argument("--quick", action="store_true", help="small and fast (for tests)")
    # inside Blender (blender -b --python this.py -- --quick) the script's own arguments
    # follow '--'
    args = ap.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else None)
    n, size, samples, lit_samples = (32, 64, 4, 4) if args.quick else (96, 400, 32, None)
    volume = volplot.Volume.from_expression(FUNCTION, BOUNDS, (n, n, n))

    iso = isosurface(volume, size)
    # two scattering events and a coarser step suffice for an opaque skin (and halve the
    # time); lit renders are denoised, so the plot's own sample count (16) leaves no grain
    iso_rgba = iso.render("publication", samples=lit_samples, background="transparent",
                          volume_bounces=2, step_rate=2.0).rgba
    vr = volume_rendering(volume, size)
    vr_rgba = vr.render("publication", samples=samples, background="transparent").rgba
    # PNG at screen resolution (the gallery's); PDF and SVG keep the renders' full
    # resolution and vector text whatever the dpi
    save(figure(iso_rgba, vr_rgba, vr.tf, 101 if args.quick else 401), args.out, dpi=200)
    print(f"wrote {args.out}")
    print(vr.check())


if __name__ == "__main__":
    main()
