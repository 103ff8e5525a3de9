"""Run another test tier as a subprocess (a real Blender, another bpy wheel) and require
that pytest's closing line there reports passes only."""

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def assert_tier_passes(command, banner: str, timeout: int, forbid=("failed", "error")) -> None:
    """``command`` exits 0, prints ``banner`` and ends with a pytest summary of passes in
    which none of ``forbid`` appears."""
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    tail = proc.stdout[-3000:] + proc.stderr[-2000:]
    assert proc.returncode == 0, tail
    summary = proc.stdout.strip().splitlines()[-1]  # pytest's closing line, in stdout
    assert banner in proc.stdout and " passed" in summary, tail
    assert not any(word in summary for word in forbid), tail
