"""Build the extension zips: fetch the pinned wheels the manifest lists, validate, build.

    .venv/bin/python tools/build.py            # → dist/volplot-<version>-<platform>.zip
    .venv/bin/python tools/build.py --validate # only Blender's manifest validator

One zip per platform of the manifest's ``platforms`` (``linux_x64``, ``windows_x64``,
``macos_arm64``, ``macos_x64``), each holding the pure-Python wheels and that platform's
binary ones only (Blender's ``build --split-platforms``).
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
OLDEST_PYTHON_MINOR = "11"  # Blender 4.2 (blender_version_min): a py3 wheel must install there
WHEEL = re.compile(r"^(?P<name>[A-Za-z0-9_.]+)-(?P<version>[^-]+)(-[0-9][^-]*)?"
                   r"-(?P<python>[^-]+)-(?P<abi>[^-]+)-(?P<platform>[^-]+)\.whl$")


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


def pip_target(filename: str) -> list[str]:
    """``pip download`` arguments that select exactly this wheel file, whatever machine runs
    the build: name==version and the wheel's own tags (python, ABI, platforms)."""
    m = WHEEL.match(filename)
    if m is None:
        sys.exit(f"tools/build.py: cannot read name, version and tags from wheel {filename}")
    pythons = m["python"].split(".")  # e.g. cp311, py3, py2.py3
    versions = [t[2:] for t in pythons if t[:2] in ("cp", "py") and t[2:3] == "3"]
    if not versions:
        sys.exit(f"tools/build.py: no Python 3 tag in wheel {filename}")
    version = max(versions, key=len)  # "311" → 3.11; "3" → Blender 4.2's Python, 3.11
    args = ["--python-version", "3." + (version[1:] or OLDEST_PYTHON_MINOR),
            "--implementation", "cp" if all(t.startswith("cp") for t in pythons) else "py"]
    for abi in m["abi"].split("."):
        args += ["--abi", abi]
    for platform in m["platform"].split("."):  # manylinux2014_x86_64.manylinux_2_17_x86_64
        args += ["--platform", platform]
    return [*args, f"{m['name']}=={m['version']}"]


def fetch_wheels() -> None:
    """Download each wheel the manifest names (exact version, its own platform and Python
    tags) into wheels/ if missing."""
    manifest = tomllib.loads((ROOT / "blender_manifest.toml").read_text())
    for rel in manifest.get("wheels", []):
        path = ROOT / rel
        if path.exists():
            continue
        subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps",
                        "--only-binary=:all:", *pip_target(path.name), "-d", str(path.parent)],
                       check=True)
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
        run("build", "--split-platforms", "--source-dir", str(ROOT), "--output-dir",
            args.output_dir)
        version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
        for zip_path in sorted(Path(args.output_dir).glob(f"volplot-{version}-*.zip")):
            print(f"{zip_path}: {zip_path.stat().st_size / 2**20:.1f} MiB")
        own = Path(args.output_dir) / f"volplot-{version}-{this_platform()}.zip"
        if own.exists():  # the newest file: `ls -t dist/*.zip | head -1` is this machine's
            os.utime(own)


def this_platform() -> str:
    """This machine's platform in Blender's zip names (linux_x64, macos_arm64, …)."""
    import platform

    system = {"Linux": "linux", "Darwin": "macos", "Windows": "windows"}.get(
        platform.system(), platform.system().lower())
    machine = {"x86_64": "x64", "AMD64": "x64", "arm64": "arm64", "aarch64": "arm64"}.get(
        platform.machine(), platform.machine())
    return f"{system}_{machine}"


if __name__ == "__main__":
    main()
