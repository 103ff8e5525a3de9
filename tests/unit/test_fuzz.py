"""The fuzzers (tests/fuzz, run by tools/fuzz.py) find nothing: 60 s per target in CI, 3 s
elsewhere, or ``VOLPLOT_FUZZ_SECONDS``."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

RUNNER = Path(__file__).resolve().parents[2] / "tools" / "fuzz.py"


def test_fuzz_targets_find_nothing():
    try:
        importlib.import_module("atheris")
    except ImportError as exc:
        pytest.fail(f"atheris cannot be imported ({exc}): pip install atheris==3.0.0 "
                    "(requirements.txt)")
    seconds = os.environ.get("VOLPLOT_FUZZ_SECONDS") or (
        "60" if os.environ.get("CI") == "true" else "3")
    seed = ["--seed", "1"] if os.environ.get("CI") == "true" else []  # CI: the same mutations
    run = subprocess.run([sys.executable, str(RUNNER), "--seconds", seconds, "--jobs", "2",
                          *seed], capture_output=True, text=True)
    assert run.returncode == 0, f"tools/fuzz.py found something:\n{run.stdout}{run.stderr}"
