"""Remake the gallery: run every example at full size into docs/gallery/ and write
docs/gallery.md, one section per example with its description, the command that made it,
its image and its check against the reference caster; plus the demo render the README
shows (docs/gallery/demo.png).

    .venv/bin/python tools/gallery.py

Bare renders are written as 16-bit PNGs; the gallery keeps 8-bit copies (the files are
tracked, so they stay small). What an example writes besides its image (a figure's sidecar,
an input file) is removed from docs/gallery/. Exit status 1 if an example fails.
"""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
GALLERY = ROOT / "docs" / "gallery"
PAGE = ROOT / "docs" / "gallery.md"
#: Largest image the gallery should hold (bytes): the images are tracked.
BUDGET = 400_000
#: The check table's rows as Plot.check() prints them (volplot.metrics).
CHECK_ROWS = ("rmse", "mean|d|", "max|d|", "psnr")


def description(source: Path) -> str:
    """The first paragraph of a script's docstring, on one line."""
    doc = ast.get_docstring(ast.parse(source.read_text(encoding="utf-8"))) or ""
    return " ".join(doc.split("\n\n")[0].split())


def demo_description() -> str:
    """The docstring of ``volplot demo`` (addon/cli.py), on one line."""
    tree = ast.parse((ROOT / "addon" / "cli.py").read_text(encoding="utf-8"))
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "demo")
    return " ".join((ast.get_docstring(fn) or "").split())


def check_table(stdout: str) -> str | None:
    """The comparison table an example printed (header and rows), or None."""
    lines = stdout.splitlines()
    for i, line in enumerate(lines):
        if line.split()[:1] == ["rmse"]:
            rows = [ln for ln in lines[i:i + len(CHECK_ROWS)]
                    if ln.split()[:1] and ln.split()[0] in CHECK_ROWS]
            return "\n".join(lines[max(i - 1, 0):i] + rows)
    return None


def rmse(table: str | None) -> float | None:
    """The overall RMSE (last column of the rmse row) of a check table."""
    for line in (table or "").splitlines():
        if line.split()[:1] == ["rmse"]:
            return float(line.split()[-1])
    return None


def eight_bit(path: Path) -> None:
    """Replace a 16-bit PNG by an 8-bit copy (RGB when it is opaque), keeping its DPI."""
    from PIL import Image

    with path.open("rb") as f:
        header = f.read(26)
    if header[:8] != b"\x89PNG\r\n\x1a\n" or header[24] != 16:
        return
    with Image.open(path) as im:  # Pillow reads 16-bit RGBA as 8 bits per channel
        im.load()
        dpi = im.info.get("dpi")
        opaque = im.mode == "RGBA" and im.getextrema()[3][0] == 255
        copy = im.convert("RGB" if opaque else im.mode)
    tmp = path.with_name(f".{path.name}.tmp")
    copy.save(tmp, "PNG", optimize=True, **({"dpi": dpi} if dpi else {}))
    tmp.replace(path)


def run(name: str, command: list[str], image: Path) -> dict:
    """Run one gallery entry from the repository root; tidy docs/gallery/ after it."""
    before = set(GALLERY.iterdir())
    print(f"--- {name}: {' '.join(command)}", flush=True)
    start = time.perf_counter()
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    extra = sorted(p for p in set(GALLERY.iterdir()) - before if p != image)
    for path in extra:
        path.unlink()
    if proc.returncode != 0 or not image.is_file():
        print(proc.stdout[-3000:], proc.stderr[-3000:], sep="\n", file=sys.stderr)
        print(f"    FAILED (exit {proc.returncode}) after {seconds:.0f} s", flush=True)
        return {"name": name, "ok": False, "seconds": seconds}
    eight_bit(image)
    table = check_table(proc.stdout)
    size = image.stat().st_size
    note = f", rmse {rmse(table):.3g}" if table else ""
    warn = f"  (over the {BUDGET // 1000} KB budget)" if size > BUDGET else ""
    print(f"    {seconds:.0f} s, {image.relative_to(ROOT)} {size // 1000} KB{note}{warn}"
          + (f"; removed {', '.join(p.name for p in extra)}" if extra else ""), flush=True)
    return {"name": name, "ok": True, "seconds": seconds, "table": table, "bytes": size}


def shown(command: list[str]) -> str:
    """A command as a reader types it from the repository root."""
    words = [".venv/bin/python" if w == sys.executable else w for w in command]
    return " ".join(f'"{w}"' if " " in w else w for w in words)


def _wrap(text: str) -> list[str]:
    return textwrap.wrap(text, 92, break_on_hyphens=False, break_long_words=False)


def page(entries: list[dict]) -> str:
    """docs/gallery.md from the entries that ran."""
    intro = (
        "Every script in `examples/`, run at full size, with the check it prints: the same "
        "scene rendered by Cycles (`check` preset) and by volplot's numpy reference caster, "
        "compared pixel by pixel (RMSE over linear RGB, docs/rendering.md). The first image "
        "is `volplot demo`, the one the README shows. Remake all of them, and this page, "
        "with one command (the last run, on two cores: "
        + ", ".join(f"{e['name']} {e['seconds']:.0f} s" for e in entries)
        + f"; {sum(e['seconds'] for e in entries) / 60:.0f} min in all):")
    after = (
        "Each example also takes `--quick` (small and fast; `tests/bpy/test_examples.py` runs "
        "them so and holds each check to its bound) and runs inside Blender, with the "
        "extension installed, as `blender -b --python examples/NAME.py -- --out NAME.png`. "
        "Bare renders are 16-bit "
        "PNGs; the gallery keeps 8-bit copies, and drops what an example writes besides its "
        "image (a figure's provenance sidecar, the MRI example's NIfTI file). Figures are "
        "written by matplotlib: an `--out` ending in .pdf or .svg keeps their text vector.")
    out = ["# Gallery", "", *_wrap(intro), "", "```sh", ".venv/bin/python tools/gallery.py",
           "```", "", *_wrap(after), ""]
    for e in entries:
        out += [f"## {e['name']}", "", *_wrap(e["description"]), "", "```sh",
                e["command"], "```", "", f"![{e['name']}](gallery/{e['image']})", ""]
        if e.get("table"):
            out += [f"Check against the reference caster (RMSE {rmse(e['table']):.2g}):", "",
                    "```text", e["table"], "```", ""]
        if not e["ok"]:
            out += ["*This example failed on the last run; the image may be stale.*", ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    GALLERY.mkdir(parents=True, exist_ok=True)
    jobs = [("demo", [sys.executable, "-m", "volplot", "demo", "--out",
                      "docs/gallery/demo.png"], demo_description())]
    for script in sorted(EXAMPLES.glob("*.py")):
        out = f"docs/gallery/{script.stem}.png"
        jobs.append((script.stem, [sys.executable, f"examples/{script.name}", "--out", out],
                     description(script)))
    results, failed = [], []
    for name, command, text in jobs:
        image = GALLERY / f"{name}.png"
        result = run(name, command, image)
        failed += [] if result["ok"] else [name]
        results.append({**result, "description": text, "command": shown(command),
                        "image": image.name})
    PAGE.write_text(page(results), encoding="utf-8")
    print(f"wrote {PAGE.relative_to(ROOT)}; "
          + ", ".join(f"{r['name']} {r['seconds']:.0f} s" for r in results))
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
