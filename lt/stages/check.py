"""``lt-check RESULTS_DIR [--thresholds FILE]``: check runs against CI thresholds.

Prints one line per check (pass/fail, the run, the bound and the measured value) and
exits 1 when any check fails, including a threshold that matches no run, or when a
run's file is corrupt (it exists but does not read: it is named, not counted missing); 2 for a
results directory that does not exist or holds no runs, or a bad thresholds file.
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["format_rows", "main", "parser"]


def parser() -> argparse.ArgumentParser:
    from lt.config import conf_dir

    p = argparse.ArgumentParser(prog="lt-check", description="Check an lt-run results directory against thresholds.")
    p.add_argument("results_dir", help="a results directory written by lt-run")
    default = conf_dir() / "thresholds.yaml"
    p.add_argument("--thresholds", default=str(default), help=f"thresholds file (default: {default})")
    return p


def format_rows(rows) -> str:
    """The check rows as a fixed-width text table."""
    head = ("result", "threshold", "run", "check", "measured")
    body = [("PASS" if r.passed else "FAIL", r.name, r.run, r.check, r.measured) for r in rows]
    widths = [max(len(str(x[i])) for x in [head] + body) for i in range(len(head))]
    lines = ["  ".join(str(v).ljust(w) for v, w in zip(line, widths)).rstrip() for line in [head] + body]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv=None) -> int:
    """Console entry point; returns the exit code (the console script exits with it)."""
    args = parser().parse_args(argv)
    from lt import store
    from lt.report.data import NoRunsError, load_report_data
    from lt.report.thresholds import check_runs, load_thresholds

    try:
        data = load_report_data(args.results_dir)
        thresholds = load_thresholds(args.thresholds)
    except (NoRunsError, ValueError) as why:
        print(f"lt-check: {why}", file=sys.stderr)
        return 2
    rows = check_runs(data.runs, thresholds)
    print(format_rows(rows))
    corrupt = store.corrupt_files(args.results_dir)
    for path in corrupt:
        print(f"lt-check: corrupt: {path} does not read as Parquet (a run cut short; lt-run redoes it)",
              file=sys.stderr)
    failed = [r for r in rows if not r.passed]
    missing = [r for r in failed if r.measured.startswith("missing")]
    print(f"\n{len(rows) - len(failed)} passed, {len(failed)} failed ({len(thresholds)} thresholds, "
          f"{args.thresholds})")
    for r in missing:
        print(f"lt-check: threshold {r.name!r} matches no run in {args.results_dir} ({r.run})", file=sys.stderr)
    return 1 if failed or corrupt else 0


if __name__ == "__main__":
    sys.exit(main())
