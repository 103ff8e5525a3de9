"""Bounded fuzzing of volplot's file readers and expression parser (targets in tests/fuzz).

Each target runs in its own process (tests/fuzz/driver.py) for ``--seconds``, on a fresh
corpus of generated seeds in a temporary folder; a target that libFuzzer stopped early (a
crash, a hang, memory) is restarted on the same corpus for the time left. Findings
(reproducer inputs, each with a ``.txt`` saying what happened) and libFuzzer's logs go to
out/fuzz/run-<time>-<pid>/TARGET/ (one folder per run: runs may overlap). Exit status 1 when
anything was found (native faults of the libraries in UPSTREAM are reported, not counted),
2 when a target did not run.

    .venv/bin/python tools/fuzz.py --seconds 60 --jobs 2 [--targets raw tiff]
    .venv/bin/python tools/fuzz.py --runs 10000 --seed 1   # as CI: the same inputs anywhere
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DRIVER = ROOT / "tests" / "fuzz" / "driver.py"
OUT = ROOT / "out" / "fuzz"
sys.path.insert(0, str(DRIVER.parent))
from seeds import TARGETS  # noqa: E402

ARTIFACTS = ("exception-", "crash-", "timeout-", "oom-", "leak-")
#: Native faults inside a library, which no Python-level bound can stop: volplot reads these
#: formats in a child process (readers.isolated; the fuzzers run the readers in-process, to
#: see their code), so a crash, hang or memory stop here is reported as known, not failed
#: on. Python exceptions (``exception-``) in them still fail, as everywhere.
UPSTREAM = {
    "vdb": "OpenVDB trusts the counts in a grid's tree (a hang, or the allocation it claims)",
    "hdf5": "libhdf5 loops on a damaged global heap behind a string attribute",
    "vtk": "VTK's XML readers crash on a piece extent outside the whole extent",
}
NATIVE = ("crash-", "timeout-", "oom-")
#: The start of libFuzzer's line saying what stopped it.
CAUSES = ("ERROR: libFuzzer", "ALARM: working on the last Unit", "deadly signal")
MAX_STARTS = 4


def fuzz(target: str, run: Path, seconds: int, timeout: int, rss_mb: int,
         seed: int = 0, runs: int = 0) -> dict:
    """Fuzz one target for ``seconds``, or for ``runs`` executions where given (with a fixed
    ``seed``, the same inputs on every machine); its executions, rate, coverage, corpus
    size and findings."""
    out = run / target
    out.mkdir(parents=True)
    env = {**os.environ, "VOLPLOT_FUZZ_OUT": str(out), "VOLPLOT_MAX_VOXELS": "4e6",
           "VOLPLOT_READER_CHILD": "1",  # the readers' own code, in-process, instrumented
           **({"PYTHONHASHSEED": "0"} if seed else {})}
    stats = {"target": target, "runs": 0, "seconds": 0, "cov": "", "corpus": "", "errors": []}
    deadline = time.monotonic() + seconds
    with tempfile.TemporaryDirectory(prefix=f"volplot-corpus-{target}-") as corpus:
        for start in range(MAX_STARTS):
            left = int(round(deadline - time.monotonic()))
            if start and (runs - stats["runs"] < 1 if runs else left < 1):
                break
            log = out / f"log-{start}.txt"
            budget = (f"-runs={runs - stats['runs']}" if runs else
                      f"-max_total_time={max(left, 1)}")
            flags = [budget, f"-timeout={timeout}",
                     f"-rss_limit_mb={rss_mb}", f"-artifact_prefix={out}/",
                     *([f"-seed={seed + start}"] if seed else [])]
            before, started = set(out.iterdir()), time.monotonic()
            with open(log, "w") as f:
                try:
                    rc = subprocess.run([sys.executable, str(DRIVER), target, *flags, corpus],
                                        stdout=subprocess.DEVNULL, stderr=f, env=env, cwd=ROOT,
                                        timeout=(None if runs else left + timeout + 300)
                                        ).returncode
                except subprocess.TimeoutExpired:
                    rc = "killed (no answer from libFuzzer)"
            text = log.read_text(errors="replace")
            _count(text, stats, time.monotonic() - started)
            _describe_new(out, before, text)
            if rc == 0:
                break
            if not re.search(r"^#\d+", text, re.M):
                stats["errors"].append(f"exit {rc} before fuzzing; see {log}")
                break
    stats["findings"] = _findings(out)
    return stats


def _count(text: str, stats: dict, wall: float) -> None:
    """Add one process's executions and seconds: libFuzzer's ``Done N runs in S second(s)``,
    else (stopped early) its last ``#N`` line and the process's wall time."""
    done = re.search(r"^Done (\d+) runs in (\d+) second", text, re.M)
    lines = re.findall(r"^#(\d+)\s+\S+\s+cov: (\d+) ft: \d+ corp: (\d+)/", text, re.M)
    if done:
        stats["runs"] += int(done[1])
        stats["seconds"] += int(done[2])
    elif lines:
        stats["runs"] += int(lines[-1][0])
        stats["seconds"] += wall
    if lines:
        stats["cov"], stats["corpus"] = lines[-1][1], lines[-1][2]


