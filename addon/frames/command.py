"""``volplot render-frames``: frame jobs from a JSON job file or a parameter sweep, rendered
through Dask (volplot.frames.runner); and the options every frames command shares
(``volplot animate`` too)."""

from __future__ import annotations

import argparse
import sys

from ..errors import VolplotError


def add_frames_options(p) -> None:
    """--workers, --scheduler, --retries and --write-jobs."""
    g = p.add_argument_group("frames (Dask)")
    g.add_argument("--workers", type=int, help="worker processes on this machine (default: "
                   "one per core; 0: render here, one frame after the other)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="render on this Dask cluster "
                   "instead (tcp://host:8786)")
    g.add_argument("--retries", type=int, default=2, help="tries after the first for a frame "
                   "that fails or whose worker dies (default 2)")
    g.add_argument("--write-jobs", metavar="JOBS.json", help="write the frames' jobs to this "
                   "file instead of rendering (for `volplot render-frames JOBS.json`)")


def add_parser(sub, job_arguments) -> None:
    """The render-frames sub-command (``job_arguments`` adds `volplot render`'s options)."""
    f = sub.add_parser("render-frames", help="render many frames in parallel with Dask: a "
                       "JSON job file, or a parameter sweep of one input",
                       description="Render the frames of JOBS.json (volplot.frames.jobs), or "
                       "of a sweep: INPUT -o OUT.png --sweep NAME=V1,V2,... (any volplot "
                       "render option; several --sweep make every combination; an option "
                       "of two values takes them space-separated: --sweep 'clim=0 1,0 2'). "
                       "Frames already written with a matching sidecar are not rendered "
                       "again; exit status 1 when a frame failed.")
    f.add_argument("input", help="a job file (JOBS.json), or the input of a sweep")
    f.add_argument("-o", "--out", help="frame name of a sweep, e.g. sweep/s.png")
    f.add_argument("--sweep", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="values of one render option, one frame each")
    add_frames_options(f)
    job_arguments(f)
    f.set_defaults(run=render_frames_command)


def render_frames_command(args) -> int:
    from .jobs import read_jobs, sweep

    if args.sweep:
        if not args.out:
            raise VolplotError("a sweep needs the frame name: -o OUT.png")
        vary = dict(_sweep_values(text) for text in args.sweep)
        jobs = sweep(render_options(args), vary, args.out)
    elif args.input.lower().endswith(".json"):
        jobs = read_jobs(args.input)
    else:
        raise VolplotError(f"{args.input}: give a job file (.json), or an input with "
                           "--sweep NAME=V1,V2,...")
    return run_jobs(jobs, args, "volplot render-frames")


def run_jobs(jobs, args, name: str) -> int:
    """Write the jobs (--write-jobs) or render them and print the summary; the exit
    status."""
    from .jobs import write_jobs
    from .runner import render_frames

    if args.write_jobs:
        print(f"{name}: wrote {write_jobs(jobs, args.write_jobs)} ({len(jobs)} jobs)")
        return 0
    report = render_frames(jobs, workers=args.workers, scheduler=args.scheduler,
                           retries=args.retries)
    for k, messages in sorted(report.warnings.items()):
        for message in messages:
            print(f"{name}: warning: frame {k}: {message}", file=sys.stderr)
    print(f"{name}: {report}")
    return 1 if report.failed else 0


#: `volplot render` arguments that no frame job takes: its output, the remake, the check.
_NOT_JOB = ("out", "from_", "check", "help")
#: ... and those a sweep cannot vary either.
_NOT_SWEPT = (*_NOT_JOB, "input", "tolerance", "allow_changed_input")


def _render_actions() -> dict[str, argparse.Action]:
    """`volplot render`'s arguments by name."""
    from ..cli import parser

    sub = next(a for a in parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a for a in sub.choices["render"]._actions}


def render_options(args) -> dict:
    """The `volplot render` options of ``args`` as a job's options dict."""
    known = _render_actions()
    return {k: v for k, v in vars(args).items() if k in known and k not in _NOT_JOB}


def _sweep_values(text: str):
    """``NAME=V1,V2`` → (name, [typed values]), typed as `volplot render` parses them."""
    name, sep, values = text.partition("=")
    name = name.strip().lstrip("-").replace("-", "_")
    action = _render_action(name)
    if not sep or not values or action is None:
        raise VolplotError(f"--sweep {text!r}: give NAME=V1,V2,... with NAME a volplot render "
                           "option (cmap, opacity_from, view, clim, …)")
    if isinstance(action, argparse._StoreTrueAction):
        flags = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}
        if any(v.strip().lower() not in flags for v in values.split(",")):
            raise VolplotError(f"--sweep {text!r}: {name} takes true or false")
        return name, [flags[v.strip().lower()] for v in values.split(",")]
    typed = []
    for value in values.split(","):
        parts = value.split() if action.nargs else [value.strip()]
        try:
            converted = [action.type(p) if action.type else p for p in parts]
        except (TypeError, ValueError):
            raise VolplotError(f"--sweep {text!r}: {value!r} is not a valid {name}") from None
        if action.nargs and len(converted) != action.nargs:
            raise VolplotError(f"--sweep {text!r}: each {name} needs {action.nargs} values "
                               f"separated by spaces, got {value!r}")
        typed.append(converted if action.nargs else converted[0])
    return name, typed


def _render_action(dest: str) -> argparse.Action | None:
    return None if dest in _NOT_SWEPT else _render_actions().get(dest)
