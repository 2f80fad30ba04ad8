"""The report's robustness section: success over the uncertain worlds of ``experiment=robustness``.

The rows are the study's batches found under the results directory (``ReportData.robustness``,
one row per draw, ``lt.robust.batch``). The section holds the success rate of every robot
x controller with its Clopper-Pearson 95 % interval and the percentiles of the time in
lock, the error and the beam miss over the draws that finished (``lt.robust.stats``),
a paragraph of what the study found, then four figures: finished, held lock and the time
in lock against the draw's uncertainty level; two maps over mass mismatch x disturbance
amplitude, of the success rate and of the median time in lock; and the partial rank
correlation of the time in lock with every drawn parameter.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from lt.report.compare_figures import ctrl_color
from lt.report.data import ReportData
from lt.report.document import Paragraph, Table, fmt, num_cell, text_cell
from lt.report.figures import new_figure
from lt.robust import stats
from lt.robust.summary import PERCENTILE_COLUMNS, PERCENTILES

__all__ = ["robustness_blocks", "degradation_figure", "map_figure", "lock_map_figure", "sensitivity_figure",
           "limiting_parameters", "incomplete", "FIGURES", "LEVEL_EDGES", "MASS_EDGES", "AMPLITUDE_EDGES",
           "PARAMETER_LABELS", "SIGNIFICANCE"]

#: The bins of the uncertainty level in the degradation figure.
LEVEL_EDGES = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
#: A floor vibration below this fraction of its nominal amplitude counts as calm in the section's findings.
CALM_AMPLITUDE = 0.5
#: The cells of the maps: the mass and the vibration amplitude, x nominal (the default ranges).
MASS_EDGES, AMPLITUDE_EDGES = stats.MASS_EDGES, stats.AMPLITUDE_EDGES

#: The section's figures: (builder, caption, name).
FIGURES = (
    ("degradation_figure", "Against the draw's uncertainty level (0: the nominal world, 1: every parameter anywhere "
                           "in its range), per controller, in bins of 0.2: the share of draws that finished (top) and "
                           "that held lock (middle), with Clopper-Pearson 95 % intervals, and over the draws that "
                           "finished the median time in lock after the transient with its quartiles (bottom).",
     "robustness-degradation"),
    ("map_figure", "Success rate over the platform's mass mismatch (x nominal) and the floor vibration's amplitude "
                   "(x nominal), one panel per robot x controller; each cell gives its rate (%) and its number of "
                   "draws.", "robustness-map"),
    ("lock_map_figure", "The median time in lock after the transient over the same cells, of the draws that "
                        "finished; each cell gives the median (%) and its number of draws.", "robustness-lock-map"),
    ("sensitivity_figure", "Which uncertainty the time in lock depends on: the partial rank correlation of the "
                           "time in lock after the transient with each drawn parameter, over the draws that "
                           "finished, per robot x controller (negative: more of the parameter, less time in lock). "
                           "Partial, because every parameter moves further from nominal with the draw's "
                           "uncertainty level: a plain correlation would credit each one with the others' effect. "
                           "It measures a monotone dependence (an effect that grows on both sides of nominal can "
                           "show as none), and over the finished draws only, so a parameter that makes draws "
                           "diverge is under-credited; values within about 2/sqrt(n) of 0 are noise.",
     "robustness-sensitivity"),
)

#: What each drawn parameter is, for the figures and the findings.
PARAMETER_LABELS = {
    "mass_scale": "platform mass", "inertia_scale": "platform inertia", "com_offset_mm": "centre-of-mass offset",
    "leg_inertia_scale": "leg inertia", "geometry_mm": "link-length error", "noise_scale": "encoder noise",
    "dist_amp_scale": "vibration amplitude", "dist_freq_hz": "vibration frequency",
    "x0_error_mrad": "initial pose error",
}


def _cells(rows: pd.DataFrame) -> list[tuple[str, str]]:
    return sorted({(str(r), str(c)) for r, c in zip(rows["robot"], rows["ctrl"])})


def _listing(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _drawn(rows: pd.DataFrame) -> str:
    """What the draws vary (the ``p_`` columns that vary), and the parameters a robot's
    rows leave out as NaN because they change nothing in its worlds."""
    columns = [c for c in rows.columns if c.startswith("p_")]
    varying = [c for c in columns if rows[c].nunique() > 1]
    if not varying:
        return "Each draw is an uncertain world"
    labels = [PARAMETER_LABELS.get(c.removeprefix("p_"), c.removeprefix("p_")) for c in varying]
    text = f"Each draw is an uncertain world ({_listing(labels)})"
    left_out = []
    for robot, sub in rows.groupby("robot", sort=True):
        absent = [PARAMETER_LABELS.get(c.removeprefix("p_"), c) for c in varying if sub[c].isna().all()]
        if absent:
            left_out.append(f"{_listing(absent)} for the {robot}")
    if left_out:
        text += f"; left out where it changes nothing: {'; '.join(left_out)}"
    return text


def _study_sentence(rows: pd.DataFrame) -> str:
    per_cell = rows.groupby(["robot", "ctrl"]).size()
    task = ", ".join(sorted(set(rows["task"].astype(str))))
    text = (f"{len(rows)} draws in {len(per_cell)} robot x controller cells ({per_cell.min()}-{per_cell.max()} "
            f"each) on {task}. {_drawn(rows)}. The controller keeps the nominal robot it was tuned for, and the "
            "welding arm's path, so the target's, stays the nominal one (shaken by the nominal floor vibration); "
            "every cell meets the same worlds. A draw succeeds when it finishes and holds lock")
    criteria = rows[["lock_radius_mm", "lock_fraction_required"]].drop_duplicates() \
        if {"lock_radius_mm", "lock_fraction_required"} <= set(rows.columns) else pd.DataFrame()
    if len(criteria) == 1:
        radius, fraction = criteria.iloc[0]
        text += (f": the beam misses its target by at most {fmt(radius)} mm for at least {fmt(100 * fraction)} % "
                 "of the time after the transient")
    return text + " (the appendix defines success)."


def incomplete(rows: pd.DataFrame) -> str:
    """A warning naming the cells that hold fewer draws than their study has
    (``study_draws``: a study stopped before its end, or a sweep over some of its
    batches); empty when every cell is complete or the rows do not say.

    A study sweeps every robot with every controller, so a robot x controller with no
    rows at all, while that robot and that controller both have rows in other cells
    (every job of the cell failed, say), is named too, as holding none of its draws."""
    if "study_draws" not in rows.columns:
        return ""
    cells = rows.groupby(["robot", "ctrl"]).agg(have=("draw", "size"), want=("study_draws", "max"))
    grid = pd.MultiIndex.from_product([sorted(rows["robot"].unique()), sorted(rows["ctrl"].unique())],
                                      names=["robot", "ctrl"])
    absent = grid.difference(cells.index)
    if len(absent):
        empty = pd.DataFrame({"have": 0, "want": int(cells["want"].max())}, index=absent)
        cells = pd.concat([cells, empty]).sort_index()
    short = cells[cells["have"] < cells["want"]]
    if short.empty:
        return ""
    listed = "; ".join(f"{robot} {ctrl}: {int(r.have)} of {int(r.want)}" for (robot, ctrl), r in short.iterrows())
    return (f"The study is incomplete: {len(short)} of its {len(cells)} cells hold fewer draws than it has ({listed}). "
            "Every number below is over the draws that exist. The study's lt-run command run again, without a "
            "robustness.batch override, simulates only the missing batches.")


def _findings(rows: pd.DataFrame) -> str:
    """What the study found, in words: the best cell, whether the worlds nearest nominal
    hold lock, which drawn parameter the time in lock depends on most, and how many
    successes had a calm floor."""
    rates = stats.success_rates(rows).sort_values(["rate", "robot", "ctrl"], ascending=[False, True, True])
    best = rates.iloc[0]
    if best["successes"] == 0:
        text = (f"No draw of any cell succeeded; the cells' 95 % intervals reach up to "
                f"{fmt(100 * rates['ci_high'].max())} %.")
    else:
        tied = rates[rates["rate"] == best["rate"]].sort_values(["ci_low", "robot", "ctrl"],
                                                                ascending=[False, True, True])
        cells = [f"{r['robot']} {r['ctrl']}'s ({100 * r['ci_low']:.1f}-{100 * r['ci_high']:.1f} %, "
                 f"{int(r['successes'])} of {int(r['n'])} draws)" for _, r in tied.iterrows()]
        text = f"The highest success rate, {fmt(100 * best['rate'])} %, is {_listing(cells)}."
    if {"lock_fraction", "level"} <= set(rows.columns):
        near = rows[(rows["level"] < LEVEL_EDGES[1]) & (rows["status"] == "ok")]
        medians = near.groupby(["robot", "ctrl"])["lock_fraction"].median()
        if len(medians):
            criteria = rows["lock_fraction_required"].unique() if "lock_fraction_required" in rows.columns else ()
            required = criteria[0] if len(criteria) == 1 else None
            text += (f" In the worlds nearest nominal (uncertainty level below {fmt(LEVEL_EDGES[1])}), the median "
                     f"time in lock of the draws that finished is {fmt(100 * medians.min())}-"
                     f"{fmt(100 * medians.max())} % across the cells (highest: {' '.join(medians.idxmax())})"
                     + (f", against the {fmt(100 * required)} % that success needs." if required is not None
                        else "."))
    if "lock_fraction" in rows.columns:
        text += limiting_parameters(stats.sensitivity(rows))
    won = rows[rows["success"].astype(bool)]
    if len(won) and "p_dist_amp_scale" in rows.columns:
        calm = int((won["p_dist_amp_scale"] < CALM_AMPLITUDE).sum())
        text += (f" {calm} of the {len(won)} successes had the floor vibration below {fmt(CALM_AMPLITUDE)} x its "
                 f"nominal amplitude, as had {fmt(100 * (rows['p_dist_amp_scale'] < CALM_AMPLITUDE).mean())} % of "
                 "all draws.")
    return text


#: A cell's strongest parameter counts when its partial rank correlation is significant at
#: this level, Bonferroni-corrected over the cell's parameters.
SIGNIFICANCE = 0.05


def limiting_parameters(table: pd.DataFrame) -> str:
    """A sentence: per robot, the drawn parameter that the time in lock depends on most in
    the most cells (largest |partial rank correlation| of ``stats.sensitivity``'s table),
    with its range over those cells. A cell counts only where that largest coefficient
    is significant (p below ``SIGNIFICANCE`` over the cell's number of parameters); a
    robot with no such cell says so. "" when the table has none."""
    table = table.dropna(subset=["prcc"])
    if table.empty:
        return ""
    top = table.loc[table.assign(_abs=table["prcc"].abs()).groupby(["robot", "ctrl"])["_abs"].idxmax()]
    tested = table.groupby(["robot", "ctrl"]).size().rename("_k")
    top = top.join(tested, on=["robot", "ctrl"])
    top = top.assign(_clear=top["p_value"] < SIGNIFICANCE / top["_k"]) if "p_value" in top else top.assign(_clear=True)
    parts = []
    for robot, cells in top.groupby("robot", sort=True):
        clear = cells[cells["_clear"]]
        if clear.empty:
            parts.append(f"for the {robot}, no parameter clearly (in none of its {len(cells)} cells is the largest "
                         f"partial rank correlation significant at {fmt(100 * SIGNIFICANCE)} %)")
            continue
        counts = clear["parameter"].value_counts()
        ties = sorted(counts.index[counts == counts.iloc[0]])
        named = []
        for name in ties:
            chosen = clear[clear["parameter"] == name]["prcc"]
            low, high = fmt(chosen.min(), 2), fmt(chosen.max(), 2)
            span = low if low == high else f"{low} to {high}"
            named.append(f"the {PARAMETER_LABELS.get(name, name)} ({name}, partial rank correlation {span})")
        parts.append(f"for the {robot}, {' and, as often, '.join(named)} in {counts.iloc[0]} of its {len(cells)} "
                     "cells")
    return " The time in lock depends most on: " + "; ".join(parts) + "."


def _success_table(rows: pd.DataFrame) -> Table:
    columns = [c for c in PERCENTILE_COLUMNS if c in rows.columns]
    rates = stats.success_rates(rows).merge(stats.percentiles(rows, columns, q=PERCENTILES),
                                            on=["robot", "ctrl", "n"])
    best = rates["rate"].max()
    body = []
    for _, r in rates.sort_values(["rate", "robot", "ctrl"], ascending=[False, True, True]).iterrows():
        body.append((text_cell(r["robot"]), text_cell(r["ctrl"]), text_cell(int(r["n"])),
                     num_cell(100 * r["rate"], 3, best=r["rate"] == best and best > 0),
                     text_cell(f"{100 * r['ci_low']:.1f}-{100 * r['ci_high']:.1f}"), text_cell(int(r["n_ok"])),
                     *(num_cell(100 * r.get(f"lock_fraction_p{q}", np.nan)) for q in (5, 50)),
                     *(num_cell(r.get(f"rmse_after_angles_mrad_p{q}", np.nan)) for q in (50, 95, 99)),
                     *(num_cell(r.get(f"miss_rms_mm_p{q}", np.nan)) for q in (50, 95, 99))))
    header = ("robot", "controller", "draws (-)", "success (%)", "95 % interval (%)", "finished (-)",
              "time in lock p5 (%)", "time in lock p50 (%)", "RMSE p50 (mrad)", "RMSE p95 (mrad)",
              "RMSE p99 (mrad)", "miss p50 (mm)", "miss p95 (mm)", "miss p99 (mm)")
    return Table(header, tuple(body), "Success rate with its Clopper-Pearson 95 % interval; over the draws that "
                 "finished, the 5th and 50th percentiles of the time in lock after the transient and the "
                 "percentiles of the RMS angle error and of the RMS beam miss after the transient.",
                 name="robustness")


def robustness_blocks(data: ReportData, rendered: dict) -> list:
    """The section's blocks; a note on how to run the study when the data has none."""
    rows = data.robustness
    if rows is None or rows.empty:
        return [Paragraph(f"No robustness study under {data.results_dir}/robustness/. Run lt-run "
                          f"experiment=robustness results_dir={data.results_dir}/robustness (conf/experiment/"
                          "robustness.yaml), then build the report again.", kind="note")]
    blocks = [Paragraph(_study_sentence(rows))]
    missing = incomplete(rows)
    if missing:
        blocks.append(Paragraph(missing, kind="warn"))
    blocks += [Paragraph(_findings(rows)), _success_table(rows)]
    for _, _, name in FIGURES:
        plot = rendered.get(name)
        blocks.append(plot if plot is not None else Paragraph(f"Not drawn: {name}.", kind="warn"))
    return blocks


def degradation_figure(data: ReportData):
    """Against the uncertainty level, per robot (columns) and controller (lines): the share
    of draws that finished, the share that held lock, and the median time in lock of the
    draws that finished (rows)."""
    rows = data.robustness
    if rows is None or rows.empty:
        return None
    curves = [("finished (%)", stats.degradation_curve(rows.assign(success=rows["status"] == "ok"), "level",
                                                       LEVEL_EDGES)),
              ("held lock (%)", stats.degradation_curve(rows, "level", LEVEL_EDGES))]
    if "lock_fraction" in rows.columns:
        curves.append(("time in lock (%)", _lock_quartiles(rows)))
    robots = sorted(set(rows["robot"]))
    order = sorted(set(rows["ctrl"]))
    fig = new_figure(4.2 * len(robots), 2.8 * len(curves))
    axes = np.atleast_2d(fig.subplots(len(curves), len(robots), sharex=True, sharey=True, squeeze=False))
    for (label, curve), row in zip(curves, axes):
        _degradation_row(row, curve, robots, order, label)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    return fig


def _lock_quartiles(rows: pd.DataFrame, edges=LEVEL_EDGES) -> pd.DataFrame:
    """Per robot x controller and level bin, over the draws that finished: the median
    time in lock as ``rate`` and its quartiles as ``ci_low``, ``ci_high`` (fractions)."""
    ok = rows[rows["status"] == "ok"]
    binned = ok.assign(_bin=stats.bin_index(ok["level"].to_numpy(dtype=float), edges))
    out = []
    for (robot, ctrl, b), group in binned[binned["_bin"] >= 0].groupby(["robot", "ctrl", "_bin"], sort=True):
        q1, q2, q3 = np.percentile(group["lock_fraction"].to_numpy(dtype=float), (25, 50, 75))
        out.append({"robot": robot, "ctrl": ctrl, "low": edges[b], "high": edges[b + 1], "rate": q2,
                    "ci_low": q1, "ci_high": q3})
    return pd.DataFrame(out, columns=["robot", "ctrl", "low", "high", "rate", "ci_low", "ci_high"])


def _degradation_row(axes, curve: pd.DataFrame, robots: list, order: list, label: str) -> None:
    for ax, robot in zip(axes, robots):
        for k, ctrl in enumerate(order):
            c = curve[(curve["robot"] == robot) & (curve["ctrl"] == ctrl)]
            if c.empty:
                continue
            low, high, rate, ci_low, ci_high = (c[col].to_numpy(dtype=float)
                                                for col in ("low", "high", "rate", "ci_low", "ci_high"))
            # Controllers side by side within a bin, so that their intervals do not hide each other.
            mid = 0.5 * (low + high) + 0.006 * (k - len(order) / 2)
            ax.errorbar(mid, 100 * rate, yerr=[100 * (rate - ci_low), 100 * (ci_high - rate)], marker="o", ms=3.5,
                        capsize=2, lw=1.2, color=ctrl_color(ctrl, order), label=ctrl)
        ax.set_title(f"{robot}: {label.split(' (')[0]}")
        ax.set_xlabel("uncertainty level")
        ax.set_xlim(0.0, 1.0)
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(label)


def map_figure(data: ReportData, value: str = "success"):
    """Over mass mismatch x disturbance amplitude, one heat map per robot x controller: the
    success rate (``value`` "success") or the median time in lock of the draws that
    finished ("lock")."""
    rows = data.robustness
    if rows is None or rows.empty or (value == "lock" and "lock_fraction" not in rows.columns):
        return None
    if not all(c in rows.columns and rows[c].notna().any() for c in ("p_mass_scale", "p_dist_amp_scale")):
        return None  # a study without a floor vibration (or a mass) to draw
    x_edges, y_edges = stats.map_edges(rows)
    table = (stats.success_map(rows, x_edges=x_edges, y_edges=y_edges) if value == "success"
             else stats.lock_map(rows, x_edges=x_edges, y_edges=y_edges))
    cells = _cells(rows)
    cols = min(len(cells), 5)
    n_rows = -(-len(cells) // cols)
    fig = new_figure(2.6 * cols + 0.8, 2.5 * n_rows + 0.4)
    axes = np.atleast_2d(fig.subplots(n_rows, cols, squeeze=False))
    image = None
    for ax, (robot, ctrl) in zip(axes.ravel(), cells):
        sub = table[(table["robot"] == robot) & (table["ctrl"] == ctrl)]
        grid = np.full((len(y_edges) - 1, len(x_edges) - 1), np.nan)
        for _, r in sub.iterrows():
            i, j = np.searchsorted(y_edges, r["y_low"]), np.searchsorted(x_edges, r["x_low"])
            grid[i, j] = 100 * r["rate"]
            ax.text(0.5 * (r["x_low"] + r["x_high"]), 0.5 * (r["y_low"] + r["y_high"]),
                    f"{100 * r['rate']:.0f}\n({int(r['n'])})", ha="center", va="center", fontsize=6)
        image = ax.pcolormesh(x_edges, y_edges, grid, vmin=0, vmax=100, cmap="RdYlGn", shading="flat")
        ax.set_title(f"{robot} {ctrl}", fontsize=8)
        ax.set_xlabel("mass (x nominal)", fontsize=7)
        ax.set_ylabel("vibration amplitude (x nominal)", fontsize=7)
        ax.tick_params(labelsize=6)
    for ax in axes.ravel()[len(cells):]:
        ax.set_visible(False)
    if image is not None:
        label = "success (%)" if value == "success" else "time in lock, median (%)"
        fig.colorbar(image, ax=axes.ravel().tolist(), label=label, shrink=0.8)
    return fig


def lock_map_figure(data: ReportData):
    """``map_figure`` of the median time in lock."""
    return map_figure(data, "lock")


def sensitivity_figure(data: ReportData):
    """The partial rank correlation of the time in lock with each drawn parameter, one row
    per robot x controller, one column per parameter, the value in every cell."""
    rows = data.robustness
    if rows is None or rows.empty or "lock_fraction" not in rows.columns:
        return None
    table = stats.sensitivity(rows).dropna(subset=["prcc"])
    if table.empty:
        return None
    grid = table.pivot_table(index=["robot", "ctrl"], columns="parameter", values="prcc", sort=True)
    order = [p for p in PARAMETER_LABELS if p in grid.columns] + sorted(set(grid.columns) - set(PARAMETER_LABELS))
    grid = grid[order]
    fig = new_figure(1.0 * len(order) + 3.0, 0.38 * len(grid) + 1.8)
    ax = fig.subplots()
    image = ax.imshow(grid.to_numpy(), vmin=-1.0, vmax=1.0, cmap="RdBu", aspect="auto")
    for (i, j), value in np.ndenumerate(grid.to_numpy()):
        if np.isfinite(value):
            ax.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=7,
                    color="white" if abs(value) > 0.6 else "black")
    ax.set_xticks(range(len(order)), [PARAMETER_LABELS.get(p, p) for p in order], rotation=35, ha="right",
                  fontsize=7)
    ax.set_yticks(range(len(grid)), [f"{robot} {ctrl}" for robot, ctrl in grid.index], fontsize=7)
    ax.set_xlabel("drawn parameter")
    ax.set_ylabel("robot, controller")
    fig.colorbar(image, ax=ax, label="partial rank correlation with the time in lock", shrink=0.9)
    return fig