def _describe_new(out: Path, before: set, text: str) -> None:
    """A ``.txt`` beside each new libFuzzer artifact: its cause line and the log's end."""
    for path in set(out.iterdir()) - before:
        if path.name.startswith(ARTIFACTS[1:]) and path.suffix != ".txt":
            cause = next((ln.strip() for ln in text.splitlines()
                          if any(c in ln for c in CAUSES)), "stopped by libFuzzer")
            tail = "\n".join(text.splitlines()[-60:])
            path.with_name(f"{path.name}.txt").write_text(f"{cause}\n\n{tail}\n")


def _findings(out: Path) -> list[tuple[Path, str]]:
    found = []
    for path in sorted(out.iterdir()):
        if path.name.startswith(ARTIFACTS) and path.suffix != ".txt":
            note = path.with_name(f"{path.name}.txt")
            first = note.read_text(errors="replace").splitlines()[0] if note.exists() else ""
            found.append((path, first))
    return found


def report(results: list[dict]) -> int:
    """Print the table and the findings; the exit status."""
    print(f"{'target':<11} {'execs':>9} {'exec/s':>7} {'cov':>6} {'corpus':>6}  findings")
    for r in results:
        rate = r["runs"] / r["seconds"] if r["seconds"] else 0
        print(f"{r['target']:<11} {r['runs']:>9} {rate:>7.0f} {r['cov']:>6} {r['corpus']:>6}  "
              f"{len(r['findings'])}")
    failing = False
    for r in results:
        for path, what in r["findings"]:
            known = r["target"] in UPSTREAM and path.name.startswith(NATIVE)
            failing |= not known
            label = f"KNOWN UPSTREAM ({UPSTREAM[r['target']]})" if known else "FINDING"
            print(f"{label} {r['target']}: {what}\n  reproduce: {sys.executable} "
                  f"{DRIVER.relative_to(ROOT)} {r['target']} {path.relative_to(ROOT)}")
        for error in r["errors"] + ([] if r["runs"] else ["no executions"]):
            print(f"ERROR {r['target']}: {error}")
    if any(r["errors"] or not r["runs"] for r in results):
        return 2
    return 1 if failing else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=int, default=60, help="fuzzing time per target")
    parser.add_argument("--runs", type=int, default=0, help="executions per target instead "
                        "of --seconds (with --seed: the same inputs on every machine, as CI)")
    parser.add_argument("--targets", nargs="+", choices=list(TARGETS), default=list(TARGETS),
                        metavar="TARGET", help=f"subset of: {', '.join(TARGETS)}")
    parser.add_argument("--jobs", type=int, default=2, help="targets fuzzed at once")
    parser.add_argument("--timeout", type=int, default=10, help="seconds one input may take")
    parser.add_argument("--rss-mb", type=int, default=3072, help="memory limit per process")
    parser.add_argument("--seed", type=int, default=0, help="libFuzzer's seed (0: random); "
                        "a fixed one repeats the same mutations, as CI does")
    args = parser.parse_args(argv)
    run = OUT / f"run-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        results = list(pool.map(lambda t: fuzz(t, run, args.seconds, args.timeout, args.rss_mb,
                                                args.seed, args.runs), args.targets))
    print(f"logs and findings: {run.relative_to(ROOT)}")
    return report(results)


if __name__ == "__main__":
    sys.exit(main())
