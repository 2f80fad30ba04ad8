"""``lt-report RESULTS_DIR [--out DIR] [--baseline DIR] [--jobs N]``: the HTML and PDF report.

Writes ``report.html`` (one self-contained page), ``report.pdf`` (the same content) and
the animations (``animation-<robot>.gif``, and ``.mp4`` where ffmpeg exists) under
``reports/<experiment>/`` by default, where the experiment is the results directory's
name. ``--baseline DIR`` adds a section comparing every metric with another result set,
matched by configuration, and writes ``baseline_changes.csv``. A progress line goes to
stderr (one line per step when stderr is not a terminal). Exit codes: 0 done, 2 a
results directory that does not exist or holds no runs.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lt-report", description="Build the HTML and PDF report of an lt-run results "
                                                              "directory.")
    p.add_argument("results_dir", help="a results directory written by lt-run (holds runs/ and timeseries/, "
                                       "or only a robustness study under robustness/)")
    p.add_argument("--out", default=None, help="output directory (default: reports/<name of RESULTS_DIR>)")
    p.add_argument("--baseline", default=None, metavar="DIR",
                   help="another results directory to compare with, e.g. before a gain change")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="processes that render the figures (default: the CPU count, at most 4)")
    return p


def main(argv=None) -> int:
    """Console entry point; returns the exit code (the console script exits with it)."""
    args = parser().parse_args(argv)
    if args.jobs is not None and args.jobs < 1:
        print(f"lt-report: --jobs must be at least 1, got {args.jobs}", file=sys.stderr)
        return 2
    from lt.report.build import write_report
    from lt.report.data import NoRunsError, StudyError

    try:
        out = write_report(args.results_dir, args.out, baseline_dir=args.baseline, n_jobs=args.jobs)
    except (NoRunsError, StudyError) as why:
        print(f"lt-report: {why}", file=sys.stderr)
        return 2
    from lt import store

    for path in store.corrupt_files(args.results_dir):
        print(f"lt-report: corrupt: {path} does not read as Parquet (a run cut short; lt-run redoes it); "
              "the report leaves it out", file=sys.stderr)
    print(f"wrote {out.html}")
    print(f"wrote {out.pdf} ({len(out.pages)} pages) in {out.seconds:.1f} s")
    if out.missing:
        print(f"{len(out.missing)} grid combinations are missing from the data (listed in the report's Coverage "
              "section):")
        for combo in out.missing:
            print("  missing: " + " / ".join(combo))
    for what in out.not_drawn:
        print(f"  not drawn: {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
