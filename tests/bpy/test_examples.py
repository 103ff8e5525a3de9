"""The scripts in examples/ run (small, with --quick) and write what they say."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path):
    out = tmp_path / f"{script.stem}.png"
    proc = subprocess.run([sys.executable, str(script), "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert out.stat().st_size > 0 and "rmse" in proc.stdout
    rmse = float(next(ln for ln in proc.stdout.splitlines()
                      if ln.split()[:1] == ["rmse"]).split()[-1])
    # the example's own check against the reference caster; the CT phantom is hard-edged and,
    # framed to fill its 64-px quick view, measures 3.0e-3 (1.4e-3 at its full 512 px)
    assert rmse < (4e-3 if script.stem == "ct_phantom" else 2e-3)
