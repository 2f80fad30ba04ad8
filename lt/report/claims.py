"""The paper's claims (``conf/claims.yaml``) checked against the runs.

Each claim selects runs (robot, task, controller(s), optionally disturbance) and states
an expectation in a small fixed vocabulary; nothing in the file is evaluated as code.

Expectations
------------
``fails: {metric: M, above: X}``
    Every selected run did not finish (status other than "ok"), or its metric M is
    above X. Without ``metric`` only the status counts.
``tracks_after: {metric: M, max: X}``
    Every selected run finished and its metric M is at most X.
``settles_within: {metric: M, max_s: T1, min_s: T0}``
    Every selected run finished and settled (M, a ``settling_time_<axis>``, is finite)
    at a time in [T0, T1] s (``min_s`` defaults to 0).
``ranks: {order: [c1, c2, ...], among: [...], top: bool}``
    Over the groups (robot, task, disturbance) of the selection, each controller's
    mean rank by the report's score (``lt.report.tables``), ranked among the
    controllers ``among`` (default: all in the data). The listed controllers come in
    this order of mean rank; with ``top: true`` they are also the best ones, c1 first.
``compares: {metric: M, lower: {selector}, higher: {selector}, how: median|best}``
    The median (or best) of M over the finished runs selected by ``lower`` is below
    that over ``higher``. A selector's keys (robot, ctrl, task, disturbance) replace
    the claim's own. A side without finished runs counts as worse than any finished
    side. M may be ``score``.
``all_of: [expectation, ...]``
    Every part agrees; one that disagrees makes the claim disagree.
``qualitative: {reason: text}``
    Beyond our metrics: always "not comparable", with the reason.

Verdicts: "agree", "disagree" or "not comparable" (no selected run in the data, a
qualitative claim, or a task whose reference leaves the robot's workspace: no real
mechanism could run it, so the runs say nothing about the paper's words), each with a
one-line reason. The numbers are stated once, in the "measured" text, in the report's
units (``metric_unit``: mrad for angles, mm for positions and the beam miss, s, %). A claim's ``unchecked`` text names the
parts of the paper's words that the expectation does not test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from lt.config import conf_dir
from lt.report.data import records
from lt.report.document import fmt

__all__ = [
    "AGREE",
    "DISAGREE",
    "KINDS",
    "NOT_COMPARABLE",
    "Claim",
    "ClaimResult",
    "evaluate_claim",
    "evaluate_claims",
    "headline",
    "load_claims",
    "metric_unit",
]

AGREE, DISAGREE, NOT_COMPARABLE = "agree", "disagree", "not comparable"
KINDS = ("fails", "tracks_after", "settles_within", "ranks", "compares", "all_of", "qualitative")
_SELECT = ("robot", "ctrl", "task", "disturbance")


@dataclass(frozen=True)
class Claim:
    """One row of the paper's claims table.

    Attributes
    ----------
    id : str
    robot, task, ctrl : tuple of str
        The runs the claim is about ("any" task means every task in the data).
    disturbance : tuple of str or None
        None: every disturbance in the data.
    paper : str
        The paper's words, verbatim from the notes.
    expect : dict
        One expectation of the vocabulary (module docstring).
    unchecked : str
    labels : dict
        The claim's robot, task and controller as the notes write them.
    """

    id: str
    robot: tuple
    task: tuple
    ctrl: tuple
    disturbance: tuple | None
    paper: str
    expect: dict
    unchecked: str = ""
    labels: tuple = ()

    def __post_init__(self):
        _validate(self.expect, f"claim {self.id!r}: expect")


@dataclass(frozen=True)
class ClaimResult:
    """A claim's verdict on the printed task and, when it has one, on its in-workspace variant.

    ``measured`` holds the numbers (report units) and ``reason`` the rule applied to them;
    the ``scaled_*`` fields are the same for the variant ("" when there is none).
    ``outside_workspace`` is True when the printed task's reference leaves the workspace.
    """

    claim: Claim
    verdict: str
    measured: str
    reason: str
    scaled_verdict: str = ""
    scaled_measured: str = ""
    scaled_reason: str = ""
    outside_workspace: bool = False


_ANGLE_WORDS = ("omega", "phi", "psi", "angles")
_POSITION_SUFFIX = ("_x", "_y", "_z")


def metric_unit(metric: str) -> tuple[float, str]:
    """(scale, unit) that turn a runs-table metric (SI) into the report's units.

    Angles (rad) become mrad, positions (m) mm; times stay in s, the beam miss in mm.
    ``score`` is rad or m by task kind, so it becomes "mrad or mm".
    """
    if metric.startswith(("settling_time", "stop_time", "infeasible_time")) or metric.endswith("_s"):
        return 1.0, "s"
    if metric.endswith("_mm"):
        return 1.0, "mm"
    if metric.startswith("overshoot"):
        return 1.0, "%"
    if metric == "score":
        return 1e3, "mrad or mm"
    if metric.startswith(("rmse", "max_error", "iae")):
        if any(w in metric for w in _ANGLE_WORDS):
            return 1e3, "mrad" if not metric.startswith("iae") else "mrad s"
        if "positions" in metric or metric.endswith(_POSITION_SUFFIX):
            return 1e3, "mm" if not metric.startswith("iae") else "mm s"
    if metric.startswith("tau"):
        return 1.0, "N"
    if metric == "rtf":
        return 1.0, "x real time"
    return 1.0, ""


def _shown(metric: str, value: float) -> str:
    scale, unit = metric_unit(metric)
    return f"{fmt(value * scale)} {unit}".rstrip()


def _tuple(value) -> tuple:
    if value is None:
        return ()
    return tuple(str(v) for v in (value if isinstance(value, (list, tuple)) else [value]))


def _validate(expect, where: str) -> None:
    if not isinstance(expect, dict) or len(expect) != 1:
        raise ValueError(f"{where}: needs exactly one of {', '.join(KINDS)}, got {expect!r}")
    (kind, args), = expect.items()
    if kind not in KINDS:
        raise ValueError(f"{where}: unknown expectation {kind!r}; known: {', '.join(KINDS)}")
    if kind == "all_of":
        if not isinstance(args, list) or not args:
            raise ValueError(f"{where}.all_of: needs a non-empty list")
        for k, part in enumerate(args):
            _validate(part, f"{where}.all_of[{k}]")
        return
    if not isinstance(args, dict):
        raise ValueError(f"{where}.{kind}: needs a mapping, got {args!r}")
    required = {"tracks_after": ("metric", "max"), "settles_within": ("metric", "max_s"), "ranks": ("order",),
                "compares": ("metric", "lower", "higher"), "qualitative": ("reason",)}.get(kind, ())
    for key in required:
        if key not in args:
            raise ValueError(f"{where}.{kind}: missing {key!r}")
    if kind == "fails" and ("metric" in args) != ("above" in args):
        raise ValueError(f"{where}.fails: give both 'metric' and 'above', or neither")


def load_claims(path=None) -> tuple[list[Claim], dict]:
    """The claims and the scaled-task map from ``conf/claims.yaml`` (or ``path``)."""
    path = Path(path) if path is not None else conf_dir() / "claims.yaml"
    doc = yaml.safe_load(path.read_text())
    if not isinstance(doc, dict) or not isinstance(doc.get("claims"), list):
        raise ValueError(f"{path}: needs a 'claims' list")
    claims = []
    for k, entry in enumerate(doc["claims"]):
        for key in ("id", "robot", "task", "ctrl", "paper", "expect"):
            if key not in entry:
                raise ValueError(f"{path}: claim {k} has no {key!r}")
        claims.append(Claim(str(entry["id"]), _tuple(entry["robot"]), _tuple(entry["task"]), _tuple(entry["ctrl"]),
                            _tuple(entry["disturbance"]) if entry.get("disturbance") else None,
                            str(entry["paper"]), dict(entry["expect"]), str(entry.get("unchecked", "")),
                            tuple((entry.get("as_written") or {}).items())))
    return claims, dict(doc.get("scaled_variants") or {})


def _select(scored: pd.DataFrame, robot, task, ctrl, disturbance) -> pd.DataFrame:
    mask = np.ones(len(scored), dtype=bool)
    for col, values in (("robot", robot), ("task", task), ("ctrl", ctrl), ("disturbance", disturbance)):
        if values and "any" not in values:
            mask &= scored[col].isin(values).to_numpy()
    return scored[mask]


def _value(row, metric: str) -> float:
    try:
        v = float(row.get(metric, math.nan))
    except (TypeError, ValueError):
        return math.nan
    return v


def _label(row) -> str:
    return f"{row['robot']}/{row['ctrl']}/{row['task']}/{row['disturbance']}"


def _short(row, varying: list) -> str:
    """The run's label from the ``varying`` parts (those the selected runs do not share)."""
    return "/".join(str(row[k]) for k in varying) or _label(row)


