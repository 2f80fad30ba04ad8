"""The robustness study's summary tables, printed and stored beside the batches.

``write_summary(results_dir)`` reads every batch (``lt.robust.batch.load_rows``) and writes
``<results_dir>/robustness_summary/<table>.parquet`` atomically, one file per table of
``summary_tables``: ``success`` (rate and Clopper-Pearson 95 % interval), ``percentiles``
(5/50/95/99th of the time in lock, the error and the beam miss: the 5th is the one that
says how little lock the worst draws held), ``degradation`` (success against the
uncertainty level), ``map`` (mass mismatch x disturbance amplitude, over bins that
cover every draw) and
``sensitivity`` (the partial rank correlation of the time in lock with each drawn parameter).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from lt.io import atomic_open
from lt.robust import stats
from lt.robust.batch import load_rows

__all__ = ["summary_tables", "write_summary", "PERCENTILE_COLUMNS", "PERCENTILES"]

#: The columns whose percentiles the summary gives (those a study's rows have).
PERCENTILE_COLUMNS = ("lock_fraction", "rmse_after_angles_mrad", "miss_rms_mm")
#: The percentiles the summary gives of each.
PERCENTILES = (5, 50, 95, 99)


def summary_tables(rows: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The summary tables of the rows of one study (``sensitivity`` where the rows have the time in lock)."""
    tables = {
        "success": stats.success_rates(rows),
        "percentiles": stats.percentiles(rows, [c for c in PERCENTILE_COLUMNS if c in rows.columns],
                                         q=PERCENTILES),
        "degradation": stats.degradation_curve(rows, "level"),
        "map": stats.success_map(rows),
    }
    if "lock_fraction" in rows.columns:
        tables["sensitivity"] = stats.sensitivity(rows)
    return tables


def write_summary(results_dir) -> dict[str, pd.DataFrame]:
    """Compute the summary tables of ``results_dir``'s study and store them; the tables."""
    rows = load_rows(results_dir)
    if rows.empty:
        raise ValueError(f"no robustness batches under {Path(results_dir) / 'robustness'}")
    tables = summary_tables(rows)
    for name, table in tables.items():
        with atomic_open(Path(results_dir) / "robustness_summary" / f"{name}.parquet") as fh:
            pq.write_table(pa.Table.from_pandas(table, preserve_index=False), fh)
    return tables
