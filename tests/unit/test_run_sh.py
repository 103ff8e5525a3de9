"""run.sh refuses a missing or wrong Python with a message that says what to do."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(args, **env):
    return subprocess.run(["bash", str(ROOT / "run.sh"), *args], capture_output=True,
                          text=True, timeout=60,
                          env={"PATH": "/usr/bin:/bin", "HOME": str(Path.home()), **env})


@pytest.mark.parametrize("command", ["demo", "test"])
def test_missing_python_is_named(command):
    proc = run([command], PYTHON="/nonexistent/python3.11")
    assert proc.returncode == 2
    assert "needs Python 3.11" in proc.stderr and "PYTHON=" in proc.stderr


def test_wrong_python_version_is_named(tmp_path):
    fake = tmp_path / "python3.11"
    fake.write_text("#!/bin/sh\n"
                    "case \"$*\" in *platform*) echo 3.13.0;; *) exit 1;; esac\n")
    fake.chmod(0o755)
    proc = run(["test"], PYTHON=str(fake))
    assert proc.returncode == 2 and "3.13.0" in proc.stderr and "needs 3.11" in proc.stderr


def test_unknown_command_prints_usage():
    proc = run(["frobnicate"])
    assert proc.returncode == 2 and "usage" in proc.stderr