def _per_run(runs: pd.DataFrame, kind: str, args: dict) -> tuple[str, str, str]:
    """(verdict, measured, reason) of an expectation that every selected run must meet."""
    if runs.empty:
        return NOT_COMPARABLE, "-", "no run in the data matches the claim"
    verdicts, measured, failing = [], [], []
    metric = args.get("metric")
    varying = [k for k in _SELECT if runs[k].nunique() > 1]
    for row in records(runs):
        v = _value(row, metric) if metric else math.nan
        ok = row["status"] == "ok"
        name = _short(row, varying)
        if not ok:
            shown = f"{name} {row['status']} at {fmt(row.get('stop_time'))} s"
        elif metric and kind == "settles_within" and not math.isfinite(v):
            shown = f"{name} never settles"
        elif metric:
            shown = f"{name} {fmt(v * metric_unit(metric)[0])}"
        else:
            shown = f"{name} ok"
        if kind == "fails":
            agree = (not ok) or (metric is not None and not (v <= float(args["above"])))
        elif kind == "tracks_after":
            agree = ok and v <= float(args["max"])
        else:  # settles_within
            agree = ok and float(args.get("min_s", 0.0)) <= v <= float(args["max_s"])
        verdicts.append(agree)
        measured.append(shown)
        if not agree:
            failing.append(name)
    # With no run finished the listing is the runs' statuses, the same for every metric of
    # the claim: unlabelled, so that a claim's cell states them once.
    finished = bool((runs["status"] == "ok").any())
    what = f"{metric} ({metric_unit(metric)[1]})" if metric and finished else ""
    if kind == "fails":
        rule = (f"expected failure or {metric} > {_shown(metric, float(args['above']))}" if metric
                else "expected status other than ok")
    elif kind == "tracks_after":
        rule = f"expected finished with {metric} <= {_shown(metric, float(args['max']))}"
    else:
        rule = f"expected settling in [{args.get('min_s', 0.0)}, {args['max_s']}] s on {metric}"
    listing = (f"{what}: " if what else "") + "; ".join(measured)
    if all(verdicts):
        return AGREE, listing, f"{rule}: all {len(verdicts)} runs do"
    return DISAGREE, listing, f"{rule}: {len(failing)} of {len(verdicts)} do not ({', '.join(failing)})"


