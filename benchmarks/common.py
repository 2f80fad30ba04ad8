"""What every benchmark script prints and times the same way."""

from __future__ import annotations

import os
import platform
import statistics
import time

import numba
import numpy as np
import scipy


def machine() -> str:
    """One line naming the machine, its load and the numerical packages."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = f", load average {os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else ""
    return (
        f"{platform.system()} {platform.machine()}, {cpu}, {os.cpu_count()} cores{load}; Python "
        f"{platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, scipy {scipy.__version__}"
    )


def median_time(fn, repeats: int) -> float:
    """Median wall time of ``fn()`` in s over ``repeats`` runs, after one warm-up call."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _spin(n: int) -> int:
    total = 0
    for k in range(n):
        total += k * k
    return total


def parallel_ceiling(n: int = 20_000_000) -> tuple[float, float]:
    """(1-process, 2-process) wall seconds of two independent pure-Python loops: the
    speed-up that two processes sharing nothing get on this machine."""
    import multiprocessing

    started = time.perf_counter()
    _spin(n)
    _spin(n)
    one = time.perf_counter() - started
    with multiprocessing.Pool(2) as pool:  # both workers start here, before the clock
        started = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        two = time.perf_counter() - started
    return one, two
