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

__all__ = ["COMBO", "SHARED_TABLES", "NoRunsError", "StudyError", "ReportData", "combo_label", "load_report_data",
           "load_shared_table", "records", "task_kind"]

#: The four columns that name a run's place in the grid.
COMBO = ("robot", "ctrl", "task", "disturbance")

ANGLE_NAMES = ("omega", "phi", "psi")
POSITION_NAMES = ("x", "y", "z")


class NoRunsError(ValueError):
    """The results directory does not exist or holds no complete run."""


class StudyError(ValueError):
    """The results directory's robustness study cannot be reported as one study."""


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
    verdict, robustness : pandas.DataFrame or None
        The tracker-verdict and robustness tables (``SHARED_TABLES``), None when the
        results directory has none.
    gravity_runs : pandas.DataFrame or None
        Every run, when the runs treat gravity in more than one way (``lt-run
        experiment=gravity``); ``runs`` then holds only those of the main treatment
        (``model``, the default, where present), so that each grid cell has one run.
        None when all runs treat gravity alike.
    """

    results_dir: Path
    experiment: str
    runs: pd.DataFrame
    configs: dict
    missing: list = field(default_factory=list)
    left_out: list = field(default_factory=list)
    verdict: pd.DataFrame | None = None
    robustness: pd.DataFrame | None = None
    gravity_runs: pd.DataFrame | None = None
    _timeseries: dict = field(default_factory=dict, repr=False)
    _commanded: dict = field(default_factory=dict, repr=False)
    _reference_keys: dict = field(default_factory=dict, repr=False)
    _as_text: dict = field(default_factory=dict, repr=False)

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

    def has_timeseries(self, run_id: str) -> bool:
        """Whether the run stored its signals."""
        return store.timeseries_path(self.results_dir, run_id).is_file()

    def commanded_axes(self, run_id: str, names) -> list[str] | None:
        """The pose axes among ``names`` that the run's reference moves more than 1e-9
        from the start (the initial pose where stored); None when neither this run nor
        any run of its config stored a timeseries with the reference.

        The reference and the initial pose follow from the run's robot, task and sim
        configs, so the runs that share them share the answer. It is read once, from
        the reference and pose columns of the first of them (this run first) that
        stored them.
        """
        names = tuple(names)
        key = (self._reference_key(run_id), names)
        if key not in self._commanded:
            self._commanded[key] = None
            sharing = [run_id] + [r for r in self.configs if r != run_id and self._reference_key(r) == key[0]]
            for rid in sharing:
                ts = self._timeseries.get(rid)
                if ts is None:
                    ts = store.load_timeseries(self.results_dir, rid,
                                               columns=[f"ref_{n}" for n in names] + [f"x_{n}" for n in names])
                if ts.empty or not all(f"ref_{n}" in ts for n in names):
                    continue
                moved = []
                for n in names:
                    ref = ts[f"ref_{n}"].to_numpy(float)
                    start = ts[f"x_{n}"].to_numpy(float)[0] if f"x_{n}" in ts else ref[0]
                    if np.nanmax(np.abs(ref - start)) > 1e-9:
                        moved.append(n)
                self._commanded[key] = moved
                break
        moved = self._commanded[key]
        return None if moved is None else list(moved)

    def _reference_key(self, run_id: str) -> str:
        """What fixes a run's reference and initial pose: its robot, task and sim configs."""
        if run_id not in self._reference_keys:
            cfg = self.configs.get(run_id)
            self._reference_keys[run_id] = ("run " + run_id if cfg is None else json.dumps(
                [cfg.get("robot"), cfg.get("task"), cfg.get("sim")], sort_keys=True, default=str))
        return self._reference_keys[run_id]

    def select(self, **criteria) -> pd.DataFrame:
        """Rows whose columns equal the given values (a list means any of them)."""
        mask = np.ones(len(self.runs), dtype=bool)
        for key, value in criteria.items():
            if value is None:
                continue
            if key not in self._as_text:
                self._as_text[key] = self.runs[key].astype(str).to_numpy()
            allowed = [str(v) for v in (value if isinstance(value, (list, tuple)) else [value])]
            mask &= np.isin(self._as_text[key], allowed)
        return self.runs[mask]


def records(frame: pd.DataFrame) -> list[dict]:
    """``frame.to_dict("records")``, the same Python values, several times faster on a wide
    frame of mixed types (pandas reads such a frame cell by cell; this reads it by column)."""
    columns = list(frame.columns)
    return [dict(zip(columns, row)) for row in zip(*(frame[c].tolist() for c in columns))]