def _mean_ranks(runs: pd.DataFrame, among: tuple) -> dict:
    from lt.report.tables import ranked

    ranks: dict[str, list] = {}
    for _, group in runs.groupby(["robot", "task", "disturbance"], sort=False):
        group = group[group["ctrl"].isin(among)] if among else group
        for k, ctrl in enumerate(ranked(group)["ctrl"], start=1):
            ranks.setdefault(ctrl, []).append(k)
    return {c: float(np.mean(v)) for c, v in ranks.items()}


def _ranks(runs: pd.DataFrame, args: dict) -> tuple[str, str, str]:
    order = _tuple(args["order"])
    among = _tuple(args.get("among"))
    mean = _mean_ranks(runs, among)
    if not mean:
        return NOT_COMPARABLE, "-", "no run in the data matches the claim"
    absent = [c for c in order if c not in mean]
    listing = ", ".join(f"{c} {mean[c]:.2f}" for c in sorted(mean, key=lambda c: (mean[c], c)))
    measured = f"mean rank over {runs.groupby(['robot', 'task', 'disturbance']).ngroups} groups: {listing}"
    if absent:
        return NOT_COMPARABLE, measured, f"no runs of {', '.join(absent)}"
    values = [mean[c] for c in order]
    in_order = all(a < b for a, b in zip(values, values[1:]))
    if args.get("top"):
        best = sorted(mean, key=lambda c: (mean[c], c))[: len(order)]
        others = [mean[c] for c in mean if c not in order]
        in_order = in_order and (not others or values[-1] < min(others))
        rule = f"expected {' then '.join(order)} at the top"
        got = f"top {len(order)} {', '.join(best)}"
    else:
        rule = f"expected the order {' > '.join(order)}"
        got = "order " + " > ".join(sorted(order, key=lambda c: (mean[c], c)))
    return (AGREE if in_order else DISAGREE), measured, f"{rule}; measured {got}"


