"""Assemble the report ``Document`` from a results directory, and write HTML and PDF.

``build_document(data)`` is pure apart from reading the stored runs and computing model
figures; ``write_report(results_dir, out_dir)`` renders it and writes both files
atomically.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lt.io import atomic_open
from lt.report import answer, baseline, gravity, robustness, setup, tables
from lt.report import claims as claims_mod
from lt.report.animation import animate
from lt.report.data import COMBO, NoRunsError, ReportData, combo_label, load_report_data
from lt.report.definitions import definitions_blocks
from lt.report.document import (
    Animation,
    Cell,
    Code,
    Document,
    Paragraph,
    Plot,
    Section,
    Table,
    fmt,
    num_cell,
    text_cell,
)
from lt.report.model_figures import ga_source, robot_of
from lt.report.render import FigureJob, Progress, start_rendering

__all__ = ["TITLE", "ReportOutputs", "build_document", "write_report"]

log = logging.getLogger("lt.report")

TITLE = "Laser-tracker parallel robots: measured comparison"
_INJECTION = {
    "generalised_force": "added to the generalised force on every pose axis (u + p: N m on angles, N on "
                         "positions), scaled per axis by its weights; no controller sees it",
    "actuator_force": "added to every actuator force (N), scaled per actuator by its weights",
    "base_motion": "the base accelerates by a(t) along its direction: every moving mass m feels -m a(t)",
}


@dataclass(frozen=True)
class ReportOutputs:
    """What ``write_report`` wrote: the paths, the PDF pages (``lt.report.pdf.PageInfo``), the build
    time (s), the grid's gaps, and for checks every figure's (name, axes labels) and the
    animation files."""

    html: Path
    pdf: Path
    pages: list
    seconds: float
    missing: tuple
    not_drawn: tuple
    figures: tuple = ()
    animations: tuple = ()


def _kv(mapping: dict) -> str:
    return "; ".join(f"{k} = {v}" for k, v in mapping.items())


def _param_table(title: str, mapping: dict, name: str) -> Table:
    rows = tuple((text_cell(k), text_cell(v)) for k, v in mapping.items())
    return Table(("parameter", "value (SI units: m, rad, kg, N, s; deg where named)"), rows, title, name=name)


# ----------------------------------------------------------------------------- sections
def _best_table(scored) -> Table:
    rows = []
    for (robot, task, dist), group in scored.groupby(["robot", "task", "disturbance"], sort=False):
        order = tables.ranked(group)
        best = order.iloc[0]
        fin = order[order["finished"]]
        tied = list(fin[fin["rank"] == 1]["ctrl"])
        later = fin[fin["rank"] > 1]
        if len(later):
            r = later.iloc[0]
            ratio = r["score"] / best["score"] if best["score"] > 0 else math.inf
            runner = f"{r['ctrl']}: {fmt(r['score'] * 1e3)} (x{fmt(ratio)})"
        else:
            runner = "-"
        rows.append((text_cell(robot), text_cell(task), text_cell(dist),
                     Cell(" = ".join(tied) if best["finished"] else "none finished",
                          tone="good" if best["finished"] else "bad"),
                     text_cell(fmt(best["score"] * 1e3) if best["finished"] else "-"),
                     text_cell(runner), text_cell(fmt(best.get("miss_rms_mm")) if best["finished"] else "-"),
                     text_cell("yes" if bool(answer.in_workspace(group).all()) else "no"),
                     text_cell(f"{int(group['finished'].sum())}/{len(group)}")))
    return Table(("robot", "task", "disturbance", "best (ties joined by =)", "best score (mrad; mm on position tasks)",
                  "runner-up: score (same unit; ratio to best)", "best's beam miss RMS (mm)", "reference in workspace",
                  "finished (runs)"), tuple(rows),
                 "Best controller per robot, task and disturbance, by the score (RMS error after the transient).",
                 name="summary")


def _answer(data: ReportData, scored, miss_res_mm: float) -> list:
    return answer.answer_blocks(data, scored, miss_res_mm) + [
        Paragraph("The tables behind these sentences, the best controller of every robot, task and disturbance "
                  "first, are in the Comparison tables section.", kind="note")]


def _setup(data: ReportData) -> list:
    cfgs = [data.configs[r] for r in data.runs["run_id"]]
    blocks = [Paragraph("Every value below is read from the configs the runs stored (config_json), not from the "
                        "current files in conf/.")]
    for name, robot in setup.section_values(cfgs, "robot"):
        geometry, mass = setup.robot_tables(robot)
        blocks.append(_param_table(f"Robot {name}: geometry, joint limits and workspace checks (m, rad, deg where "
                                   "the name says so).", geometry, f"robot-{name}-geometry"))
        blocks.append(_param_table(f"Robot {name}: masses (kg), inertias (kg m^2), gravity (m/s^2), force limit (N) "
                                   "and dynamics model.", mass, f"robot-{name}-mass"))
    rows = []
    for (robot, kind, ctrl), group in data.runs.groupby(["robot", "robot_kind", "ctrl"], sort=False):
        cfg = data.configs[group["run_id"].iloc[0]].get("ctrl", {})
        gains = setup.controller_gains(cfg, kind, robot)
        rows.append((text_cell(ctrl), text_cell(robot), text_cell(_kv(gains))))
    blocks.append(Table(("controller", "robot", "settings and gains (as used)"), tuple(rows),
                        "Controllers: PID (Eq. 14), SMC (Eq. 15, Eq. 16, Eq. 17, Eq. 18, boundary layer), F-PD (Mamdani, Tables 1-2), "
                        "F-SMC (Eq. 20), CTC (computed torque, our baseline). Gains per robot; rate_hz is the "
                        "controller sampling rate.", name="controllers"))
    rows = []
    for name, task in setup.section_values(cfgs, "task"):
        kind = claims_kind(task)
        rows.append((text_cell(name), text_cell(kind), text_cell(_kv({k: v for k, v in task.items() if k != "name"}))))
    blocks.append(Table(("task", "kind", "parameters (s, rad, m)"), tuple(rows), "Tasks (references).", name="tasks"))
    rows = []
    for name, dist in setup.section_values(cfgs, "disturbance"):
        where = "-" if dist.get("kind") == "none" else _INJECTION.get(
            "base_motion" if dist.get("kind") == "base_motion" else str(dist.get("injection")), str(dist.get("injection")))
        rows.append((text_cell(name), text_cell(dist.get("kind")), text_cell(where),
                     text_cell(_kv({k: v for k, v in dist.items() if k not in ("name", "kind")}))))
    blocks.append(Table(("disturbance", "kind", "where it enters", "parameters"), tuple(rows),
                        "Disturbances: p(t) = amplitude sin(2 pi frequency t + phase).", name="disturbances"))
    rates = sorted({float(r) for r in data.runs["rate_hz"]})
    for name, sim in setup.section_values(cfgs, "sim"):
        sub = int(sim.get("plant_substeps", 1))
        blocks.append(Paragraph(
            f"Integration ({name}): fixed-step classical Runge-Kutta (RK4) for the plant, {sub} plant step(s) per "
            f"controller sample, the controller sampled at {', '.join(fmt(r) for r in rates)} Hz with zero-order "
            f"hold (plant step {', '.join(fmt(1e3 / (r * sub)) for r in rates)} ms); the controller sees the "
            f"{'pose from forward kinematics of the actuator coordinates' if sim.get('measurement') == 'fk' else 'true pose'}. "
            f"Settings: {_kv(sim)}. A run stops as diverged when an error leaves the bounds."))
    metrics_cfgs = setup.section_values(cfgs, "metrics")
    for name, m in metrics_cfgs:
        blocks.append(Paragraph(f"Metrics: {_kv(m)} (after-transient metrics from transient_s; beam miss at "
                                "beam_range_m along the beam)."))
    rows = [(text_cell(c), text_cell(v)) for c, v in setup.versions(data.runs)]
    blocks.append(Table(("git commit", "package versions"), tuple(rows), "Code and packages of the runs.",
                        name="versions"))
    blocks.append(Paragraph("The lt-run command lines that reproduce the data (group choices plus every value that "
                            "differs from what they give):"))
    blocks.append(Code("\n".join(setup.command_lines(cfgs))))
    return blocks


def claims_kind(task_cfg: dict) -> str:
    from lt.report.data import task_kind

    return task_kind(task_cfg) or "?"


def _claims(scored) -> tuple[list, dict]:
    results = claims_mod.evaluate_claims(scored)
    tone = {claims_mod.AGREE: "good", claims_mod.DISAGREE: "bad", claims_mod.NOT_COMPARABLE: "warn"}
    rows = []
    for r in results:
        w = dict(r.claim.labels)
        rows.append((text_cell(w.get("robot", ",".join(r.claim.robot))), text_cell(w.get("task", ",".join(r.claim.task))),
                     text_cell(w.get("controller", ",".join(r.claim.ctrl))), text_cell(r.claim.paper),
                     Cell(r.verdict, tone=tone[r.verdict]), text_cell(f"{r.measured}. Rule: {r.reason}"),
                     Cell(r.scaled_verdict or "-", tone=tone.get(r.scaled_verdict, "muted")),
                     text_cell(f"{r.scaled_measured}. Rule: {r.scaled_reason}" if r.scaled_verdict else "-")))
    counts = {v: sum(r.verdict == v for r in results) for v in tone}
    variant = {v: sum(r.scaled_verdict == v for r in results) for v in tone}
    blocks = [Paragraph(claims_mod.headline(results)),
              Paragraph("Generated from conf/claims.yaml and the runs; the vocabulary and the thresholds that turn "
                        "the paper's words into numbers are documented there and in lt/report/claims.py. The first "
                        "verdict is on the task as the paper prints it; a printed task whose reference leaves the "
                        "workspace is not comparable, since no real mechanism could run it. The in-workspace "
                        "variant (regulation_scaled, tracking_scaled) is the verdict that can decide such a claim. "
                        "Numbers are given once, in mrad (angles), mm (positions, beam miss) and s.", kind="note"),
              Table(("robot", "task", "controller", "paper says", "printed task: verdict",
                     "printed task: our numbers, then the rule", "in-workspace variant: verdict",
                     "variant: our numbers, then the rule"), tuple(rows),
                    "Paper versus measured, one row per claim of the paper's summary table.", name="claims")]
    return blocks, {"printed": counts, "variant": variant}


def _job(builder, args, caption, name, module="lt.report.compare_figures", **kw) -> FigureJob:
    return FigureJob(builder, tuple(args), caption, name, module=module, **kw)


def _figure_jobs(data: ReportData, scored, miss_res_mm: float) -> list:
    """Every figure of the report as (section heading or None, FigureJob) in order."""
    jobs = []
    robots = data.values("robot")
    euler = [t for t in data.values("task") if (data.runs.loc[data.runs["task"] == t, "task_kind"] == "euler").any()]
    position = [t for t in data.values("task") if t not in euler]
    jobs.append(("Tracking error against time, every controller overlaid (mrad for angles, mm for positions; "
                 "log scale where the errors span more than two decades). A combination that was not run is "
                 "listed in its panel with the reason.", None))
    for robot in robots:
        for task in euler + position:
            if data.select(robot=robot, task=task).empty:
                continue
            jobs.append((None, _job("error_figure", (robot, task),
                                    f"{robot}, task {task}: the norm of the tracking error per controller, one panel "
                                    "per disturbance; the dotted line ends the transient.", f"err-{robot}-{task}")))
    jobs.append(("Actuator force against its limit: the largest of the actuator forces at each sample, per "
                 "controller, with the force limit dashed.", None))
    for robot in robots:
        for task in euler + position:
            if data.select(robot=robot, task=task).empty:
                continue
            jobs.append((None, _job("force_figure", (robot, task),
                                    f"{robot}, task {task}: max_i |tau_i| (N) per controller and the actuators' force "
                                    "limit.", f"force-{robot}-{task}")))
    jobs.append(("Robot against robot, and the beam miss over time.", None))
    jobs.append((None, _job("robot_figure", (answer.robot_vs_robot(scored, miss_res_mm),),
                            "Each robot's best controller by RMS beam miss at 1 m after the transient, on the "
                            "in-workspace orientation tasks, only where both robots finished.", "robots",
                            needs_data=False)))
    tracking = [t for t in data.values("task") if t.startswith("tracking") or t in position]
    for robot in robots:
        mine = [t for t in tracking if not data.select(robot=robot, task=t).empty]
        if mine:
            jobs.append((None, _job("beam_miss", (robot, mine, f"{robot}: beam miss distance"),
                                    f"{robot}: the beam's miss distance from its target at 1 m over time (mm, log "
                                    "scale), per tracking task and disturbance.", f"miss-{robot}",
                                    module="lt.report.figures")))
    xy = [t for t in ("circle", "letter_m") if t in position]
    for robot in robots:
        if xy and not data.select(robot=robot, task=xy).empty:
            jobs.append((None, _job("xy_paths", (robot, tuple(xy), f"{robot}: x-y paths"),
                                    f"{robot}: platform path in the x-y plane against the reference (mm from home).",
                                    f"xy-{robot}", module="lt.report.figures")))
    jobs.append(("Workspaces and singularities (model data, computed from the robots' parameters as the runs "
                 "stored them), and Fig. 3: the GA's workspaces.", None))
    for robot in robots:
        jobs.append((None, _job("workspace_figure", (robot,),
                                f"{robot}: the workspace that passes every check (leg lengths, collisions, Euler "
                                "limits, joint cones, distance from singularity), with what bounds it; for a robot "
                                "with position axes, the constant-orientation workspace and the loci det J_q = 0 and "
                                "det J_x = 0.", f"ws-{robot}", module="lt.report.model_figures")))
    for robot in robots:
        source, note = ga_source(data.results_dir, robot)
        if source:
            jobs.append((None, _job("ga_figure", (robot,), f"Conventional and GA-optimised workspace of {robot}. "
                                    f"{note}", f"ga-{robot}", module="lt.report.model_figures")))
        else:
            jobs.append((note, None))
    jobs.append(("Fuzzy rule bases: F-PD control surfaces over (e, de/dt) and F-SMC curves over s, normalised "
                 "universes; and the forward-kinematics validation.", None))
    from lt.report.figures import RULE_BASES

    for name in RULE_BASES:
        jobs.append((None, _job("fuzzy_figure", (name,), f"Rule base {name} (conf/ctrl/rules/{name}.yaml).",
                                f"fuzzy-{name}", module="lt.report.model_figures", needs_data=False)))
    jobs.append((None, _job("fk_figure", (), "Forward-kinematics validation on 1000 workspace poses per robot: the "
                            "pose error and the Newton-Raphson iterations, warm start (the network on the known "
                            "assembly branch) against a cold start from the home pose.", "fk",
                            module="lt.report.model_figures")))
    return jobs


def animation_run(data: ReportData, scored, robot: str) -> str | None:
    """The run the animation of a robot shows: its best-ranked finished in-workspace run
    with a timeseries, tracking tasks first, disturbed runs first; None if there is none."""
    sub = scored[scored["robot"] == robot]
    order = [t for t in data.values("task") if t.startswith("tracking")] + list(data.values("task"))
    for task in dict.fromkeys(order):
        cand = sub[(sub["task"] == task) & sub["finished"] & answer.in_workspace(sub)]
        cand = cand[[data.has_timeseries(r) for r in cand["run_id"]]]
        if len(cand):
            disturbed = cand[cand["disturbance"] != "none"]
            return str((disturbed if len(disturbed) else cand).sort_values(["rank", "score"]).iloc[0]["run_id"])
    return None


def animation_block(data: ReportData, robot: str, out_dir: str, run_id: str):
    """The animation of run ``run_id`` of a robot (``animation_run``), an ``Animation``."""
    chosen = data.runs[data.runs["run_id"] == run_id].iloc[0]
    cfg = data.configs[run_id]
    label = f"{robot}, {chosen['ctrl']}, {chosen['task']}, disturbance {chosen['disturbance']}"
    gif, still, files = animate(robot_of(data, robot), cfg, data.timeseries(run_id), chosen["pose_names"],
                                label, out_stem=Path(out_dir) / f"animation-{robot}")
    if gif is None:
        return None
    caption = (f"{label}: the best-ranked finished in-workspace run. Left: the welding arm (green) carrying the SMR "
               "(yellow), the tracker (blue box) and its beam (red) against the reference beam (grey, dashed); top "
               "right: the robot close up (grey: base and rails, blue: legs or rods, orange: platform, red: beam "
               "axis); bottom right: where the beam crosses the plane of the target at 1 m (mm), with the miss "
               "against time. The task's reference aims only phi at the SMR (psi follows the paper's ramp), so the "
               "beam need not end on the SMR: the miss is measured against the reference beam's target, as in the "
               "metrics.")
    return Animation(gif, Plot(still.png, still.size, caption, f"anim-{robot}", still.axes, still.dpi), caption,
                     f"anim-{robot}", tuple(p.name for p in files))


def _coverage(data: ReportData, not_drawn: list) -> list:
    blocks = [Paragraph(f"{len(data.runs)} runs in {data.results_dir}. Grid found in the data: "
                        + "; ".join(f"{k}: {', '.join(data.values(k))}" for k in COMBO) + ".")]
    if data.missing:
        blocks.append(Paragraph(f"{len(data.missing)} combinations of that grid are missing from the data: "
                                + "; ".join(combo_label(c) for c in data.missing) + ".", kind="warn"))
    else:
        blocks.append(Paragraph("No combination of the grid is missing (apart from those left out on purpose)."))
    for name in ("verdict", "robustness"):
        table = getattr(data, name)
        blocks.append(Paragraph(f"{name} table: " + (f"{len(table)} rows from {data.results_dir}/{name}/."
                                                     if table is not None else
                                                     f"absent ({data.results_dir}/{name}/ holds no Parquet file)."),
                                kind="p" if table is not None else "warn"))
    if data.left_out:
        blocks.append(Table(("robot", "controller", "task", "disturbance", "why absent"),
                            tuple(tuple(text_cell(v) for v in c) for c in data.left_out),
                            "Combinations absent on purpose.", name="left-out"))
    dup = data.runs.groupby(list(COMBO)).size()
    dup = dup[dup > 1]
    if len(dup):
        blocks.append(Paragraph("Combinations with more than one run (several seeds, configs or code versions; each "
                                "is its own row): " + "; ".join(f"{combo_label(k)} ({n})" for k, n in dup.items())
                                + ".", kind="note"))
    if not_drawn:
        blocks.append(Paragraph("Figures that could not be drawn: " + "; ".join(not_drawn) + ".", kind="warn"))
    return blocks


def _baseline(data: ReportData, base: ReportData) -> list:
    comp = baseline.compare(data, base)
    blocks = [Paragraph(f"This report ({data.results_dir}) against the baseline {base.results_dir}, matched by "
                        f"robot, controller, task and disturbance: {len(comp.changes.groupby(list(COMBO)))} "
                        f"combinations on both sides, {len(comp.only_current)} only here, {len(comp.only_baseline)} "
                        "only in the baseline. Every metric's change is written to baseline_changes.csv beside the "
                        "report.")]
    if comp.seeded:
        blocks.append(Paragraph("Both sides have several seeds for some combinations: a change beyond noise exceeds "
                                "2 sqrt(s_a^2/n_a + s_b^2/n_b) of the per-seed values.", kind="note"))
    else:
        blocks.append(Paragraph("No combination has more than one seed on both sides, so no change can be judged "
                                "against run-to-run noise (beyond noise: unknown). Run both sets with several seeds "
                                "to judge it.", kind="warn"))
    diffs = baseline.config_changes(data, base)
    if diffs:
        blocks.append(Table(("config key", "baseline", "this report"),
                            tuple((text_cell(k), text_cell(b), text_cell(a)) for k, b, a in diffs[:60]),
                            f"Config keys that differ between the two result sets ({len(diffs)}"
                            + (", the first 60" if len(diffs) > 60 else "") + ").", name="baseline-config"))
    if len(comp.statuses):
        blocks.append(Table(tuple(comp.statuses.columns), tuple(tuple(text_cell(v) for v in r)
                                                                 for r in comp.statuses.itertuples(index=False)),
                            "Combinations whose status changed.", name="baseline-status"))
    ch = comp.changes
    if len(ch):
        rows = []
        for metric, sub in ch.groupby("metric", sort=True):
            scale, unit = claims_mod.metric_unit(metric)
            moved = sub[np.abs(sub["change"].to_numpy(float)) > 0]
            rel = np.abs(sub["relative"].to_numpy(float))
            rows.append((text_cell(f"{metric} ({unit or '-'})"), num_cell(len(sub), 3),
                         num_cell(int((sub["change"] < 0).sum()), 3), num_cell(int((sub["change"] > 0).sum()), 3),
                         num_cell(int((sub["beyond_noise"] == "yes").sum()), 3),
                         num_cell(float(np.nanmedian(rel)) * 100 if np.isfinite(rel).any() else math.nan),
                         num_cell(float(np.nanmax(rel)) * 100 if np.isfinite(rel).any() else math.nan),
                         text_cell(f"{len(moved)} changed")))
        blocks.append(Table(("metric (unit)", "matched (runs)", "lower now (runs)", "higher now (runs)",
                             "beyond noise (runs)", "median |change| (%)", "largest |change| (%)", "summary"),
                            tuple(rows), "Every metric's change against the baseline, over the matched combinations.",
                            name="baseline-metrics"))
        key = ch[ch["metric"].isin(["miss_rms_mm", "rmse_angles_after", "rmse_positions_after", "tau_peak"])]
        rows = []
        for r in key.itertuples(index=False):
            scale, unit = claims_mod.metric_unit(r.metric)
            rows.append((text_cell(r.robot), text_cell(r.ctrl), text_cell(r.task), text_cell(r.disturbance),
                         text_cell(f"{r.metric} ({unit})"), num_cell(r.baseline * scale), num_cell(r.current * scale),
                         num_cell(r.change * scale), num_cell(r.relative * 100 if math.isfinite(r.relative) else math.nan),
                         text_cell(r.beyond_noise)))
        blocks.append(Table(("robot", "controller", "task", "disturbance", "metric (unit)", "baseline (unit)",
                             "this report (unit)", "change (unit)", "change (%)", "beyond noise"), tuple(rows),
                            "Headline metrics per matched combination (the unit is the metric's).",
                            name="baseline-runs"))
    return blocks


# Each builder's drawing time relative to a force figure's, measured on the paper grid:
# the order in which the figures are handed to the workers.
_COST = {"animation_block": 6.0, "beam_miss": 4.0, "fk_figure": 3.0, "error_figure": 2.0, "xy_paths": 2.0,
         "workspace_figure": 1.4, "ga_figure": 1.4, "robot_figure": 1.2, "force_figure": 1.0, "fuzzy_figure": 0.8}


def build_document(data: ReportData, out_dir=None, base: ReportData | None = None, n_jobs: int = 1,
                   progress: Progress | None = None) -> tuple[Document, dict]:
    """The report for one results directory, and a summary (claim counts, gaps).

    ``out_dir`` receives the animation files (none without it); ``base`` adds the
    comparison against a baseline result set; ``n_jobs`` renders the figures in that
    many processes.
    """
    if data.runs.empty:
        return _study_document(data, n_jobs, progress)
    scored = tables.with_scores(data.runs, data.configs)
    miss_res_mm = _miss_resolution_mm(data, scored)
    not_drawn: list[str] = []
    specs = _figure_jobs(data, scored, miss_res_mm)
    jobs = [job for _, job in specs if job is not None]
    jobs += _robustness_jobs(data)
    robots = data.values("robot")
    if out_dir is not None:
        chosen = {robot: animation_run(data, scored, robot) for robot in robots}
        jobs = [FigureJob("animation_block", (robot, str(out_dir), chosen[robot]), "", f"anim-{robot}",
                          module="lt.report.build") for robot in robots if chosen[robot] is not None] + jobs
    if progress:
        progress.total += len(jobs)
        progress.step("read the runs and scored them")
    # Longest first, so that no long figure starts last and leaves one worker idle.
    jobs.sort(key=lambda job: -_COST.get(job.builder, 1.0))
    results = start_rendering(jobs, data.results_dir, data, n_jobs, progress)
    # The sections that need no figure are built while the workers draw.
    claim_blocks, counts = _claims(scored)
    answer_blocks = tuple(_answer(data, scored, miss_res_mm))
    comparison_blocks = tuple([Paragraph(tables.SCORE_DOC), _best_table(scored)] + tables.comparison_tables(data, scored)
                              + [tables.ranking_table(scored)])
    failure_blocks = (tables.failure_table(scored),)
    gravity_blocks = tuple(gravity.gravity_blocks(data))
    baseline_blocks = tuple(_baseline(data, base)) if base is not None else ()
    setup_blocks = tuple(_setup(data))
    if progress:
        progress.step("tables and claims")
    rendered = dict(zip([j.name for j in jobs], results))
    fig_blocks = []
    for heading, job in specs:
        if job is None:
            fig_blocks.append(Paragraph(heading, kind="note" if heading.startswith("Fig. 3") else "p"))
            if heading.startswith("Fig. 3"):
                not_drawn.append(heading)
            continue
        if heading:
            fig_blocks.append(Paragraph(heading))
        plot = rendered.get(job.name)
        if plot is None:
            not_drawn.append(job.name)
            fig_blocks.append(Paragraph(f"Not drawn: {job.name} (no stored timeseries for it).", kind="warn"))
        else:
            fig_blocks.append(plot)
    anim_blocks = []
    for robot in robots:
        block = rendered.get(f"anim-{robot}")
        if block is None:
            why = "no output directory" if out_dir is None else "no finished in-workspace run with a timeseries"
            not_drawn.append(f"animation of {robot} ({why})")
            anim_blocks.append(Paragraph(f"No animation of {robot}: {why}.", kind="warn"))
        else:
            anim_blocks.append(block)
    sections = [
        Section("Answer: which robot and controller, and how good", "answer", answer_blocks),
        Section("Paper versus measured", "claims", tuple(claim_blocks)),
        Section("Figures that compare", "figures", tuple(fig_blocks)),
        Section("Animation", "animation", tuple(anim_blocks)),
        Section("Comparison tables", "comparison", comparison_blocks),
        Section("Infeasibility and failures", "failures", failure_blocks),
        Section("Gravity: each law as written against a shared feedforward", "gravity", gravity_blocks),
        Section("Robustness: success over uncertain worlds", "robustness",
                tuple(robustness.robustness_blocks(data, rendered))),
    ]
    if base is not None:
        sections.append(Section("Change against the baseline", "baseline", baseline_blocks))
    sections += [
        Section("Setup", "setup", setup_blocks),
        Section("Coverage: what the data holds and lacks", "coverage", tuple(_coverage(data, not_drawn))),
        Section("Appendix: metric definitions", "definitions", tuple(definitions_blocks())),
    ]
    printed = counts["printed"]
    subtitle = (f"Experiment {data.experiment}: {len(data.runs)} runs from {data.results_dir}; "
                f"{len(data.missing)} grid combinations missing; claims on the printed tasks: "
                + ", ".join(f"{n} {v}" for v, n in printed.items()) + "; on the in-workspace variants: "
                + ", ".join(f"{n} {v}" for v, n in counts["variant"].items()) + ".")
    return Document(TITLE, subtitle, tuple(sections)), {"claims": counts, "not_drawn": tuple(not_drawn)}


def _robustness_jobs(data: ReportData) -> list:
    """The robustness section's figures, none without a study."""
    if data.robustness is None or data.robustness.empty:
        return []
    return [_job(builder, (), caption, name, module="lt.report.robustness")
            for builder, caption, name in robustness.FIGURES]


