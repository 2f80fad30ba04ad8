"""The report's gravity section: every scheme with and without the shared feedforward.

``lt-run experiment=gravity`` runs each robot x scheme under ``gravity=model`` (each law
as written), ``feedforward`` (the same static force for every scheme) and ``none``, into
the paper grid's results directory. The section tabulates the error after the transient
and the steady offset of the axis gravity acts on, per treatment, and explains in words
what it shows for the fuzzy PD, which has no integral: the platform's weight is then held
only by a steady error.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd

from lt.report.data import ReportData
from lt.report.document import Paragraph, Table, fmt, num_cell, text_cell

__all__ = ["gravity_blocks", "TREATMENTS"]

#: The treatments in the order the table shows them (``conf/config.yaml``, ``gravity``).
TREATMENTS = ("model", "feedforward", "none")


def _score_mm_mrad(row: pd.Series) -> float:
    """The RMS error after the transient in the report's unit (mrad or mm)."""
    key = "rmse_positions_after" if row["task_kind"] == "position" else "rmse_angles_after"
    return float(row.get(key, math.nan)) * 1e3


def _weight_n(config: dict) -> float:
    """The platform's weight (N) from a run's robot config; NaN when it does not say."""
    robot = config.get("robot") or {}
    try:
        return float(robot["platform_mass"]) * float(np.linalg.norm(robot["gravity"]))
    except (KeyError, TypeError, ValueError):
        return math.nan


def _sag_sentence(runs: pd.DataFrame, treatments: list[str]) -> str | None:
    """What the F-PD's z offset says, from the 6-PUS's F-PD runs of a position task."""
    if "mean_error_after_z" not in runs.columns:
        return None
    fpd = runs[(runs["ctrl_scheme"] == "fpd") & (runs["task_kind"] == "position") & (runs["gravity"] == "model")]
    if fpd.empty:
        return None
    first = fpd.iloc[0]
    same = runs[(runs["ctrl_scheme"] == "fpd") & (runs["robot"] == first["robot"]) & (runs["task"] == first["task"])
                & (runs["disturbance"] == first["disturbance"])]
    by_treatment = {}  # treatment -> (z offset in mm, status)
    for treatment in treatments:
        rows = same[same["gravity"] == treatment]
        if not rows.empty:
            by_treatment[treatment] = (1e3 * float(rows["mean_error_after_z"].iloc[0]), str(rows["status"].iloc[0]))
    offset, status = by_treatment["model"]
    weight = _weight_n(json.loads(first["config_json"]))
    if not math.isfinite(offset):
        return (f"The {first['robot']} F-PD did not reach the end of the transient under gravity=model "
                f"(status {status}), so its offset is not measured.")
    where = "below" if offset > 0 else "above"
    text = (f"On {first['task']} ({first['disturbance']}), the {first['robot']} under F-PD with gravity=model "
            f"sits {fmt(abs(offset))} mm {where} its reference on z after the transient. A PD with no integral "
            f"produces a force only from an error, so it holds the platform's weight ({fmt(weight)} N) with a steady "
            f"error of the size that makes its output equal that weight. SMC, F-SMC and CTC cancel gravity through "
            f"their model's h, and PID integrates the offset away; the F-PD alone has neither.")
    if "feedforward" in by_treatment:
        ff, ff_status = by_treatment["feedforward"]
        text += f" With the shared gravity feedforward its offset is {fmt(abs(ff))} mm (status {ff_status})"
        text += (": the sag is gravity's, not the fuzzy law's." if math.isfinite(ff) and abs(ff) < abs(offset) / 2
                 else ".")
    return text


def gravity_blocks(data: ReportData) -> list:
    """The section's blocks: a pointer to the experiment when the data has one treatment."""
    runs = data.gravity_runs
    if runs is None:
        used = sorted(set(data.runs["gravity"].astype(str))) if "gravity" in data.runs.columns else ["model"]
        return [Paragraph(f"Every run here treats gravity as {', '.join(used)}. To compare the treatments alike for "
                          "every scheme, run lt-run experiment=gravity with results_dir set to this directory "
                          "(conf/experiment/gravity.yaml), then build the report again.", kind="note")]
    treatments = [t for t in TREATMENTS if t in set(runs["gravity"])]
    treatments += sorted(set(runs["gravity"]) - set(treatments))
    keys = ["robot", "task", "disturbance", "ctrl"]
    rows = []
    for key, group in runs.groupby(keys, sort=True):
        if group["gravity"].nunique() < 2:
            continue
        by = {row["gravity"]: row for _, row in group.iterrows()}
        unit = "mm" if group["task_kind"].iloc[0] == "position" else "mrad"
        cells = [text_cell(v) for v in key] + [text_cell(unit)]
        scores = {t: (_score_mm_mrad(by[t]) if t in by and by[t]["status"] == "ok" else math.nan) for t in treatments}
        best = min((v for v in scores.values() if math.isfinite(v)), default=math.nan)
        for t in treatments:
            if t not in by:
                cells.append(text_cell("not run"))
            elif by[t]["status"] != "ok":
                cells.append(text_cell(str(by[t]["status"]), tone="bad"))
            else:
                cells.append(num_cell(scores[t], best=scores[t] == best))
        z = by.get("model")
        sag = 1e3 * float(z["mean_error_after_z"]) if z is not None and "mean_error_after_z" in z else math.nan
        cells.append(num_cell(sag))
        rows.append(tuple(cells))
    columns = (*keys, "unit") + tuple(f"RMSE after, gravity={t} (mrad or mm)" for t in treatments) + \
        ("mean z error after, gravity=model (mm)",)
    blocks = [Paragraph("The same runs under each gravity treatment (the gravity entry of the appendix defines "
                        "them): the RMS error after the transient, and the steady z offset (robots with a z axis) "
                        "under each law as written. A run that did not finish shows its status.")]
    if not rows:
        blocks.append(Paragraph("No robot, task and controller was run under more than one gravity treatment.",
                                kind="note"))
        return blocks
    blocks.append(Table(columns, tuple(rows), "Error after the transient by gravity treatment.", name="gravity"))
    sentence = _sag_sentence(runs, treatments)
    if sentence:
        blocks.append(Paragraph(sentence))
    return blocks
