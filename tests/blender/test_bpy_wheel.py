"""The fidelity tests on the bpy 4.2 LTS wheel (tools/bpy_wheel.sh: its own venv; grids
written by the 5.0 wheel, since the 4.2 wheel has no OpenVDB Python module)."""

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_fidelity_tests_pass_on_the_bpy_4_2_wheel():
    proc = subprocess.run([str(ROOT / "tools" / "bpy_wheel.sh"), "4.2.23"], cwd=ROOT,
                          capture_output=True, text=True, timeout=3600)
    tail = proc.stdout[-3000:] + proc.stderr[-2000:]
    assert proc.returncode == 0, tail
    summary = proc.stdout.strip().splitlines()[-1]
    assert "Blender 4.2.23 LTS" in proc.stdout and " passed" in summary, tail
    assert "failed" not in summary and "error" not in summary and "skipped" not in summary, tail