def _study_document(data: ReportData, n_jobs: int, progress: Progress | None) -> tuple[Document, dict]:
    """The report of a results directory that holds a robustness study and no runs: the
    study's section, what the directory lacks, and the definitions."""
    rows = data.robustness
    jobs = _robustness_jobs(data)
    if progress:
        progress.total += len(jobs)
        progress.step("read the robustness study")
    rendered = dict(zip([j.name for j in jobs], start_rendering(jobs, data.results_dir, data, n_jobs, progress)))
    not_drawn = tuple(j.name for j in jobs if rendered.get(j.name) is None)
    blocks = tuple(robustness.robustness_blocks(data, rendered))
    if progress:
        progress.step("the study's table")
    cells = rows.groupby(["robot", "ctrl"]).size()
    coverage = [Paragraph(f"{data.results_dir} holds a robustness study ({len(rows)} draws in {len(cells)} robot x "
                          f"controller cells, from {data.results_dir}/robustness/) and no runs of the comparison "
                          "grid, so this report has the study's section only. The comparison, the paper's claims "
                          "and the answer come from lt-run's grid: run it into a results directory, put the study "
                          "under that directory's robustness/ folder (lt-run experiment=robustness "
                          "results_dir=<results_dir>/robustness) and build the report of that directory.",
                          kind="note")]
    if not_drawn:
        coverage.append(Paragraph("Figures that could not be drawn: " + "; ".join(not_drawn) + ".", kind="warn"))
    sections = (
        Section("Robustness: success over uncertain worlds", "robustness", blocks),
        Section("Coverage: what the data holds and lacks", "coverage", tuple(coverage)),
        Section("Appendix: metric definitions", "definitions", tuple(definitions_blocks())),
    )
    subtitle = (f"Robustness study {data.experiment}: {len(rows)} draws in {len(cells)} robot x controller cells "
                f"from {data.results_dir}; no comparison runs.")
    return Document(TITLE, subtitle, sections), {"claims": {}, "not_drawn": not_drawn}


