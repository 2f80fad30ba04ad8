"""Figures rendered once to PNG, in parallel when there are many, with a progress line.

A figure of the report is described by a ``FigureJob``: the name of a builder function
in ``lt.report.figures`` (or another ``lt.report`` module), its arguments, a caption
and a name. ``start_rendering`` runs the builders in worker processes forked from the
caller once it has read the results directory, so that no worker imports or reads it
again (where the platform cannot fork, each worker reads it once), saves each figure as
PNG and records its axes' labels. The PNG is what both the HTML page and the PDF show,
so every figure is drawn exactly once.
"""

from __future__ import annotations

import importlib
import io
import sys
import time
from dataclasses import dataclass, field

from lt.report.document import AxesLabels, Plot

__all__ = ["FigureJob", "Progress", "axes_labels", "plot_of", "png_of", "start_rendering"]

DPI = 110.0
_WORKER_DATA: dict = {}


@dataclass(frozen=True)
class FigureJob:
    """One figure to build: ``module.builder(data, *args, **kwargs)`` -> Figure or None.

    A builder may also return a finished block (an ``Animation``, a ``Plot``), which is
    passed through. ``needs_data`` False calls the builder without the report data.
    ``when_absent`` is the text shown instead when the builder returns None.
    """

    builder: str
    args: tuple
    caption: str
    name: str
    module: str = "lt.report.figures"
    kwargs: tuple = ()
    needs_data: bool = True
    when_absent: str = ""


@dataclass
class Progress:
    """A progress line on stderr: rewritten in place on a terminal, one line per step in a log."""

    total: int
    label: str = "lt-report"
    stream: object = None
    done: int = 0
    started: float = field(default_factory=time.perf_counter)

    def step(self, what: str, n: int = 1) -> None:
        self.done += n
        stream = self.stream or sys.stderr
        line = (f"{self.label}: [{self.done}/{self.total}] {time.perf_counter() - self.started:5.1f} s  "
                f"{what}")
        if getattr(stream, "isatty", lambda: False)():
            stream.write("\r\033[K" + line)
            if self.done >= self.total:
                stream.write("\n")
        else:
            stream.write(line + "\n")
        stream.flush()


def axes_labels(fig) -> tuple[AxesLabels, ...]:
    """The title and axis labels of every visible axes of a figure (colour bars excepted:
    they carry one label, along the bar)."""
    out = []
    for ax in fig.axes:
        if not ax.get_visible() or not (ax.axison or ax.name == "3d") or hasattr(ax, "_colorbar"):
            continue
        zlabel = ax.get_zlabel() if hasattr(ax, "get_zlabel") else ""
        has_data = bool(ax.lines or ax.collections or ax.patches or ax.images)
        out.append(AxesLabels(ax.get_title(), ax.get_xlabel(), ax.get_ylabel(), zlabel, has_data))
    return tuple(out)


def png_of(fig, dpi: float = DPI) -> bytes:
    """A matplotlib figure as an 8-bit RGB PNG (transparency over white).

    RGB, not matplotlib's RGBA: the PDF embeds an RGB PNG's compressed data as it is.
    """
    import numpy as np
    from PIL import Image

    fig.set_dpi(dpi)
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    alpha = rgba[..., 3:]
    rgb = rgba[..., :3] if alpha.min() == 255 else (
        (rgba[..., :3] * (alpha / 255.0) + 255.0 * (1.0 - alpha / 255.0)).round().astype(np.uint8))
    buf = io.BytesIO()
    # zlib level 1: a third faster than the default 6, for files about 6 % larger.
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def plot_of(fig, caption: str, name: str, dpi: float = DPI) -> Plot:
    """A ``Plot`` of a matplotlib figure: its PNG, size and axes labels."""
    return Plot(png_of(fig, dpi), (float(fig.get_figwidth()), float(fig.get_figheight())), caption, name,
                axes_labels(fig), dpi)


def _data(results_dir: str):
    if results_dir not in _WORKER_DATA:
        from lt.report.data import load_report_data

        _WORKER_DATA.clear()
        _WORKER_DATA[results_dir] = load_report_data(results_dir, allow_study_only=True)
    return _WORKER_DATA[results_dir]


# Titles at a fixed height above their axes: matplotlib's automatic title placement
# measures every axes' top tick labels on each draw, which none of these figures has.
_RC = {"axes.titley": 1.0}


def _run(job: FigureJob, results_dir: str, data=None):
    import matplotlib

    builder = getattr(importlib.import_module(job.module), job.builder)
    args = job.args
    if job.needs_data:
        args = (data if data is not None else _data(results_dir),) + args
    with matplotlib.rc_context(_RC):
        out = builder(*args, **dict(job.kwargs))
        if out is None or not hasattr(out, "savefig"):
            return out
        return plot_of(out, job.caption, job.name)


def start_rendering(jobs, results_dir, data=None, n_jobs: int = 1, progress: Progress | None = None):
    """An iterator over the jobs' results in order (a ``Plot``, the builder's block, or None).

    With ``n_jobs`` > 1 the jobs start at once in that many worker processes, so the
    caller can do other work before it takes the results. The workers are forked from
    this process and inherit ``data``; where fork is not available they are spawned and
    read ``results_dir`` themselves. Otherwise each job runs here on ``data`` when its
    result is taken.
    """
    jobs = list(jobs)
    if n_jobs <= 1 or len(jobs) < 4:
        results = (_run(job, str(results_dir), data) for job in jobs)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        fork = "fork" in multiprocessing.get_all_start_methods()
        if fork and data is not None:
            _WORKER_DATA.clear()
            _WORKER_DATA[str(results_dir)] = data
        pool = ProcessPoolExecutor(n_jobs, mp_context=multiprocessing.get_context("fork" if fork else "spawn"))
        futures = [pool.submit(_run, job, str(results_dir)) for job in jobs]
        pool.shutdown(wait=False)  # the submitted jobs still run; the workers exit after them
        _WORKER_DATA.clear()       # forked at the first submit: the workers hold their copy
        results = (future.result() for future in futures)
    return _taken(jobs, results, progress)


def _taken(jobs, results, progress):
    for job, out in zip(jobs, results):
        if progress:
            progress.step(f"figure {job.name}")
        yield out
