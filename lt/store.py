"""Results on disk: one Parquet file per run in two datasets under a results directory.

``<results_dir>/runs/<run_id>.parquet``
    One row per run: the config fields, status, every metric, timings, feasibility,
    the git commit, package versions and the resolved config as JSON.
``<results_dir>/timeseries/<run_id>.parquet``
    The run's signals, sampled every ``store.every`` controller samples.

A run's ``run_id`` is a hash of its fully resolved config and the package version, so
the same experiment always lands in the same files and a restarted sweep can tell what
is done. Every file is written atomically (a temporary file in the same folder, fsync,
``os.replace``), the timeseries first and the ``runs`` row last: a run counts as
complete only when its ``runs`` row exists and reads, so a sweep killed at any moment
redoes exactly the runs it had not finished, and never leaves a duplicate.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from lt.io import atomic_open

__all__ = ["run_id", "is_complete", "write_run", "load_runs", "load_runs_row", "load_timeseries", "package_versions",
           "git_commit"]

RUNS, TIMESERIES = "runs", "timeseries"


def package_version() -> str:
    try:
        return metadata.version("lt")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def run_id(resolved_config: dict) -> str:
    """Hash of the resolved config (JSON, sorted keys) and the package version."""
    text = json.dumps({"config": resolved_config, "version": package_version()}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@lru_cache(maxsize=1)
def package_versions() -> str:
    """Versions of the packages that shape results, as one JSON string."""
    names = ("lt", "numpy", "scipy", "numba", "scikit-fuzzy", "scikit-learn", "hydra-core", "pandas", "pyarrow")
    versions = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return json.dumps(versions, sort_keys=True)


@lru_cache(maxsize=1)
def git_commit() -> str:
    """The source tree's git commit (with ``-dirty`` if modified), or "unknown"."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                                timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=5).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _path(results_dir, table: str, rid: str) -> Path:
    return Path(results_dir) / table / f"{rid}.parquet"


def _atomic_write(frame: pd.DataFrame, path: Path) -> None:
    with atomic_open(path) as fh:
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), fh)


def is_complete(results_dir, rid: str) -> bool:
    """Whether the run's ``runs`` row exists and is a readable Parquet file."""
    path = _path(results_dir, RUNS, rid)
    if not path.is_file():
        return False
    try:
        pq.read_metadata(path)
        return True
    except (OSError, pa.ArrowException):
        return False


def write_run(results_dir, rid: str, row: dict, timeseries: pd.DataFrame | None) -> None:
    """Store one run: its timeseries (if any), then its ``runs`` row."""
    if timeseries is not None:
        ts = timeseries.copy()
        ts.insert(0, "run_id", rid)
        _atomic_write(ts, _path(results_dir, TIMESERIES, rid))
    _atomic_write(pd.DataFrame([{"run_id": rid, **row}]), _path(results_dir, RUNS, rid))


def _read_dir(folder: Path, columns=None, filters=None) -> pd.DataFrame:
    frames = []
    for path in sorted(folder.glob("*.parquet")):
        try:
            frames.append(pq.read_table(path, columns=columns, filters=filters).to_pandas())
        except (OSError, pa.ArrowException):
            continue  # an unreadable file is a run that did not finish
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_runs(results_dir) -> pd.DataFrame:
    """Every complete run's row, one per run."""
    return _read_dir(Path(results_dir) / RUNS)


def load_timeseries(results_dir, rid: str | None = None) -> pd.DataFrame:
    """The timeseries of one run (or of all runs)."""
    folder = Path(results_dir) / TIMESERIES
    if rid is not None:
        path = folder / f"{rid}.parquet"
        return pd.read_parquet(path) if path.is_file() else pd.DataFrame()
    return _read_dir(folder)


def load_runs_row(results_dir, rid: str) -> dict:
    """The ``runs`` row of one complete run as a dict."""
    frame = pd.read_parquet(_path(results_dir, RUNS, rid))
    return frame.iloc[0].to_dict()
