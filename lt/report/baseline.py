"""Two result sets side by side: every metric's change, matched by configuration.

``compare(current, baseline)`` matches the runs of two ``ReportData`` by their place in
the grid (robot, controller, task, disturbance). Each metric of the runs table is
compared as the mean over the runs of a combination (several seeds give several runs).
With at least two runs on both sides, a change exceeds run-to-run noise when

    |mean_a - mean_b| > 2 sqrt(s_a^2 / n_a + s_b^2 / n_b)

(s the sample standard deviations, about a 95 % two-sided test); with fewer it cannot
be judged and is marked so. A change of a status is always listed. ``config_changes``
names the config keys whose values differ between the two sets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from lt.report.data import COMBO, ReportData

__all__ = ["METRIC_PREFIXES", "Comparison", "compare", "config_changes", "metric_columns"]

#: Columns of the runs table that are metrics (compared), by prefix.
METRIC_PREFIXES = ("rmse", "max_error", "iae", "settling_time", "overshoot", "tau_", "miss_", "stroke_used",
                   "clipped_fraction")
_IGNORED_KEYS = ("results_dir", "hydra", "seed")


@dataclass(frozen=True)
class Comparison:
    """The matched comparison.

    ``changes``: one row per combination x metric with columns robot, ctrl, task,
    disturbance, metric, baseline, current, change, relative, n_baseline, n_current,
    noise (the 2-sigma threshold, NaN when it cannot be judged) and beyond_noise
    ("yes", "no" or "unknown"). ``statuses``: combinations whose status changed.
    ``only_current``, ``only_baseline``: combinations on one side only.
    """

    changes: pd.DataFrame
    statuses: pd.DataFrame
    only_current: list
    only_baseline: list
    seeded: bool


def metric_columns(runs: pd.DataFrame) -> list[str]:
    """The numeric metric columns of a runs table."""
    return [c for c in runs.columns if c.startswith(METRIC_PREFIXES) and pd.api.types.is_numeric_dtype(runs[c])]


def compare(current: ReportData, baseline: ReportData) -> Comparison:
    a, b = current.runs, baseline.runs
    metrics = [m for m in metric_columns(a) if m in set(metric_columns(b))]
    ga = {k: g for k, g in a.groupby(list(COMBO), sort=False)}
    gb = {k: g for k, g in b.groupby(list(COMBO), sort=False)}
    rows, statuses = [], []
    seeded = False
    for combo, cur in ga.items():
        if combo not in gb:
            continue
        base = gb[combo]
        sa, sb = sorted(set(cur["status"])), sorted(set(base["status"]))
        if sa != sb:
            statuses.append(dict(zip(COMBO, combo), baseline=", ".join(sb), current=", ".join(sa)))
        seeded |= len(cur) > 1 and len(base) > 1
        for m in metrics:
            va = cur[m].to_numpy(float)
            vb = base[m].to_numpy(float)
            va, vb = va[np.isfinite(va)], vb[np.isfinite(vb)]
            if va.size == 0 and vb.size == 0:
                continue
            ma = float(va.mean()) if va.size else math.nan
            mb = float(vb.mean()) if vb.size else math.nan
            change = ma - mb
            if va.size > 1 and vb.size > 1:
                noise = 2.0 * math.sqrt(va.var(ddof=1) / va.size + vb.var(ddof=1) / vb.size)
                beyond = "yes" if abs(change) > noise else "no"
            else:
                noise, beyond = math.nan, "unknown"
            if math.isnan(change):
                beyond = "unknown"
            rel = change / abs(mb) if mb not in (0.0,) and math.isfinite(mb) else math.nan
            rows.append(dict(zip(COMBO, combo), metric=m, baseline=mb, current=ma, change=change, relative=rel,
                             n_baseline=int(vb.size), n_current=int(va.size), noise=noise, beyond_noise=beyond))
    changes = pd.DataFrame(rows, columns=list(COMBO) + ["metric", "baseline", "current", "change", "relative",
                                                         "n_baseline", "n_current", "noise", "beyond_noise"])
    return Comparison(changes, pd.DataFrame(statuses, columns=list(COMBO) + ["baseline", "current"]),
                      [c for c in ga if c not in gb], [c for c in gb if c not in ga], seeded)


def _flatten(cfg, prefix: str = "") -> dict:
    out = {}
    if isinstance(cfg, dict):
        for k, v in cfg.items():
            if not prefix and k in _IGNORED_KEYS:
                continue
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    out[prefix[:-1]] = cfg
    return out


def config_changes(current: ReportData, baseline: ReportData) -> list[tuple[str, str, str]]:
    """(key, baseline values, current values) for every config key that differs, over
    the matched combinations (values joined when they vary within a set)."""
    def values(data: ReportData) -> dict[str, set]:
        out: dict[str, set] = {}
        for rid in data.runs["run_id"]:
            for k, v in _flatten(data.configs.get(rid, {})).items():
                out.setdefault(k, set()).add(repr(v))
        return out

    va, vb = values(current), values(baseline)
    diffs = []
    for key in sorted(set(va) | set(vb)):
        a, b = va.get(key, {"(absent)"}), vb.get(key, {"(absent)"})
        if a != b:
            diffs.append((key, ", ".join(sorted(b))[:120], ", ".join(sorted(a))[:120]))
    return diffs
