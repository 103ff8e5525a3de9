"""`volplot animate`: turntables and time series as numbered frames with sidecars, resumed
without re-rendering, and GIF/MP4 movies (issue: publication figures, animations)."""


import numpy as np
from cli_runner import run
from PIL import Image

from volplot.provenance import read_sidecar

SMALL = ("--size", "40x40", "--samples", "1", "--opacity-from", "20%")


def test_a_turntable_resumes_without_rendering_again(blob, tmp_path):
    out = tmp_path / "spin" / "spin.png"
    proc = run("animate", str(blob), "--turntable", "4", *SMALL, "-o", str(out),
               "--gif", str(tmp_path / "spin.gif"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "4 frames: 4 rendered, 0 already there, 0 failed" in proc.stdout
    frames = [tmp_path / "spin" / f"spin_{k:04d}.png" for k in range(4)]
    cams = [read_sidecar(f).to_camera() for f in frames]
    centre = np.asarray(cams[0].target)
    distances = [np.linalg.norm(np.subtract(c.position, centre)) for c in cams]
    np.testing.assert_allclose(distances, distances[0], rtol=1e-9)  # one orbit
    assert len({tuple(np.round(c.position, 6)) for c in cams}) == 4
    images = [np.asarray(Image.open(f).convert("RGB"), int) for f in frames]
    assert np.abs(images[0] - images[1]).max() > 20  # the view turned
    with Image.open(tmp_path / "spin.gif") as gif:
        assert gif.n_frames == 4 and gif.size == (40, 40)
    again = run("animate", str(blob), "--turntable", "4", *SMALL, "-o", str(out))
    assert "4 frames: 0 rendered, 4 already there" in again.stdout, again.stderr[-2000:]
    frames[2].unlink()
    resumed = run("animate", str(blob), "--turntable", "4", *SMALL, "-o", str(out))
    assert "4 frames: 1 rendered, 3 already there" in resumed.stdout
    changed = run("animate", str(blob), "--turntable", "4", *SMALL, "--cmap", "magma",
                  "-o", str(out))
    assert "4 frames: 4 rendered, 0 already there" in changed.stdout  # another job


def test_a_time_series_keeps_one_colour_range_and_makes_an_mp4(tmp_path):
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 20)] * 3, indexing="ij")
    series = np.stack([np.exp(-6 * ((x - 0.3 * t) ** 2 + y**2 + z**2)) * (1 + t)
                       for t in (0.0, 0.5, 1.0)]).astype(np.float32)
    np.save(tmp_path / "t4.npy", series)
    out = tmp_path / "frames" / "t.png"
    proc = run("animate", str(tmp_path / "t4.npy"), "--series", *SMALL, "-o", str(out),
               "--mp4", str(tmp_path / "t.mp4"))
    assert proc.returncode == 0, proc.stderr[-2000:]
    recipes = [read_sidecar(tmp_path / "frames" / f"t_{k:04d}.png") for k in range(3)]
    assert [r.input["frame"] for r in recipes] == [0, 1, 2]
    ranges = {(r.transfer().vmin, r.transfer().vmax) for r in recipes}
    assert len(ranges) == 1
    vmin, vmax = ranges.pop()
    assert vmax > np.percentile(series[0], 99) * 1.5  # the range of the whole series
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(tmp_path / "t.mp4"))
    meta = next(reader)
    assert meta["size"] == (40, 40) and sum(1 for _ in reader) == 3


def test_animate_refuses_what_it_cannot_do(blob, tmp_path):
    one = run("animate", str(blob), "--series", "-o", str(tmp_path / "f.png"))
    assert one.returncode == 2 and "not a time series" in one.stderr
    pdf = run("animate", str(blob), "--turntable", "2", "-o", str(tmp_path / "f.pdf"))
    assert pdf.returncode == 2 and ".png or .tif" in pdf.stderr
    movie = run("animate", str(blob), "--turntable", "2", *SMALL, "-o",
                str(tmp_path / "f.png"), "--gif", str(tmp_path / "f.avi"))
    assert movie.returncode == 2 and ".gif or .mp4" in movie.stderr


def test_a_camera_path_goes_through_its_views(blob, tmp_path):
    out = tmp_path / "path" / "p.png"
    proc = run("animate", str(blob), "--path", "+x,iso,+z", "--frames", "5", *SMALL,
               "--projection", "ORTHO", "-o", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    cams = [read_sidecar(tmp_path / "path" / f"p_{k:04d}.png").to_camera() for k in range(5)]
    ends = [np.subtract(c.position, c.target) for c in (cams[0], cams[-1])]
    first, last = (e / np.linalg.norm(e) for e in ends)
    np.testing.assert_allclose(first, [1, 0, 0], atol=1e-9)  # starts looking from +x
    np.testing.assert_allclose(last, [0, 0, 1], atol=1e-9)   # ends looking from +z
    steps = [np.degrees(np.arccos(np.clip(np.dot(*(
        np.subtract(c.position, c.target) / np.linalg.norm(np.subtract(c.position, c.target))
        for c in pair)), -1, 1))) for pair in zip(cams, cams[1:])]
    np.testing.assert_allclose(steps, steps[0], rtol=1e-6)  # evenly spread along the path