def _aggregate(side: pd.DataFrame, metric: str, how: str) -> float:
    ok = side[side["status"] == "ok"]
    vals = np.array([_value(r, metric) for r in records(ok)], float)
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return math.nan
    return float(np.min(vals) if how == "best" else np.median(vals))


def _compares(scored: pd.DataFrame, base: dict, args: dict) -> tuple[str, str, str]:
    metric, how = str(args["metric"]), str(args.get("how", "median"))
    sides = []
    for key in ("lower", "higher"):
        sel = dict(base)
        sel.update({k: _tuple(v) for k, v in (args[key] or {}).items() if k in _SELECT})
        sides.append((sel, _select(scored, sel["robot"], sel["task"], sel["ctrl"], sel["disturbance"])))
    (sel_lo, lo), (sel_hi, hi) = sides
    if lo.empty or hi.empty:
        return NOT_COMPARABLE, "-", "no runs for one side of the comparison"
    a, b = _aggregate(lo, metric, how), _aggregate(hi, metric, how)

    def name(sel, other):
        diff = [f"{k}={','.join(sel[k])}" for k in _SELECT if sel[k] != other[k]]
        return " ".join(diff) or "selection"

    la, lb = name(sel_lo, sel_hi), name(sel_hi, sel_lo)
    measured = (f"{how} {metric}: {la} {_shown(metric, a)} ({int((lo.status == 'ok').sum())}/{len(lo)} finished), "
                f"{lb} {_shown(metric, b)} ({int((hi.status == 'ok').sum())}/{len(hi)} finished)")
    rule = f"expected {la} below {lb}"
    if math.isnan(a) and math.isnan(b):
        return NOT_COMPARABLE, measured, f"{rule}: no finished run on either side"
    if math.isnan(b) or (not math.isnan(a) and a < b):
        note = " (no finished run on the other side)" if math.isnan(b) else ""
        return AGREE, measured, f"{rule}: it is{note}"
    return DISAGREE, measured, f"{rule}: it is not"


def _evaluate(expect: dict, scored: pd.DataFrame, base: dict) -> tuple[str, str, str]:
    (kind, args), = expect.items()
    runs = _select(scored, base["robot"], base["task"], base["ctrl"], base["disturbance"])
    if kind == "qualitative":
        return NOT_COMPARABLE, "-", f"qualitative: {args['reason']}"
    if kind in ("fails", "tracks_after", "settles_within"):
        return _per_run(runs, kind, args)
    if kind == "ranks":
        return _ranks(runs, args)
    if kind == "compares":
        return _compares(scored, base, args)
    parts = [_evaluate(p, scored, base) for p in args]
    verdicts = [p[0] for p in parts]
    verdict = DISAGREE if DISAGREE in verdicts else NOT_COMPARABLE if NOT_COMPARABLE in verdicts else AGREE
    measured = " | ".join(dict.fromkeys(p[1] for p in parts if p[1] != "-")) or "-"
    return verdict, measured, " | ".join(f"{p[0]}: {p[2]}" for p in parts)


