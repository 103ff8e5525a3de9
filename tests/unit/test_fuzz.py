"""The fuzzers (tests/fuzz, run by tools/fuzz.py) find nothing: in CI 10 000 executions per
target with a fixed seed (the same inputs on every machine, so what CI finds is found here
too), elsewhere 3 s per target or ``VOLPLOT_FUZZ_SECONDS``."""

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
    seconds = os.environ.get("VOLPLOT_FUZZ_SECONDS")
    budget = (["--runs", "10000", "--seed", "1"] if os.environ.get("CI") == "true" and not seconds
              else ["--seconds", seconds or "3"])
    run = subprocess.run([sys.executable, str(RUNNER), *budget, "--jobs", "2"],
                         capture_output=True, text=True)
    assert run.returncode == 0, f"tools/fuzz.py found something:\n{run.stdout}{run.stderr}"
