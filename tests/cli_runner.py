"""The command line as a user runs it, in a child process (shared by the test tiers)."""

import subprocess
import sys


def run(*args, cwd=None, timeout=300):
    """``python -m volplot ARGS``: the finished process, its output as text."""
    return subprocess.run([sys.executable, "-m", "volplot", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)
