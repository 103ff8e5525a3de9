"""Build the extension zip: fetch the pinned wheels the manifest lists, validate, build.

    .venv/bin/python tools/build.py            # → dist/volplot-<version>.zip
    .venv/bin/python tools/build.py --validate # only Blender's manifest validator
"""

from __future__ import annotations

import argparse
import glob
import importlib.util
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WHEEL = re.compile(r"^(?P<name>[A-Za-z0-9_.]+)-(?P<version>[^-]+)-")


def blender_ext() -> str:
    """Blender's own extension tool, shipped inside the bpy wheel."""
    spec = importlib.util.find_spec("bpy")
    if spec is None:
        sys.exit("tools/build.py: bpy is not installed; run ./run.sh test once to set up .venv")
    root = spec.submodule_search_locations[0]
    found = glob.glob(os.path.join(root, "*", "scripts", "addons_core", "bl_pkg", "cli",
                                   "blender_ext.py"))
    if not found:
        sys.exit(f"tools/build.py: blender_ext.py not found under {root}")
    return found[0]


def fetch_wheels() -> None:
    """Download each wheel the manifest names (exact version) into wheels/ if missing."""
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    for rel in manifest.get("wheels", []):
        path = ROOT / rel
        if path.exists():
            continue
        m = WHEEL.match(path.name)
        if m is None:
            sys.exit(f"tools/build.py: cannot read name and version from wheel {path.name}")
        subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps",
                        "--only-binary=:all:", f"{m['name']}=={m['version']}", "-d",
                        str(path.parent)], check=True)
        if not path.exists():
            sys.exit(f"tools/build.py: pip did not produce {path}")


def run(*args: str) -> None:
    subprocess.run([sys.executable, blender_ext(), *args], check=True, cwd=ROOT)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--validate", action="store_true", help="only validate the manifest")
    parser.add_argument("--output-dir", default=str(ROOT / "dist"))
    args = parser.parse_args(argv)
    fetch_wheels()
    run("validate", str(ROOT))
    if not args.validate:
        Path(args.output_dir).mkdir(parents=True, exist_ok=True)
        run("build", "--source-dir", str(ROOT), "--output-dir", args.output_dir)


if __name__ == "__main__":
    main()
