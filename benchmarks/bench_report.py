"""How long lt-report takes on a results directory, serial against parallel figures.

    python benchmarks/bench_report.py RESULTS_DIR [--repeats 3] [--jobs 2]

Each repeat times, interleaved: a fixed pure-Python reference loop (1e7 additions: it
tracks the machine's speed, which drifts by 2x within minutes), the whole report with
the figures rendered in one process, and with ``--jobs`` processes. The table gives the
median wall times and each one's ratio to the reference measured in the same run, so a
figure from a loaded machine can be compared with one from an idle one.
"""

from __future__ import annotations

import argparse
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from common import machine  # noqa: E402

from lt.report.build import write_report  # noqa: E402


def reference_loop() -> float:
    start = time.perf_counter()
    total = 0
    for k in range(10_000_000):
        total += k
    return time.perf_counter() - start


def timed_report(results_dir: str, jobs: int) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        outputs = write_report(results_dir, out, n_jobs=jobs, progress_stream=io.StringIO())
        return time.perf_counter() - start, len(outputs.pages)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results_dir")
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--jobs", type=int, default=2)
    args = p.parse_args(argv)
    timed_report(args.results_dir, args.jobs)  # warm-up: compiled kernels, FK network, arm cache
    times = {"reference loop (1e7 additions)": [], "lt-report, figures in 1 process": [],
             f"lt-report, figures in {args.jobs} processes": []}
    pages = 0
    for _ in range(args.repeats):
        times["reference loop (1e7 additions)"].append(reference_loop())
        t, pages = timed_report(args.results_dir, 1)
        times["lt-report, figures in 1 process"].append(t)
        t, pages = timed_report(args.results_dir, args.jobs)
        times[f"lt-report, figures in {args.jobs} processes"].append(t)
    ref = statistics.median(times["reference loop (1e7 additions)"])
    print(machine())
    print(f"results: {args.results_dir}; PDF pages: {pages}; repeats: {args.repeats} (median)")
    print(f"{'what':<40} {'wall (s)':>10} {'x reference':>12}")
    for name, values in times.items():
        med = statistics.median(values)
        print(f"{name:<40} {med:>10.2f} {med / ref:>12.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
