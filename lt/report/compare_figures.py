"""Figures that compare controllers and robots, in the report's units.

Per robot and task, one column of panels per disturbance:

- ``error_figure``: the tracking error against time with every controller overlaid,
  the angle error |e_angles| in mrad and, for a robot with position axes, the position
  error |e_positions| in mm, on a log scale when the errors span more than two decades.
- ``force_figure``: the largest actuator force max_i |tau_i| (N) against time, with the
  actuators' force limit drawn as a dashed line.

A controller keeps its colour in every panel, and the first panel's legend names them
all. A controller that has no run in a panel is listed in it as "not run" with the
reason (left out on purpose by a skip rule, senseless for the robot, or missing from the
data). A run that did not finish ends where it stopped, and its panel says how.
``robot_figure`` compares the robots' best beam miss only on the cases where both
finished, and its title says how many cases were left out.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import LogLocator, NullLocator

from lt.report.data import ANGLE_NAMES, POSITION_NAMES, ReportData, records
from lt.report.figures import fixed_spacing, new_figure, one_legend, stopped_note, thin_series

__all__ = ["CTRL_COLORS", "ctrl_color", "error_figure", "force_figure", "not_run_reason", "robot_figure"]

CTRL_COLORS = {"pid": "C0", "smc": "C1", "fpd": "C2", "fsmc": "C3", "ctc": "C4"}


def ctrl_color(ctrl: str, order: list[str]) -> str:
    """One colour per controller, the same in every figure."""
    if ctrl in CTRL_COLORS:
        return CTRL_COLORS[ctrl]
    extra = [c for c in order if c not in CTRL_COLORS]
    return f"C{(5 + extra.index(ctrl)) % 10}" if ctrl in extra else "0.4"


def not_run_reason(data: ReportData, combo: tuple) -> str:
    """Why a (robot, ctrl, task, disturbance) has no run: the skip rule, the robot, or missing."""
    for entry in data.left_out:
        if tuple(entry[:4]) == tuple(combo):
            text = str(entry[4])
            return "left out by the sweep's skip rule" if "skip rule" in text else text
    return "missing from the data"


def _panels(data: ReportData, robot: str, task: str, rows: int, title: str):
    runs = data.select(robot=robot, task=task)
    if runs.empty:
        return None
    dists = data.values("disturbance")
    fig = new_figure(4.0 * len(dists) + 1.2, 2.9 * rows + 0.9, title, fixed=True)
    fixed_spacing(fig, rows, len(dists))
    axes = fig.subplots(rows, len(dists), squeeze=False, sharex=True)
    return runs, dists, fig, axes


def _note_missing(ax, data: ReportData, robot: str, task: str, dist: str, present: set, column=()):
    """Name the controllers not run in a panel and why. A panel with no run at all shows
    only that: its axes, and those of the rest of its ``column``, are switched off."""
    ctrls = data.values("ctrl")
    missing = [c for c in ctrls if c not in present]
    if not missing:
        return
    by_reason: dict[str, list] = {}
    for c in missing:
        by_reason.setdefault(not_run_reason(data, (robot, c, task, dist)), []).append(c)
    text = "not run: " + "; ".join(f"{', '.join(cs)} ({why})" for why, cs in by_reason.items())
    if not present:
        for empty in (ax, *column):
            empty.set_axis_off()
        lines = ["not run"]
        for why, cs in by_reason.items():
            lines += [f"{why}:"] + [", ".join(cs[k:k + 4]) for k in range(0, len(cs), 4)]
        ax.text(0.5, 0.5, "\n".join(lines), transform=ax.transAxes, ha="center", va="center", fontsize=8,
                color="#8a5a00")
    else:
        ax.text(0.01, 0.01, text, transform=ax.transAxes, ha="left", va="bottom", fontsize=6.5, color="#8a5a00")


def _scale(ax, values: list[np.ndarray]):
    """Log scale when the errors span more than two decades; the bottom at their 0.5th percentile."""
    finite = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in values]) if values else np.zeros(0)
    if finite.size and np.nanpercentile(finite, 99) / max(np.nanpercentile(finite, 1), 1e-12) > 100:
        ax.set_yscale("log")
        ax.set_ylim(bottom=float(np.nanpercentile(finite, 0.5)) / 2)
        # Decades only: minor ticks on a log axis cost a third of the figure's drawing time.
        ax.yaxis.set_major_locator(LogLocator(numticks=7))
        ax.yaxis.set_minor_locator(NullLocator())


def _transient(ax, data: ReportData, rid: str):
    t0 = float((data.configs.get(rid, {}).get("metrics") or {}).get("transient_s", math.nan))
    if math.isfinite(t0):
        ax.axvline(t0, color="0.6", ls=":", lw=0.8)


def error_figure(data: ReportData, robot: str, task: str) -> object | None:
    """Tracking error against time, every controller overlaid (mrad; mm for positions)."""
    runs = data.select(robot=robot, task=task)
    if runs.empty:
        return None
    has_pos = any("x" in names for names in runs["pose_names"])
    groups = [("angles", ANGLE_NAMES, 1e3, "|angle error| (mrad)")]
    if has_pos:
        groups.append(("positions", POSITION_NAMES, 1e3, "|position error| (mm)"))
    _, dists, fig, axes = _panels(data, robot, task, len(groups),
                                  f"{robot}, {task}: tracking error, all controllers (dotted: end of the transient)")
    order = data.values("ctrl")
    for j, dist in enumerate(dists):
        present = set()
        values = {g[0]: [] for g in groups}
        rows = records(runs[runs["disturbance"] == dist])
        for row in rows:
            present.add(row["ctrl"])
            ts = data.timeseries(row["run_id"])
            if ts.empty:
                continue
            for i, (name, axes_names, scale, _) in enumerate(groups):
                cols = [n for n in axes_names if f"x_{n}" in ts and f"ref_{n}" in ts]
                if not cols:
                    continue
                err = np.sqrt(sum((ts[f"ref_{n}"].to_numpy(float) - ts[f"x_{n}"].to_numpy(float)) ** 2
                                  for n in cols)) * scale
                t, e = thin_series(ts["t"].to_numpy(float), err)
                axes[i, j].plot(t, np.clip(e, 1e-9, None), lw=0.9, color=ctrl_color(row["ctrl"], order),
                                label=row["ctrl"])
                values[name].append(e)
            _transient(axes[0, j], data, row["run_id"])
        for i, (name, _, _, ylabel) in enumerate(groups):
            ax = axes[i, j]
            _scale(ax, values[name])
            ax.set_ylabel(ylabel, fontsize=8)
            ax.set_title(f"disturbance {dist}" if i == 0 else "", fontsize=9)
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
        stopped_note(axes[0, j], rows)
        _note_missing(axes[-1, j], data, robot, task, dist, present, axes[:-1, j])
        axes[-1, j].set_xlabel("t (s)")
        for i in range(len(groups) - 1):
            axes[i, j].set_xlabel("t (s)", fontsize=7)
    one_legend(axes, fontsize=6.5, loc="upper right")
    return fig


def force_figure(data: ReportData, robot: str, task: str) -> object | None:
    """The largest actuator force against time per controller, with the force limit."""
    runs = data.select(robot=robot, task=task)
    if runs.empty:
        return None
    _, dists, fig, axes = _panels(data, robot, task, 1,
                                  f"{robot}, {task}: largest actuator force against its limit (dashed)")
    order = data.values("ctrl")
    for j, dist in enumerate(dists):
        ax = axes[0, j]
        present = set()
        limits = set()
        rows = records(runs[runs["disturbance"] == dist])
        for row in rows:
            present.add(row["ctrl"])
            limit = (data.configs.get(row["run_id"], {}).get("robot") or {}).get("force_limit")
            if limit is not None:
                limits.add(float(np.max(limit)))
            ts = data.timeseries(row["run_id"])
            cols = [c for c in ts.columns if c.startswith("tau_")]
            if ts.empty or not cols:
                continue
            peak = np.max(np.abs(ts[cols].to_numpy(float)), axis=1)
            t, f = thin_series(ts["t"].to_numpy(float), peak)
            ax.plot(t, f, lw=0.9, color=ctrl_color(row["ctrl"], order), label=row["ctrl"])
        for limit in sorted(limits):
            ax.axhline(limit, color="k", ls="--", lw=1.0, label=f"force limit {limit:g} N")
        ax.set_ylabel("max |tau_i| over actuators (N)", fontsize=8)
        ax.set_xlabel("t (s)")
        ax.set_title(f"disturbance {dist}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
        stopped_note(ax, rows)
        _note_missing(ax, data, robot, task, dist, present)
    one_legend(axes, fontsize=6.5, loc="upper right")
    return fig


def robot_figure(rvr: dict) -> object | None:
    """Each robot's best RMS beam miss per case, only where both robots finished
    (``rvr``: ``lt.report.answer.robot_vs_robot`` of the scored runs)."""
    if not rvr["cases"]:
        return None
    both = rvr["both"]
    robots = list(dict.fromkeys(r for _, _, per in rvr["cases"] for r in per))
    fig = new_figure(max(6.0, 1.3 * max(len(both), 1) + 2.5), 4.2,
                     f"Robot against robot: {len(both)} cases where both finished "
                     f"({rvr['not_both']} left out: one robot had no finished run)")
    ax = fig.subplots()
    width = 0.8 / max(len(robots), 1)
    for k, robot in enumerate(robots):
        xs = [i + (k - (len(robots) - 1) / 2) * width for i in range(len(both))]
        ax.bar(xs, [per[robot] for _, _, per in both], width=width, label=robot, color=f"C{k}")
    ax.set_xticks(range(len(both)))
    ax.set_xticklabels([f"{task}\n{dist}" for task, dist, _ in both], fontsize=7)
    if both:
        vals = np.array([v for _, _, per in both for v in per.values()], float)
        if vals.min() > 0 and vals.max() / vals.min() > 30:
            ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no case where both robots finished", transform=ax.transAxes, ha="center")
    ax.set_xlabel("task and disturbance")
    ax.set_ylabel("best controller's RMS beam miss (mm)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig

