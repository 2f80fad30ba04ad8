"""Comparison, ranking and failure tables from the ``runs`` rows.

The ranking score
-----------------
A run's score is its tracking error after the transient, the quantity a laser tracker
is judged by once it has locked on: ``rmse_angles_after`` (rad, over omega, phi, psi)
for an orientation task, ``rmse_positions_after`` (m, over x, y, z) for a position task
(``lt.metrics``). Lower is better. A run that did not finish (status other than "ok")
or has no score ranks after every finished run, the longer-lived first (by
``stop_time``). Runs are ranked among those with the same robot, task and disturbance;
finished runs whose scores tie (``lt.report.resolution``: within the sensor resolution
mapped to the pose, or 1 %) share a rank. Every table shows one unit per quantity:
mrad for angles, mm for positions and the beam miss.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from lt.report.data import ANGLE_NAMES, POSITION_NAMES, ReportData, records
from lt.report.document import Cell, Table, fmt, num_cell, text_cell
from lt.report.resolution import pose_resolution, sensor_resolution_m, ties

__all__ = [
    "SCORE_DOC",
    "commanded_axes",
    "comparison_tables",
    "failure_table",
    "ranked",
    "ranking_table",
    "score_of",
    "status_tone",
    "with_scores",
]

SCORE_DOC = ("score = RMS tracking error after the transient: rmse_angles_after in mrad for orientation tasks, "
             "rmse_positions_after in mm for position tasks; lower is better; scores within the tie resolution "
             "share a rank; runs that did not finish rank last, the longer-lived first.")

_ANGLE_MRAD = 1e3
_POS_MM = 1e3


def score_of(row) -> float:
    """The ranking score of one run (module docstring); NaN when it has none."""
    key = "rmse_positions_after" if row.get("task_kind") == "position" else "rmse_angles_after"
    value = row.get(key, math.nan)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return math.nan
    return value if math.isfinite(value) else math.nan


def score_resolutions(runs: pd.DataFrame, configs: dict | None) -> np.ndarray:
    """Each run's sensor resolution in score units (rad or m; 0 without a sensor model)."""
    out = np.zeros(len(runs))
    if not configs:
        return out
    import json

    import lt.robots

    cache: dict[str, tuple[float, float]] = {}
    for k, (rid, kind) in enumerate(zip(runs["run_id"], runs["task_kind"])):
        cfg = configs.get(rid, {})
        dq = sensor_resolution_m(cfg)
        if dq is None:
            continue
        key = json.dumps(cfg.get("robot", {}), sort_keys=True, default=str) + repr(dq)
        if key not in cache:
            try:
                cache[key] = pose_resolution(lt.robots.from_config(dict(cfg.get("robot", {}))), dq)
            except (ValueError, np.linalg.LinAlgError):
                cache[key] = (math.nan, math.nan)
        ang, pos = cache[key]
        value = pos if kind == "position" else ang
        out[k] = value if math.isfinite(value) else 0.0
    return out


def with_scores(runs: pd.DataFrame, configs: dict | None = None) -> pd.DataFrame:
    """The runs with columns ``score``, ``finished``, ``tie_abs`` and ``rank`` (1 = best).

    Ranks are within (robot, task, disturbance); see the module docstring. ``tie_abs``
    is the sensor resolution in score units (0 without a sensor model in ``configs``).
    """
    out = runs.copy()
    out["score"] = [score_of(r) for _, r in out.iterrows()]
    out["finished"] = (out["status"] == "ok") & np.isfinite(out["score"].to_numpy(float))
    out["tie_abs"] = score_resolutions(out, configs)
    out["rank"] = 0
    for _, group in out.groupby(["robot", "task", "disturbance"], sort=False):
        order = ranked(group)
        out.loc[order.index, "rank"] = _tied_ranks(order)
    return out


def _tied_ranks(order: pd.DataFrame) -> np.ndarray:
    """Ranks 1..n in ``order``, where consecutive finished runs within the tie resolution share one."""
    ranks = np.arange(1, len(order) + 1)
    rows = records(order)
    for k in range(1, len(rows)):
        a, b = rows[k - 1], rows[k]
        if a["finished"] and b["finished"] and ties(a["score"], b["score"], max(a.get("tie_abs", 0.0),
                                                                               b.get("tie_abs", 0.0))):
            ranks[k] = ranks[k - 1]
    return ranks


def ranked(group: pd.DataFrame) -> pd.DataFrame:
    """Rows of one group in ranking order (finished by score, then the rest by stop_time)."""
    finished = group["finished"] if "finished" in group else (group["status"] == "ok") & group["score"].notna()
    good = group[finished].sort_values(["score", "ctrl"])
    bad = group[~finished].sort_values(["stop_time", "ctrl"], ascending=[False, True])
    return pd.concat([good, bad])


