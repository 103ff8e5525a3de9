"""Copy the GUI tier's screenshots into docs/images/ for the README and docs/ui.md:

    tools/gui_session.sh trixie out/gui && .venv/bin/python tools/ui_screenshots.py out/gui

Each step's X-level capture is cropped to the 3D view (viewport and sidebar), or kept whole
for the check's image editor, and scaled to 1000 px wide.
"""

import json
import shutil
import sys
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
#: screenshot → (docs/images name, crop: "view3d" or "window")
SHOTS = {"01_imported": ("ui-1-imported", "view3d"), "02_magma": ("ui-2-colormap", "view3d"),
         "03_threshold": ("ui-3-threshold", "view3d"), "04_clipped": ("ui-4-clip-box", "view3d"),
         "06_check_result": ("ui-5-check", "window")}
WIDTH = 1000


def main(src: Path) -> None:
    facts = json.loads((src / "facts.json").read_text())
    out = ROOT / "docs" / "images"
    out.mkdir(parents=True, exist_ok=True)
    for shot, (name, crop) in SHOTS.items():
        info = facts["shots"][shot]
        image = Image.open(src / info["file"]).convert("RGB")
        if crop == "view3d":
            x, y, w, h = info["boxes"]["view3d_area"]
            image = image.crop((x, y, x + w, y + h))
        image = image.resize((WIDTH, round(image.height * WIDTH / image.width)),
                             Image.Resampling.LANCZOS)
        image.save(out / f"{name}.png", optimize=True)
        print(out / f"{name}.png")
    shutil.copy(src / "figure.png", out / "ui-6-figure.png")
    print(out / "ui-6-figure.png")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
