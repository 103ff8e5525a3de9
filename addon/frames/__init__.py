"""Many frames (time series, parameter sweeps, turntables) rendered in parallel through
Dask: jobs (volplot.frames.jobs), the worker's side (volplot.frames.worker) and the run
(volplot.frames.runner).

>>> from volplot.frames import FrameJob, render_frames, read_jobs  # doctest: +SKIP
"""

from .jobs import (
                   FrameJob,
                   JobsError,
                   frame_paths,
                   jobs_from_recipes,
                   read_jobs,
                   sweep,
                   time_series,
                   write_jobs,
)
from .runner import FramesReport, render_frames

__all__ = ["FrameJob", "FramesReport", "JobsError", "frame_paths", "jobs_from_recipes",
           "read_jobs", "render_frames", "sweep", "time_series", "write_jobs"]
