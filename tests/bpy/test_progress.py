"""Progress bars on a terminal, nothing in a pipe or with --quiet (issue: publication
figures, progress and quiet output)."""

import fcntl
import os
import pty
import struct
import subprocess
import sys
import termios

import numpy as np
import pytest


def run_on_a_terminal(*args, cwd):
    """Run the command line with standard error on a pseudo-terminal; what it drew there."""
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen([sys.executable, "-m", "volplot", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=follower, stdin=subprocess.DEVNULL)
    os.close(follower)
    drawn = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        drawn += chunk
    proc.wait(timeout=300)
    os.close(leader)
    return proc.returncode, drawn.decode(errors="replace")


@pytest.fixture
def blob(tmp_path):
    x, y, z = np.meshgrid(*[np.linspace(-1, 1, 16)] * 3, indexing="ij")
    np.save(tmp_path / "blob.npy", np.exp(-4 * (x**2 + y**2 + z**2)).astype(np.float32))
    return tmp_path / "blob.npy"


def test_a_terminal_gets_bars_of_samples_and_frames(blob, tmp_path):
    status, drawn = run_on_a_terminal("render", str(blob), "--size", "24x24", "--samples",
                                      "3", "-o", "r.png", cwd=tmp_path)
    assert status == 0, drawn[-2000:]
    assert "Cycles:" in drawn and "sample" in drawn
    status, drawn = run_on_a_terminal("animate", str(blob), "--turntable", "3", "--size",
                                      "24x24", "--samples", "3", "-o", "f.png", "--workers",
                                      "2", cwd=tmp_path)
    assert status == 0, drawn[-2000:]
    assert "frames:" in drawn and "done 3, failed 0, running 0" in drawn
    assert "Cycles:" not in drawn  # the workers draw no bars of their own


def test_quiet_and_pipes_get_no_bars(blob, tmp_path):
    status, drawn = run_on_a_terminal("--quiet", "render", str(blob), "--size", "24x24",
                                      "--samples", "3", "-o", "q.png", cwd=tmp_path)
    assert status == 0 and "Cycles:" not in drawn, drawn[-2000:]
    piped = subprocess.run([sys.executable, "-m", "volplot", "render", str(blob), "--size",
                            "24x24", "--samples", "3", "-o", "p.png"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=300)
    assert piped.returncode == 0 and "Cycles:" not in piped.stderr + piped.stdout