def status_tone(status: str) -> str:
    return "good" if status == "ok" else "bad"


def commanded_axes(data: ReportData, row) -> list[str]:
    """Pose axes the reference moves (more than 1e-9 from the start), from the timeseries.

    Without a timeseries: the axes with a finite settling time or overshoot.
    """
    names = list(row["pose_names"])
    moved = data.commanded_axes(row["run_id"], names)
    if moved is not None:
        return list(moved)
    return [n for n in names if np.isfinite(row.get(f"settling_time_{n}", np.nan))
            or np.isfinite(row.get(f"overshoot_{n}", np.nan))]


def _settle(data, row) -> tuple[float, str]:
    """Settling time over the commanded axes (s): the slowest; inf when one never settles."""
    axes = commanded_axes(data, row)
    if row["status"] != "ok" or not axes:
        return math.nan, ""
    values = [float(row.get(f"settling_time_{n}", math.nan)) for n in axes]
    detail = ", ".join(f"{n} {fmt(v)} s" if math.isfinite(v) else f"{n} never" for n, v in zip(axes, values))
    return (max(values) if all(math.isfinite(v) for v in values) else math.inf), detail


def _overshoot(data, row) -> float:
    axes = commanded_axes(data, row)
    values = [float(row.get(f"overshoot_{n}", math.nan)) for n in axes]
    values = [v for v in values if math.isfinite(v)]
    return max(values) if values else math.nan


def _max_after(row, names, scale) -> float:
    values = [float(row.get(f"max_error_after_{n}", math.nan)) * scale for n in names]
    values = [v for v in values if math.isfinite(v)]
    return max(values) if values else math.nan


def _columns(kind_has_positions):
    """(header, value function, lower is better) of the comparison table's metric columns.

    ``kind_has_positions`` is "position" for a position task, True for a robot with
    position axes on an orientation task, False for a wrist.
    """
    cols = []
    if kind_has_positions:
        for n in POSITION_NAMES:
            cols.append((f"RMSE {n} (mm)", lambda r, d, n=n: float(r.get(f"rmse_{n}", math.nan)) * _POS_MM, True))
    for n in ANGLE_NAMES:
        cols.append((f"RMSE {n} (mrad)", lambda r, d, n=n: float(r.get(f"rmse_{n}", math.nan)) * _ANGLE_MRAD, True))
    cols.append((f"score ({'mm' if kind_has_positions == 'position' else 'mrad'})", lambda r, d: r["score"] * 1e3,
                 True))
    cols.append(("settling (s)", lambda r, d: _settle(d, r)[0], True))
    cols.append(("overshoot (%)", lambda r, d: _overshoot(d, r), True))
    if kind_has_positions:
        cols.append(("max err after, pos (mm)", lambda r, d: _max_after(r, POSITION_NAMES, _POS_MM), True))
    cols.append(("max err after, angle (mrad)", lambda r, d: _max_after(r, ANGLE_NAMES, _ANGLE_MRAD), True))
    cols.append(("peak |tau| (N)", lambda r, d: float(r.get("tau_peak", math.nan)), True))
    cols.append(("miss RMS (mm)", lambda r, d: float(r.get("miss_rms_mm", math.nan)), True))
    cols.append(("miss max (mm)", lambda r, d: float(r.get("miss_max_mm", math.nan)), True))
    cols.append(("RTF (x real time)", lambda r, d: float(r.get("rtf", math.nan)), False))
    return cols