def _outside_workspace(scored: pd.DataFrame, base: dict) -> str:
    """Why the selected task leaves the workspace ("" when it does not): the first run
    whose reference failed the feasibility check, or that stopped at a physical limit."""
    runs = _select(scored, base["robot"], base["task"], base["ctrl"], base["disturbance"])
    reasons = []
    for row in records(runs):
        feasible = row.get("feasible")
        if row.get("status") == "limit":
            check = str(row.get("limit_check") or "") or "a physical limit"
            if str(row.get("limit_source") or "") == "robot":
                check = f"{check}, on the robot's pose"
            reasons.append((row["robot"], row["task"], float(row.get("stop_time", math.nan)), check))
        elif feasible is not None and not pd.isna(feasible) and not bool(feasible):
            reasons.append((row["robot"], row["task"], float(row.get("infeasible_time", math.nan)),
                            str(row.get("infeasible_check") or "the workspace check")))
    if not reasons:
        return ""
    first = {}
    for robot, task, t, check in reasons:
        key = (robot, task)
        if key not in first or (math.isfinite(t) and not t >= first[key][0]):
            first[key] = (t, check)
    return "; ".join(f"{robot} {task}: the reference leaves the workspace at t = {fmt(t)} s ({check})"
                     for (robot, task), (t, check) in first.items())


def evaluate_claim(claim: Claim, scored: pd.DataFrame, task_map: dict | None = None) -> ClaimResult:
    """The verdict of one claim on the scored runs (``lt.report.tables.with_scores``).

    The printed task's verdict is "not comparable" when its reference leaves the
    workspace (a failed feasibility check, or a run stopped with status ``limit``).
    With ``task_map`` (printed task -> its in-workspace variant) the claim is also
    checked on the variant, reported separately: that is the verdict that can decide it.
    """
    def base(tasks):
        return {"robot": claim.robot, "task": tasks, "ctrl": claim.ctrl, "disturbance": claim.disturbance or ()}

    verdict, measured, reason = _evaluate(claim.expect, scored, base(claim.task))
    outside = _outside_workspace(scored, base(claim.task)) if verdict != NOT_COMPARABLE or measured != "-" else ""
    if outside:
        verdict, reason = NOT_COMPARABLE, f"not comparable: {outside}"
    if claim.unchecked:
        reason = f"{reason}. Not checked: {claim.unchecked}"
    scaled = ("", "", "")
    if task_map:
        mapped = tuple(task_map.get(t, t) for t in claim.task)
        if mapped != claim.task:
            v, m, r = _evaluate(claim.expect, scored, base(mapped))
            scaled = (v, m, f"on {', '.join(mapped)}: {r}")
    return ClaimResult(claim, verdict, measured, reason, *scaled, outside_workspace=bool(outside))


def evaluate_claims(scored: pd.DataFrame, path=None) -> list[ClaimResult]:
    """Every claim of ``conf/claims.yaml`` (or ``path``) against the scored runs."""
    claims, task_map = load_claims(path)
    return [evaluate_claim(c, scored, task_map) for c in claims]


def headline(results: list[ClaimResult]) -> str:
    """Both counts in one sentence: the tasks as printed, and their in-workspace variants."""
    def counts(verdicts):
        return ", ".join(f"{sum(v == k for v in verdicts)} {k}" for k in (AGREE, DISAGREE, NOT_COMPARABLE))

    printed = [r.verdict for r in results]
    outside = sum(r.outside_workspace for r in results)
    variant = [r.scaled_verdict for r in results if r.scaled_verdict]
    text = (f"{len(results)} claims. On the tasks as printed: {counts(printed)}"
            + (f" ({outside} because the printed reference leaves the workspace)" if outside else "") + ".")
    if variant:
        text += (f" On the in-workspace variants ({len(variant)} claims have one): {counts(variant)}.")
    else:
        text += " No claim has an in-workspace variant in the data."
    return text