def _pose_names(row: pd.Series) -> tuple[str, ...]:
    names = [n for n in POSITION_NAMES + ANGLE_NAMES if f"rmse_{n}" in row and pd.notna(row[f"rmse_{n}"])]
    if not names:
        from lt.robots import KINDS

        names = list(KINDS[row["robot_kind"]][0].pose_names)
    return tuple(names)


def load_report_data(results_dir, *, allow_study_only: bool = False) -> ReportData:
    """Read a results directory for a report.

    With ``allow_study_only``, a directory that holds no runs but a robustness study
    (``lt-run experiment=robustness`` writes to ``results/robustness``) gives data with
    no runs and the study's rows, for the report of that study alone.

    Raises
    ------
    NoRunsError
        When the directory does not exist, or holds no complete run (and, with
        ``allow_study_only``, no robustness study either).
    """
    path = Path(results_dir)
    if not path.is_dir():
        raise NoRunsError(f"results directory {str(path)!r} does not exist")
    runs = store.load_runs(path)
    if runs.empty:
        study = _study(path) if allow_study_only else None
        if study is not None:
            return ReportData(path, path.resolve().name, runs, {}, verdict=load_shared_table(path, "verdict"),
                              robustness=study)
        also = " and no robustness study (no robustness/*/batch_*.parquet)" if allow_study_only else ""
        raise NoRunsError(f"results directory {str(path)!r} holds no complete runs (no {store.RUNS}/*.parquet)"
                          + also)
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
    gravity_runs = None
    if "gravity" in runs.columns and runs["gravity"].nunique() > 1:
        runs["gravity"] = runs["gravity"].astype(str)
        main = "model" if (runs["gravity"] == "model").any() else runs["gravity"].mode().iloc[0]
        gravity_runs = runs.reset_index(drop=True)
        runs = runs[runs["gravity"] == main].reset_index(drop=True)
        configs = {rid: configs[rid] for rid in runs["run_id"]}
    runs["pose_names"] = [_pose_names(row) for _, row in runs.iterrows()]
    data = ReportData(path, path.resolve().name, runs, configs)
    order = {k: {v: i for i, v in enumerate(data.values(k))} for k in COMBO}
    sort_key = runs.apply(lambda r: tuple(order[k][r[k]] for k in ("robot", "task", "ctrl", "disturbance")), axis=1)
    runs = runs.assign(_order=sort_key).sort_values(["_order", "run_id"]).drop(columns="_order").reset_index(drop=True)
    missing, left_out = _grid_gaps(runs, configs, data)
    # Plain Python strings: the report reads the runs row by row and by masks, which
    # pandas does two to three times faster on object columns than on Arrow-backed ones.
    runs = runs.astype({c: object for c in runs.columns if isinstance(runs[c].dtype, pd.StringDtype)})
    return ReportData(path, path.resolve().name, runs, configs, missing, left_out,
                      load_shared_table(path, "verdict"), _study(path), gravity_runs)


#: Tables other stages write beside the runs: name -> the columns the report needs.
SHARED_TABLES = {
    "verdict": ("robot", "ctrl", "instrument", "status"),
    "robustness": ("robot", "ctrl", "task", "draw", "status", "success"),
}
#: The files of each shared table: a robustness study's batches, not its summary tables.
_SHARED_FILES = {"verdict": "*.parquet", "robustness": "batch_*.parquet"}


def _study(results_dir) -> pd.DataFrame | None:
    """The robustness study's rows (``load_shared_table``); StudyError, naming the cell,
    when a cell mixes two studies or holds a draw twice (``lt.robust.batch.check_rows``)."""
    from lt.robust.batch import check_rows

    rows = load_shared_table(results_dir, "robustness")
    try:
        return None if rows is None else check_rows(rows, Path(results_dir) / "robustness")
    except ValueError as why:
        raise StudyError(str(why)) from None


def load_shared_table(results_dir, name: str) -> pd.DataFrame | None:
    """Every ``<results_dir>/<name>/**/*.parquet`` (a robustness study: its ``batch_*.parquet``)
    as one table, or None when there is none.

    A file that cannot be read (cut short) is skipped; a table without the columns the
    report needs (``SHARED_TABLES``) raises ``ValueError`` naming the file.
    """
    folder = Path(results_dir) / name
    if not folder.is_dir():
        return None
    frames = []
    for path in sorted(folder.rglob(_SHARED_FILES[name])):
        try:
            frame = pd.read_parquet(path)
        except (OSError, ValueError):
            continue
        absent = [c for c in SHARED_TABLES[name] if c not in frame.columns]
        if absent:
            raise ValueError(f"{path}: the {name} table lacks the columns {', '.join(absent)}")
        frames.append(frame)
    if not frames:
        return None
    return pd.concat(frames, ignore_index=True)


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
