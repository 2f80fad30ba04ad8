"""The report's first page: the answer to the study's questions, in sentences from the data.

Four questions, each answered from what the results directory holds, or with what is
missing to answer it:

1. Which robot and controller to use for a tracker, and by how much it beats the
   runner-up. The tracker's quantity is the beam miss at the SMR range
   (``miss_rms_mm``, after the transient) on the tracking tasks whose reference stays
   inside the workspace, with the disturbance on when the grid has it. A pair's value is
   its worst case over those tasks and disturbances, and only pairs that finished all
   of them compete. Two values within the tie resolution (``lt.report.resolution``) tie.
2. Whether either robot can do a tracker's job, and how accurately: from the tracker
   verdict table (lock, MPE, calibration), or, without it, what the runs alone show.
3. How robust the choice is: from the robustness table (the share of draws that held
   lock, with its Clopper-Pearson 95 % interval), or, without it, whether the choice
   holds with the disturbance off and on.
4. What limits performance: the verdict's ``limiting_factor``, or what the runs show
   (the disturbance's effect, force saturation, the printed tasks' workspace).

Robot against robot counts only the cases where both robots finished, and says how many
did not.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from lt.report.data import ReportData
from lt.report.document import Paragraph, fmt
from lt.report.resolution import RELATIVE, tie_resolution, ties
from lt.report.robustness import incomplete, limiting_parameters
from lt.robust.stats import clopper_pearson, sensitivity

__all__ = ["answer_blocks", "in_workspace", "robot_vs_robot", "tracker_choice"]


def in_workspace(scored: pd.DataFrame) -> pd.Series:
    """True for runs whose reference passed the feasibility check and that did not stop at a limit."""
    feasible = scored["feasible"] if "feasible" in scored else pd.Series(True, index=scored.index)
    feasible = feasible.fillna(True).astype(bool)
    return feasible & (scored["status"] != "limit")


def _tracker_runs(scored: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    """The runs the tracker choice is made on, and a description of them."""
    inside = scored[in_workspace(scored)]
    tracking = inside[inside["task"].str.startswith("tracking")]
    if tracking.empty:
        tracking = inside[inside["task_kind"] == "euler"]
        what = "the in-workspace orientation tasks"
    else:
        what = "the in-workspace tracking task" + ("s" if tracking["task"].nunique() > 1 else "")
        what += f" ({', '.join(sorted(tracking['task'].unique()))})"
    disturbed = tracking[tracking["disturbance"] != "none"]
    if len(disturbed):
        tracking = disturbed
        what += f" with the disturbance on ({', '.join(sorted(disturbed['disturbance'].unique()))})"
    return tracking, what


def tracker_choice(scored: pd.DataFrame, miss_resolution_mm: float = 0.0) -> dict:
    """The (robot, ctrl) pairs ranked by their worst beam miss on the tracker's runs.

    Returns
    -------
    dict
        ``what`` (which runs), ``table`` (DataFrame: robot, ctrl, miss_mm as the worst RMS
        miss over the groups, miss_max_mm, spread_mm over seeds (NaN with one seed),
        groups, finished), ``ranked`` (the finished pairs, best first) and
        ``unfinished`` (pairs that did not finish every group).
    """
    runs, what = _tracker_runs(scored)
    rows = []
    for (robot, ctrl), sub in runs.groupby(["robot", "ctrl"], sort=False):
        groups = sub.groupby(["task", "disturbance"])
        worst, worst_max, spread, finished = -math.inf, -math.inf, 0.0, True
        for _, g in groups:
            ok = g[(g["status"] == "ok") & np.isfinite(g["miss_rms_mm"].astype(float))]
            if len(ok) < len(g) or ok.empty:
                finished = False
                continue
            mean = float(ok["miss_rms_mm"].mean())
            if mean > worst:
                worst = mean
                worst_max = float(ok["miss_max_mm"].max())
                spread = float(ok["miss_rms_mm"].std(ddof=1)) if len(ok) > 1 else math.nan
        rows.append(dict(robot=robot, ctrl=ctrl, miss_mm=worst if finished else math.nan,
                         miss_max_mm=worst_max if finished else math.nan, spread_mm=spread,
                         groups=groups.ngroups, finished=finished, seeds=int(sub.groupby(["task", "disturbance"]).size().max())))
    table = pd.DataFrame(rows, columns=["robot", "ctrl", "miss_mm", "miss_max_mm", "spread_mm", "groups", "finished",
                                        "seeds"])
    # As a boolean mask even when no pair qualifies: an empty object column would select columns.
    finished = table["finished"].astype(bool)
    ranked = table[finished].sort_values(["miss_mm", "robot", "ctrl"]).reset_index(drop=True)
    return {"what": what, "table": table, "ranked": ranked, "unfinished": table[~finished],
            "resolution_mm": miss_resolution_mm}


def robot_vs_robot(scored: pd.DataFrame, miss_resolution_mm: float = 0.0) -> dict:
    """Each robot's best beam miss per (task, disturbance) both robots ran, counted only
    where both finished.

    Returns
    -------
    dict
        ``cases`` (list of (task, disturbance, {robot: best miss in mm or NaN})),
        ``both`` (the cases where every robot has a finished run), ``wins`` (robot or
        "tie" -> count over ``both``), ``not_both`` (how many cases lack a finished run
        on one side).
    """
    cases = []
    euler = scored[(scored["task_kind"] == "euler") & in_workspace(scored)]
    robots = list(dict.fromkeys(scored["robot"]))
    for (task, dist), group in euler.groupby(["task", "disturbance"], sort=False):
        if group["robot"].nunique() < 2:
            continue
        per = {}
        for robot, sub in group.groupby("robot", sort=False):
            fin = sub[sub["finished"] & np.isfinite(sub["miss_rms_mm"].astype(float))]
            per[robot] = float(fin["miss_rms_mm"].min()) if len(fin) else math.nan
        cases.append((task, dist, per))
    both = [c for c in cases if all(math.isfinite(v) for v in c[2].values())]
    wins = {r: 0 for r in robots}
    wins["tie"] = 0
    for _, _, per in both:
        (ra, a), (rb, b) = sorted(per.items(), key=lambda kv: kv[1])[:2]
        if ties(a, b, miss_resolution_mm):
            wins["tie"] += 1
        else:
            wins[ra] += 1
    return {"cases": cases, "both": both, "wins": wins, "not_both": len(cases) - len(both)}


def _pair(row) -> str:
    return f"the {row['robot']} under {row['ctrl']}"


def _value(row) -> str:
    text = f"{fmt(row['miss_mm'])} mm RMS"
    if math.isfinite(row.get("spread_mm", math.nan)):
        text += f" (+- {fmt(row['spread_mm'])} mm over {row['seeds']} seeds)"
    return text


def _question_choice(scored: pd.DataFrame, res_mm: float) -> tuple[list, dict]:
    choice = tracker_choice(scored, res_mm)
    ranked = choice["ranked"]
    blocks = []
    if ranked.empty:
        reason = ("no run of that kind is in the data" if choice["table"].empty
                  else "no robot and controller finished all of them")
        blocks.append(Paragraph(f"Which robot and controller: the data cannot say. The choice is made on "
                                f"{choice['what']}, and {reason}.", kind="warn"))
        return blocks, choice
    best = ranked.iloc[0]
    text = (f"Use {_pair(best)}. On {choice['what']}, its beam misses the target by {_value(best)} after the "
            f"transient (worst case over {best['groups']} task x disturbance group"
            f"{'s' if best['groups'] > 1 else ''}; largest miss {fmt(best['miss_max_mm'])} mm).")
    if len(ranked) > 1:
        runner = ranked.iloc[1]
        if ties(best["miss_mm"], runner["miss_mm"], res_mm):
            text += (f" It ties with {_pair(runner)} ({_value(runner)}): the two differ by less than the tie "
                     f"resolution of {fmt(tie_resolution(best['miss_mm'], runner['miss_mm'], res_mm))} mm, so the "
                     "data does not separate them.")
        else:
            ratio = runner["miss_mm"] / best["miss_mm"] if best["miss_mm"] > 0 else math.inf
            text += (f" The runner-up, {_pair(runner)}, misses by {_value(runner)}: {fmt(ratio)} times as much.")
    other = [r for r in ranked.itertuples() if r.robot != best["robot"]]
    if other:
        o = other[0]
        text += f" The best {o.robot} pair is {o.robot} under {o.ctrl}, {fmt(o.miss_mm)} mm RMS."
    n_unf = len(choice["unfinished"])
    if n_unf:
        text += (f" {n_unf} pair{'s' if n_unf > 1 else ''} did not finish every group and "
                 f"{'do' if n_unf > 1 else 'does'} not compete: "
                 + ", ".join(f"{r.robot}/{r.ctrl}" for r in choice["unfinished"].itertuples()) + ".")
    blocks.append(Paragraph(text))
    seeds = int(ranked["seeds"].max())
    if seeds > 1:
        how = f"The +- values are the standard deviation over {seeds} seeds per combination."
    else:
        how = ("Every combination ran once (one seed), so no run-to-run spread is measured: the numbers are one "
               "deterministic simulation each.")
    sensor = (f"the sensor resolution mapped to the beam ({fmt(res_mm)} mm, from the runs' sensing config)"
              if res_mm > 0 else "the sensor resolution mapped to the beam (none here: the runs' configs have no "
                                 "sensor model)")
    blocks.append(Paragraph(f"How sure: {how} Two values tie when they differ by less than the larger of {sensor} "
                            f"and {RELATIVE * 100:.0f} % of the larger value.", kind="note"))
    return blocks, choice


def _question_tracker(data: ReportData, choice: dict) -> list:
    verdict = data.verdict
    ranked = choice["ranked"]
    if verdict is None or verdict.empty:
        text = (f"Can either robot be a tracker: the tracker verdict table ({data.results_dir}/verdict/, written by "
                "the verdict stage) is absent, so lock, the maximum permissible error (MPE) and the calibration "
                "accuracy cannot be stated.")
        if len(ranked):
            best = ranked.iloc[0]
            text += (f" From the runs alone: the best beam miss is {fmt(best['miss_mm'])} mm RMS and "
                     f"{fmt(best['miss_max_mm'])} mm at most at the target range; whether that holds the lock depends "
                     "on the SMR's acceptance, which only the verdict stage models.")
        return [Paragraph(text, kind="warn")]
    robot_rows = verdict[verdict["instrument"] == "robot"]
    commercial = verdict[verdict["instrument"] == "commercial"]
    sentences, holding, best_lock = [], [], {}
    for robot, sub in robot_rows.groupby("robot", sort=False):
        ok = sub[sub["status"] == "ok"]
        if ok.empty:
            sentences.append(f"the {robot}: no verdict run finished ({', '.join(sorted(set(sub['status'])))})")
            continue
        best = ok.sort_values(["lock_fraction", "miss_rms_mm"], ascending=[False, True]).iloc[0]
        holds = int(best.get("lock_losses", 1)) == 0 and math.isfinite(float(best.get("time_to_lock_s", math.nan)))
        best_lock[robot] = (str(best["ctrl"]), float(best["lock_fraction"]))
        if holds:
            holding.append(f"the {robot} under {best['ctrl']}")
        s = (f"the {robot} under {best['ctrl']} {'holds' if holds else 'does not hold'} the lock "
             f"({100 * float(best['lock_fraction']):.1f} % of the time within {fmt(best.get('lock_radius_mm'))} mm, "
             f"{int(best.get('lock_losses', 0))} losses)")
        if "mpe_a_um" in best and math.isfinite(float(best["mpe_a_um"])):
            s += f"; MPE = {fmt(best['mpe_a_um'])} um + {fmt(best['mpe_b_um_per_m'])} um/m x L"
        if "arm_error_after_mean_mm" in best and math.isfinite(float(best.get("arm_error_after_mean_mm", math.nan))):
            s += (f"; calibrating the welding arm with it takes its error from "
                  f"{fmt(best['arm_error_before_mean_mm'])} to {fmt(best['arm_error_after_mean_mm'])} mm (mean)")
        if math.isfinite(float(best.get("detection_limit_joint_deg", math.nan))):
            s += f" and detects a {fmt(best['detection_limit_joint_deg'])} deg joint offset"
        sentences.append(s)
    text = "Can either robot be a tracker: " + "; ".join(sentences) + "."
    text = _tracker_conclusion(robot_rows, holding, best_lock) + " " + text
    if len(commercial):
        c = commercial.iloc[0]
        text += (f" The commercial tracker model, for reference: MPE = {fmt(c.get('mpe_a_um'))} um + "
                 f"{fmt(c.get('mpe_b_um_per_m'))} um/m x L")
        if math.isfinite(float(c.get("arm_error_after_mean_mm", math.nan))):
            text += f", arm error after calibration {fmt(c['arm_error_after_mean_mm'])} mm (mean)"
        text += "."
    else:
        text += " The verdict table has no commercial-tracker row to compare with."
    return [Paragraph(text)]


def _tracker_conclusion(robot_rows: pd.DataFrame, holding: list[str], best_lock: dict) -> str:
    """One sentence: can either robot do the job, and if not, what limits it."""
    if holding:
        return f"Yes: {' and '.join(holding)} keep{'s' if len(holding) == 1 else ''} the beam on the SMR throughout."
    limits = robot_rows.get("limiting_factor")
    counts = limits.dropna().astype(str).value_counts() if limits is not None else pd.Series(dtype=int)
    counts = counts[counts.index != "none"]
    best = "; ".join(f"{robot} {100 * f:.0f} % under {ctrl}" for robot, (ctrl, f) in best_lock.items())
    text = "No: neither robot can do a tracker's job as simulated, since neither keeps the beam on the SMR"
    text += f" (the best lock fractions: {best})" if best else ""
    if len(counts):
        text += f"; what limits it is {counts.index[0]} ({counts.iloc[0]} of {int(counts.sum())} verdicts)"
    return text + "."


def _question_robust(data: ReportData, scored: pd.DataFrame, choice: dict) -> list:
    ranked = choice["ranked"]
    rob = data.robustness
    if rob is not None and not rob.empty:
        parts = []
        stats = []
        for (robot, ctrl), sub in rob.groupby(["robot", "ctrl"], sort=False):
            n, k = len(sub), int(sub["success"].astype(bool).sum())
            lo, hi = (float(v[0]) for v in clopper_pearson([k], [n]))
            miss = sub.loc[sub["status"] == "ok", "miss_rms_mm"].astype(float) if "miss_rms_mm" in sub else pd.Series(dtype=float)
            stats.append((k / n if n else 0.0, robot, ctrl, k, n, lo, hi,
                          float(np.nanpercentile(miss, 95)) if len(miss) else math.nan))
        stats.sort(key=lambda s: -s[0])
        chosen = (ranked.iloc[0]["robot"], ranked.iloc[0]["ctrl"]) if len(ranked) else None
        for p, robot, ctrl, k, n, lo, hi, p95 in stats:
            mark = " (the choice above)" if chosen == (robot, ctrl) else ""
            # One decimal: in a study of 1000 draws a whole percent would print 0 of them as "0-0 %".
            parts.append(f"{robot}/{ctrl}{mark} holds lock in {k} of {n} draws ({fmt(100 * p, 2)} %, 95 % interval "
                         f"{100 * lo:.1f}-{100 * hi:.1f} %; its finished draws' RMS beam miss {fmt(p95)} mm or less in "
                         "95 % of them)")
        text = ("How robust: under the robustness experiment's draws of model, noise and disturbance uncertainty "
                "(the robustness section has the curves), " + "; ".join(parts) + ".")
        if "lock_fraction" in rob.columns:
            text += limiting_parameters(sensitivity(rob))
        if incomplete(rob):
            text += (" The study is incomplete: these counts are over the draws it has (the robustness section "
                     "names the cells that lack some).")
        if chosen is not None and chosen not in {(s[1], s[2]) for s in stats}:
            text += f" The choice above ({chosen[0]}/{chosen[1]}) was not in the robustness experiment."
        return [Paragraph(text)]
    text = (f"How robust: the robustness experiment ({data.results_dir}/robustness/) is absent, so how the choice "
            "holds under model and disturbance uncertainty is not known.")
    if len(ranked):
        best = ranked.iloc[0]
        inside = scored[in_workspace(scored) & (scored["robot"] == best["robot"])]
        held, total = 0, 0
        for _, group in inside.groupby(["task", "disturbance"], sort=False):
            fin = group[group["finished"]].sort_values("score")
            if fin.empty:
                continue
            total += 1
            top = fin.iloc[0]
            if top["ctrl"] == best["ctrl"] or ties(top["score"], float(fin.loc[fin["ctrl"] == best["ctrl"], "score"].min()
                                                                         if (fin["ctrl"] == best["ctrl"]).any()
                                                                         else math.inf)):
                held += 1
        if total:
            text += (f" Within the grid, {best['ctrl']} is the best or tied-best {best['robot']} controller by the "
                     f"tracking-error score in {held} of {total} in-workspace task x disturbance groups.")
    return [Paragraph(text, kind="warn")]


def _question_limits(data: ReportData, scored: pd.DataFrame, choice: dict) -> list:
    verdict = data.verdict
    ranked = choice["ranked"]
    if verdict is not None and not verdict.empty and "limiting_factor" in verdict:
        rows = verdict[(verdict["instrument"] == "robot") & (verdict["status"] == "ok")]
        if len(rows):
            counts = rows["limiting_factor"].value_counts()
            text = ("What limits performance (tracker verdict): "
                    + ", ".join(f"{factor} in {n} of {len(rows)} robot x controller verdicts" for factor, n in counts.items()))
            if len(ranked):
                best = ranked.iloc[0]
                hit = rows[(rows["robot"] == best["robot"]) & (rows["ctrl"] == best["ctrl"])]
                if len(hit):
                    text += f"; for the choice above, {hit.iloc[0]['limiting_factor']}"
            return [Paragraph(text + ".")]
    facts = []
    if len(ranked):
        best = ranked.iloc[0]
        inside = scored[in_workspace(scored) & (scored["robot"] == best["robot"]) & (scored["ctrl"] == best["ctrl"])]
        for task, sub in inside.groupby("task", sort=False):
            off = sub[(sub["disturbance"] == "none") & (sub["status"] == "ok")]["miss_rms_mm"].astype(float)
            on = sub[(sub["disturbance"] != "none") & (sub["status"] == "ok")]["miss_rms_mm"].astype(float)
            if len(off) and len(on) and off.min() > 0 and task.startswith("tracking"):
                facts.append(f"on {task} the disturbance raises the choice's miss from {fmt(off.min())} to "
                             f"{fmt(on.max())} mm (x{fmt(on.max() / off.min())}), so rejecting it (the servo "
                             "bandwidth) limits the accuracy" if on.max() > 2 * off.min() else
                             f"on {task} the disturbance changes the choice's miss only from {fmt(off.min())} to "
                             f"{fmt(on.max())} mm")
        clipped = inside["clipped_fraction"].astype(float) if "clipped_fraction" in inside else pd.Series(dtype=float)
        if len(clipped) and clipped.max() > 0:
            facts.append(f"its actuator forces saturate for up to {100 * clipped.max():.1f} % of a run")
        elif len(clipped):
            facts.append("its actuator forces stay within their limits")
    outside = scored[~in_workspace(scored)]
    if len(outside):
        tasks = sorted(outside["task"].unique())
        facts.append(f"the geometry limits the tasks: {', '.join(tasks)} leave the workspace of "
                     f"{', '.join(sorted(outside['robot'].unique()))} ({len(outside)} runs), so those runs say nothing "
                     "about a real mechanism")
    sensing = [c.get("sensing") or (c.get("sim") or {}).get("sensing") for c in data.configs.values()]
    if not any(isinstance(s, dict) for s in sensing):
        facts.append("the runs' configs describe no sensor model, so sensing (encoder resolution and noise) is "
                     "not among the limits they can show")
    if not facts:
        return [Paragraph("What limits performance: the data holds no finished in-workspace run to tell.", kind="warn")]
    return [Paragraph("What limits performance (from the runs; the verdict table's limiting factor is absent): "
                      + "; ".join(facts) + ".")]


def _robot_sentence(scored: pd.DataFrame, res_mm: float) -> list:
    rvr = robot_vs_robot(scored, res_mm)
    if not rvr["cases"]:
        return []
    wins = {k: v for k, v in rvr["wins"].items() if v}
    n = len(rvr["both"])
    if n:
        text = (f"Robot against robot (each robot's best RMS beam miss, on the {n} in-workspace orientation task x "
                f"disturbance cases where both finished): " + ", ".join(
                    f"{'tie' if k == 'tie' else k + ' better'} in {v}" for k, v in wins.items()) + ".")
    else:
        text = "Robot against robot: in no in-workspace case did both robots finish."
    if rvr["not_both"]:
        text += (f" {rvr['not_both']} of the {len(rvr['cases'])} cases both ran are not counted, because one robot "
                 "had no finished run.")
    return [Paragraph(text)]


def answer_blocks(data: ReportData, scored: pd.DataFrame, miss_resolution_mm: float = 0.0) -> list:
    """The first section's blocks: the four answers and the robot-against-robot count."""
    choice_blocks, choice = _question_choice(scored, miss_resolution_mm)
    blocks = choice_blocks
    blocks += _robot_sentence(scored, miss_resolution_mm)
    blocks += _question_tracker(data, choice)
    blocks += _question_robust(data, scored, choice)
    blocks += _question_limits(data, scored, choice)
    return blocks
