"""The results a report is built from: the ``runs`` table, parsed configs and the grid.

``load_report_data(results_dir)`` reads every complete run (``lt.store.load_runs``),
parses each run's resolved config, and works out the grid the data spans: every
combination of the robots, controllers, tasks and disturbances found in the data, and
which of them are absent, senseless (a position task on the wrist) or left out on
purpose by the sweep's ``skip`` rules.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from lt import store
from lt.sim.experiment import matches_rule

__all__ = ["COMBO", "NoRunsError", "ReportData", "combo_label", "load_report_data", "task_kind"]

#: The four columns that name a run's place in the grid.
COMBO = ("robot", "ctrl", "task", "disturbance")

ANGLE_NAMES = ("omega", "phi", "psi")
POSITION_NAMES = ("x", "y", "z")


class NoRunsError(ValueError):
    """The results directory does not exist or holds no complete run."""


def combo_label(row) -> str:
    """``robot / ctrl / task / disturbance`` of a run row or a 4-tuple."""
    values = [row[k] for k in COMBO] if not isinstance(row, tuple) else row
    return " / ".join(str(v) for v in values)


def task_kind(task_cfg: dict) -> str:
    """"euler" or "position" for a task config, "" when the task is unknown."""
    from lt.tasks.references import task_from_config

    try:
        return str(task_from_config(dict(task_cfg)).kind)
    except (ValueError, TypeError):
        return ""


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything the report reads from a results directory.

    Attributes
    ----------
    results_dir : Path
    experiment : str
        The results directory's name (``reports/<experiment>/``).
    runs : pandas.DataFrame
        One row per run, sorted by robot, task, controller and disturbance; extra
        columns ``task_kind`` ("euler" or "position") and ``pose_names`` (tuple).
    configs : dict of str to dict
        The resolved config of each run, by run_id.
    missing : list of tuple
        Grid combinations (robot, ctrl, task, disturbance) absent from the data.
    left_out : list of tuple
        Combinations that are absent because they make no sense (a position task on a
        robot without position axes) or because a ``skip`` rule of the sweep leaves
        them out, each with the reason as a fifth element.
    """

    results_dir: Path
    experiment: str
    runs: pd.DataFrame
    configs: dict
    missing: list = field(default_factory=list)
    left_out: list = field(default_factory=list)
    _timeseries: dict = field(default_factory=dict, repr=False)

    def values(self, column: str) -> list[str]:
        """The distinct values of a grid column, in a stable order."""
        order = {"ctrl": ["pid", "smc", "fpd", "fsmc", "ctc"], "disturbance": ["none"]}
        found = list(dict.fromkeys(self.runs[column].astype(str)))
        preferred = [v for v in order.get(column, []) if v in found]
        return preferred + sorted(v for v in found if v not in preferred)

    def timeseries(self, run_id: str) -> pd.DataFrame:
        """The stored signals of one run (empty when it has none); read once."""
        if run_id not in self._timeseries:
            self._timeseries[run_id] = store.load_timeseries(self.results_dir, run_id)
        return self._timeseries[run_id]

    def select(self, **criteria) -> pd.DataFrame:
        """Rows whose columns equal the given values (a list means any of them)."""
        mask = np.ones(len(self.runs), dtype=bool)
        for key, value in criteria.items():
            if value is None:
                continue
            allowed = [str(v) for v in (value if isinstance(value, (list, tuple)) else [value])]
            mask &= self.runs[key].astype(str).isin(allowed).to_numpy()
        return self.runs[mask]


def _pose_names(row: pd.Series) -> tuple[str, ...]:
    names = [n for n in POSITION_NAMES + ANGLE_NAMES if f"rmse_{n}" in row and pd.notna(row[f"rmse_{n}"])]
    if not names:
        from lt.robots import KINDS

        names = list(KINDS[row["robot_kind"]][0].pose_names)
    return tuple(names)


def load_report_data(results_dir) -> ReportData:
    """Read a results directory for a report.

    Raises
    ------
    NoRunsError
        When the directory does not exist or holds no complete run.
    """
    path = Path(results_dir)
    if not path.is_dir():
        raise NoRunsError(f"results directory {str(path)!r} does not exist")
    runs = store.load_runs(path)
    if runs.empty:
        raise NoRunsError(f"results directory {str(path)!r} holds no complete runs (no {store.RUNS}/*.parquet)")
    configs = {}
    for rid, text in zip(runs["run_id"], runs["config_json"]):
        try:
            configs[rid] = json.loads(text)
        except (TypeError, ValueError):
            configs[rid] = {}
    runs = runs.copy()
    for key in COMBO:
        runs[key] = runs[key].astype(str)
    runs["task_kind"] = [task_kind(configs[r].get("task", {})) for r in runs["run_id"]]
    runs["pose_names"] = [_pose_names(row) for _, row in runs.iterrows()]
    data = ReportData(path, path.resolve().name, runs, configs)
    order = {k: {v: i for i, v in enumerate(data.values(k))} for k in COMBO}
    sort_key = runs.apply(lambda r: tuple(order[k][r[k]] for k in ("robot", "task", "ctrl", "disturbance")), axis=1)
    runs = runs.assign(_order=sort_key).sort_values(["_order", "run_id"]).drop(columns="_order").reset_index(drop=True)
    missing, left_out = _grid_gaps(runs, configs, data)
    return ReportData(path, path.resolve().name, runs, configs, missing, left_out)


def _grid_gaps(runs: pd.DataFrame, configs: dict, data: ReportData) -> tuple[list, list]:
    """The grid combinations of the data's values that no run covers, split by why."""
    present = set(map(tuple, runs[list(COMBO)].to_numpy()))
    kind_of_robot = dict(zip(runs["robot"], runs["robot_kind"]))
    kind_of_task = dict(zip(runs["task"], runs["task_kind"]))
    robots_with_positions = {r for r, names in zip(runs["robot"], runs["pose_names"]) if "x" in names}
    rules = []
    for cfg in configs.values():
        for rule in cfg.get("skip") or []:
            if isinstance(rule, dict) and rule not in rules:
                rules.append(rule)
    missing, left_out = [], []
    for combo in itertools.product(*(data.values(k) for k in COMBO)):
        if combo in present:
            continue
        names = dict(zip(COMBO, combo))
        rule = next((r for r in rules if matches_rule(r, names)), None)
        if kind_of_task.get(combo[2]) == "position" and combo[0] not in robots_with_positions:
            left_out.append(combo + (f"task {combo[2]} moves x, y, z: {kind_of_robot.get(combo[0])} has no "
                                     "position axes",))
        elif rule is not None:
            left_out.append(combo + (f"left out by the sweep's skip rule {json.dumps(rule, sort_keys=True)}",))
        else:
            missing.append(combo)
    return missing, left_out