def _miss_resolution_mm(data: ReportData, scored) -> float:
    """The sensor resolution as a beam miss at the beam range (mm); 0 without a sensor model."""
    res = [float(r) for r, k in zip(scored["tie_abs"], scored["task_kind"]) if k == "euler" and r > 0]
    if not res:
        return 0.0
    ranges = [float((c.get("metrics") or {}).get("beam_range_m", 1.0)) for c in data.configs.values()]
    return max(res) * max(ranges) * 1e3


def _write_text(path: Path, text: str) -> None:
    with atomic_open(path, "w") as fh:
        fh.write(text)


def write_report(results_dir, out_dir=None, baseline_dir=None, n_jobs: int | None = None,
                 progress_stream=None) -> ReportOutputs:
    """Build the report of ``results_dir`` into ``out_dir`` (default ``reports/<experiment>``).

    Writes ``report.html`` (self-contained), ``report.pdf``, the animations
    (``animation-<robot>.gif`` and ``.mp4`` where ffmpeg exists) and, with
    ``baseline_dir``, ``baseline_changes.csv``, each atomically. ``n_jobs`` (default:
    the CPU count, at most 4) renders the figures in parallel; progress goes to
    ``progress_stream`` (default stderr).

    A results directory with no runs but a robustness study gets the report of that
    study alone.

    Raises
    ------
    lt.report.data.NoRunsError
        When a directory does not exist or holds no runs (``results_dir``: and no
        robustness study), or when a study-only ``results_dir`` is given a baseline.
    """
    import os

    from lt.report.html import render_html
    from lt.report.pdf import render_pdf

    started = time.perf_counter()
    data = load_report_data(results_dir, allow_study_only=True)
    if data.runs.empty and baseline_dir is not None:
        raise NoRunsError(f"--baseline compares runs, and results directory {str(results_dir)!r} holds a "
                          "robustness study only")
    base = load_report_data(baseline_dir) if baseline_dir is not None else None
    out = Path(out_dir) if out_dir is not None else Path("reports") / data.experiment
    out.mkdir(parents=True, exist_ok=True)
    if n_jobs is None:
        n_jobs = max(1, min(os.cpu_count() or 1, 4))
    progress = Progress(4, stream=progress_stream)
    doc, info = build_document(data, out, base, n_jobs, progress)
    html_path, pdf_path = out / "report.html", out / "report.pdf"
    _write_text(html_path, render_html(doc))
    progress.step("wrote report.html")
    pages = render_pdf(doc, pdf_path)
    if base is not None:
        changes = baseline.compare(data, base).changes
        with atomic_open(out / "baseline_changes.csv", "w") as fh:
            changes.to_csv(fh, index=False)
    progress.step(f"wrote report.pdf ({len(pages)} pages)")
    figures, animations = [], []
    for section in doc.sections:
        for block in section.blocks:
            if isinstance(block, Plot):
                figures.append((block.name, block.axes))
            elif isinstance(block, Animation):
                figures.append((block.still.name, block.still.axes))
                animations += [out / f for f in block.files]
    return ReportOutputs(html_path, pdf_path, pages, time.perf_counter() - started, tuple(data.missing),
                         info["not_drawn"], tuple(figures), tuple(animations))
