"""CI thresholds: bounds on the metrics of named runs (``lt-check``).

A thresholds file (``conf/thresholds.yaml``) holds a list ``thresholds`` of entries::

    - name: 3sps SMC regulation settles          # shown in the table
      select: {robot: 3sps, ctrl: smc, task: regulation, disturbance: none}
      status: ok                                 # expected status (or a list of them)
      max: {settling_time_phi: 15.0}             # metric <= bound
      min: {rtf: 5.0}                            # metric >= bound

Every run matching ``select`` must meet every bound; a NaN metric fails a bound. An
entry that matches no run fails with "missing". Nothing is evaluated as code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import yaml

__all__ = ["CheckRow", "Threshold", "check_runs", "load_thresholds"]

_SELECT = ("robot", "ctrl", "task", "disturbance")


@dataclass(frozen=True)
class Threshold:
    name: str
    select: tuple
    status: tuple = ()
    max: tuple = ()
    min: tuple = ()

    def __post_init__(self):
        for key, _ in self.select:
            if key not in _SELECT:
                raise ValueError(f"threshold {self.name!r}: select key {key!r} is not one of {', '.join(_SELECT)}")
        if not (self.status or self.max or self.min):
            raise ValueError(f"threshold {self.name!r}: needs at least one of status, max, min")
        for kind, bounds in (("max", self.max), ("min", self.min)):
            for metric, bound in bounds:
                if not isinstance(bound, (int, float)) or isinstance(bound, bool) or not math.isfinite(bound):
                    raise ValueError(f"threshold {self.name!r}: {kind}.{metric} must be a finite number, got {bound!r}")


@dataclass(frozen=True)
class CheckRow:
    """One check of one run: what was required, what was measured, and whether it passed."""

    name: str
    run: str
    check: str
    measured: str
    passed: bool


def _tuple(value) -> tuple:
    return tuple(str(v) for v in (value if isinstance(value, (list, tuple)) else [value]))


def load_thresholds(path) -> list[Threshold]:
    """The entries of a thresholds file; ValueError naming the entry for a bad one."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"thresholds file {str(path)!r} does not exist")
    doc = yaml.safe_load(path.read_text())
    if not isinstance(doc, dict) or not isinstance(doc.get("thresholds"), list):
        raise ValueError(f"{path}: needs a 'thresholds' list")
    out = []
    for k, e in enumerate(doc["thresholds"]):
        if not isinstance(e, dict) or "select" not in e:
            raise ValueError(f"{path}: threshold {k} needs a 'select' mapping")
        name = str(e.get("name", f"threshold {k}"))
        out.append(Threshold(name, tuple((key, _tuple(v)) for key, v in dict(e["select"]).items()),
                             _tuple(e["status"]) if "status" in e else (),
                             tuple(dict(e.get("max") or {}).items()), tuple(dict(e.get("min") or {}).items())))
    return out


def _fmt(v) -> str:
    try:
        return f"{float(v):.4g}"
    except (TypeError, ValueError):
        return str(v)


def check_runs(runs: pd.DataFrame, thresholds: list[Threshold]) -> list[CheckRow]:
    """Every threshold against the runs; one row per run and bound (or one "missing" row)."""
    rows = []
    for th in thresholds:
        mask = pd.Series(True, index=runs.index)
        for key, values in th.select:
            mask &= runs[key].astype(str).isin(values)
        matched = runs[mask]
        selector = " ".join(f"{k}={','.join(v)}" for k, v in th.select)
        if matched.empty:
            rows.append(CheckRow(th.name, selector, "run present", "missing: no run matches", False))
            continue
        for r in matched.to_dict("records"):
            label = f"{r['robot']}/{r['ctrl']}/{r['task']}/{r['disturbance']} {str(r['run_id'])[:8]}"
            if th.status:
                rows.append(CheckRow(th.name, label, f"status in {','.join(th.status)}", str(r["status"]),
                                     str(r["status"]) in th.status))
            for kind, bounds in (("<=", th.max), (">=", th.min)):
                for metric, bound in bounds:
                    if metric not in r:
                        rows.append(CheckRow(th.name, label, f"{metric} {kind} {bound}", "no such metric", False))
                        continue
                    try:
                        v = float(r[metric])
                    except (TypeError, ValueError):
                        v = math.nan
                    ok = (v <= bound) if kind == "<=" else (v >= bound)
                    rows.append(CheckRow(th.name, label, f"{metric} {kind} {bound}", _fmt(v), bool(ok)))
    return rows
