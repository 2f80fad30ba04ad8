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
           "git_commit", "source_hash", "CorruptFile", "corrupt_files"]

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
    """The git commit lt runs from (``-dirty`` if modified), or "" when it is not a checkout.

    Only a checkout whose ``lt/`` is this very package counts: an installed copy that
    happens to sit inside some repository (a venv in a clone) is not that repository's code.
    """
    here = Path(__file__).resolve().parent

    def git(*args, cwd=here) -> str:
        return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5,
                              check=True).stdout.strip()

    try:
        top = Path(git("rev-parse", "--show-toplevel")).resolve()
        if top / "lt" != here:
            return ""
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", "lt", "conf", cwd=top)
        return git("rev-parse", "HEAD") + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return ""


@lru_cache(maxsize=1)
def source_hash() -> str:
    """``<version>+<hash>``: the package version and a hash of its sources and configs.

    The provenance of code that is not a git checkout (an installed wheel), and a check
    on one that is: two runs with the same value ran the same code and configs.
    """
    from lt.config import conf_dir
    from lt.jit_cache import sources_hash

    digest = hashlib.sha256(sources_hash().encode())
    root = conf_dir()
    for path in sorted(root.rglob("*.yaml")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return f"{package_version()}+{digest.hexdigest()[:16]}"


def _path(results_dir, table: str, rid: str) -> Path:
    return Path(results_dir) / table / f"{rid}.parquet"


def _atomic_write(frame: pd.DataFrame, path: Path) -> None:
    with atomic_open(path) as fh:
        pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), fh)


def is_complete(results_dir, rid: str) -> bool:
    """Whether the run's ``runs`` row exists and is a readable Parquet file."""
    path = _path(results_dir, RUNS, rid)
    return path.is_file() and _readable(path)


def write_run(results_dir, rid: str, row: dict, timeseries: pd.DataFrame | None) -> None:
    """Store one run: its timeseries (if any), then its ``runs`` row."""
    if timeseries is not None:
        ts = timeseries.copy()
        ts.insert(0, "run_id", rid)
        _atomic_write(ts, _path(results_dir, TIMESERIES, rid))
    _atomic_write(pd.DataFrame([{"run_id": rid, **row}]), _path(results_dir, RUNS, rid))


class CorruptFile(ValueError):
    """A results file that exists but does not read as Parquet (cut short by a crash)."""


def _readable(path: Path) -> bool:
    try:
        pq.read_metadata(path)
        return True
    except (OSError, pa.ArrowException):
        return False


def corrupt_files(results_dir, table: str = RUNS) -> list[Path]:
    """The files of one dataset (``runs`` by default) that exist but do not read.

    A sweep treats such a run as not done and redoes it; until then a reader should name
    it as corrupt, not as missing.
    """
    folder = Path(results_dir) / table
    return [p for p in sorted(folder.glob("*.parquet")) if not _readable(p)]


def _read_dir(folder: Path) -> pd.DataFrame:
    """Every readable file of a folder as one frame. The files are joined as Arrow tables
    and converted once (columns absent from a file are null in its rows): converting
    each one-row file to pandas cost more than reading it. Files whose column types
    Arrow cannot unify (written by different versions) are joined by pandas instead."""
    tables = []
    for path in sorted(folder.glob("*.parquet")):
        try:
            with pq.ParquetFile(path) as handle:
                tables.append(handle.read(use_pandas_metadata=True))
        except (OSError, pa.ArrowException):
            continue  # an unreadable file is a run that did not finish: see corrupt_files
    if not tables:
        return pd.DataFrame()
    try:
        return pa.concat_tables(tables, promote_options="permissive").to_pandas()
    except (pa.ArrowInvalid, pa.ArrowTypeError):
        return pd.concat([t.to_pandas() for t in tables], ignore_index=True)


def load_runs(results_dir) -> pd.DataFrame:
    """Every complete run's row, one per run."""
    return _read_dir(Path(results_dir) / RUNS)


def timeseries_path(results_dir, rid: str) -> Path:
    """Where the timeseries of one run is stored (it may not exist)."""
    return Path(results_dir) / TIMESERIES / f"{rid}.parquet"


def load_timeseries(results_dir, rid: str | None = None, columns=None) -> pd.DataFrame:
    """The timeseries of one run (or of all runs); with ``columns``, only those of them
    that the run stores."""
    if rid is not None:
        path = timeseries_path(results_dir, rid)
        if not path.is_file():
            return pd.DataFrame()
        if columns is not None:
            stored = set(pq.read_schema(path).names)
            columns = [c for c in columns if c in stored]
        return pd.read_parquet(path, columns=columns)
    return _read_dir(Path(results_dir) / TIMESERIES)


def load_runs_row(results_dir, rid: str) -> dict:
    """The ``runs`` row of one complete run as a dict."""
    frame = pd.read_parquet(_path(results_dir, RUNS, rid))
    return frame.iloc[0].to_dict()