def comparison_tables(data: ReportData, scored: pd.DataFrame) -> list[Table]:
    """One table per robot and task; rows are controller x disturbance.

    The best value of each metric column is marked among the finished runs with the
    same disturbance (lowest, or highest for the real-time factor).
    """
    tables = []
    for (robot, task), group in scored.groupby(["robot", "task"], sort=False):
        has_pos = any("x" in names for names in group["pose_names"])
        cols = _columns("position" if has_pos and (group["task_kind"] == "position").all() else has_pos)
        values = {rid: [fn(row, data) for _, fn, _ in cols] for rid, row in zip(group["run_id"], records(group))}
        best = set()
        for _, sub in group.groupby("disturbance", sort=False):
            ok = sub[sub["finished"]]
            for j, (_, _, lower) in enumerate(cols):
                vals = [(values[rid][j], rid) for rid in ok["run_id"] if math.isfinite(values[rid][j])]
                if len(vals) < 2:
                    continue
                target = min(v for v, _ in vals) if lower else max(v for v, _ in vals)
                tie_abs = float(ok["tie_abs"].max()) * 1e3 if "tie_abs" in ok and cols[j][0].startswith(
                    ("RMSE", "score", "max err")) else 0.0
                best |= {(rid, j) for v, rid in vals if ties(v, target, tie_abs)}
        rows = []
        ordered = group.assign(_disturbed=group["disturbance"] != "none")
        for row in records(ordered.sort_values(["_disturbed", "disturbance", "rank"])):
            rid = row["run_id"]
            cells = [text_cell(row["ctrl"]), text_cell(row["disturbance"]),
                     Cell(row["status"], tone=status_tone(row["status"]), title=str(row.get("message", ""))),
                     num_cell(row["rank"], 3)]
            for j, (header, _, _) in enumerate(cols):
                v = values[rid][j]
                cell = num_cell(v, 3, best=(rid, j) in best)
                if header.startswith("settling") and v == math.inf:
                    cell = Cell("never", sort=1e308, title=_settle(data, row)[1])
                elif header.startswith("settling"):
                    cell = Cell(cell.text, sort=cell.sort, best=cell.best, title=_settle(data, row)[1])
                cells.append(cell)
            cells.append(Cell(rid[:8], tone="muted", title=rid))
            rows.append(tuple(cells))
        columns = ("controller", "disturbance", "status", "rank (-)") + tuple(h for h, _, _ in cols) + ("run (id)",)
        caption = (f"{robot}, task {task}: RMSE over the whole run per axis; score, max err after and the beam "
                   "miss (at 1 m) after the transient; settling on the slowest commanded axis (2 % band), "
                   "never if one does not settle; n/a where a metric does not apply. Bold (*): best in its column "
                   "among the finished runs with the same disturbance, ties included.")
        tables.append(Table(columns, tuple(rows), caption, name=f"compare-{robot}-{task}"))
    return tables


def ranking_table(scored: pd.DataFrame) -> Table:
    """Controllers in ranking order for each robot, task and disturbance."""
    rows = []
    for (robot, task, dist), group in scored.groupby(["robot", "task", "disturbance"], sort=False):
        order = ranked(group)
        entries = []
        for _, r in order.iterrows():
            if r["finished"]:
                entries.append(f"{r['rank']}. {r['ctrl']} ({fmt(r['score'] * 1e3)})")
            else:
                entries.append(f"{r['ctrl']} ({r['status']} at {fmt(r['stop_time'])} s)")
        best = order.iloc[0]
        tied = [r["ctrl"] for _, r in order.iterrows() if r["finished"] and r["rank"] == 1]
        rows.append((text_cell(robot), text_cell(task), text_cell(dist),
                     Cell(" = ".join(tied) if best["finished"] else "none finished",
                          tone="good" if best["finished"] else "bad"),
                     text_cell("  >  ".join(entries))))
    return Table(("robot", "task", "disturbance", "best", "ranking (rank. controller (score, mrad; mm on position "
                                                         "tasks))"), tuple(rows),
                 "Ranking by the score: " + SCORE_DOC, name="ranking")


def failure_table(scored: pd.DataFrame) -> Table:
    """Every run that did not finish, whose reference leaves the workspace, or that clipped."""
    rows = []
    for r in records(scored):
        infeasible = r.get("feasible") is not None and not pd.isna(r.get("feasible")) and not bool(r["feasible"])
        clipped = bool(r.get("clipped_any")) or float(r.get("clipped_fraction") or 0) > 0
        if r["status"] == "ok" and not infeasible and not clipped:
            continue
        why = []
        if r["status"] != "ok":
            why.append("did not finish")
        if infeasible:
            why.append("reference leaves the workspace")
        if clipped:
            why.append("forces clipped")
        rows.append((text_cell(r["robot"]), text_cell(r["ctrl"]), text_cell(r["task"]), text_cell(r["disturbance"]),
                     Cell(r["status"], tone=status_tone(r["status"])), text_cell(r.get("message", "")),
                     text_cell("; ".join(why)),
                     text_cell(r.get("infeasible_check") or "-"), num_cell(r.get("infeasible_time")),
                     num_cell(r.get("clipped_fraction")), num_cell(r.get("stop_time")),
                     Cell(r["run_id"][:8], tone="muted", title=r["run_id"])))
    return Table(("robot", "controller", "task", "disturbance", "status", "message", "why listed",
                  "first failed workspace check", "infeasible from (s)", "clipped fraction (-)", "stopped at (s)",
                  "run (id)"),
                 tuple(rows), "Runs that diverged, failed, ran into a singularity, whose reference is infeasible "
                 "(lt.tasks.feasibility, before the simulation), or whose actuator forces were clipped.",
                 name="failures")
