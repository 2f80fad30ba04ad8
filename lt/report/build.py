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

import lt.robots
from lt.io import atomic_open
from lt.report import claims as claims_mod
from lt.report import figures, setup, tables
from lt.report.animation import animate
from lt.report.data import COMBO, ReportData, combo_label, load_report_data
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
    text_cell,
)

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
    """What ``write_report`` wrote: the paths, the PDF page count and the build time (s)."""

    html: Path
    pdf: Path
    pages: int
    seconds: float
    missing: tuple
    not_drawn: tuple


def _kv(mapping: dict) -> str:
    return "; ".join(f"{k} = {v}" for k, v in mapping.items())


def _param_table(title: str, mapping: dict, name: str) -> Table:
    rows = tuple((text_cell(k), text_cell(v)) for k, v in mapping.items())
    return Table(("parameter (SI units)", "value"), rows, title, name=name)


# ----------------------------------------------------------------------------- sections
def _summary(data: ReportData, scored) -> list:
    blocks = []
    rows = []
    for (robot, task, dist), group in scored.groupby(["robot", "task", "disturbance"], sort=False):
        order = tables.ranked(group)
        best = order.iloc[0]
        fin = order[order["finished"]]
        if len(fin) >= 2:
            ratio = fin.iloc[1]["score"] / fin.iloc[0]["score"] if fin.iloc[0]["score"] > 0 else math.inf
            runner = f"{fin.iloc[1]['ctrl']} (x{fmt(ratio)})"
        else:
            runner = "-"
        rows.append((text_cell(robot), text_cell(task), text_cell(dist),
                     Cell(best["ctrl"] if best["finished"] else "none finished",
                          tone="good" if best["finished"] else "bad"),
                     text_cell(fmt(best["score"] * 1e3) if best["finished"] else "-"),
                     text_cell(runner), text_cell(fmt(best.get("miss_rms_mm")) if best["finished"] else "-"),
                     text_cell(f"{int(group['finished'].sum())}/{len(group)}")))
    paper_only = scored[scored["ctrl"] != "ctc"]
    for robot in data.values("robot"):
        n_groups = scored[scored.robot == robot].groupby(["task", "disturbance"]).ngroups
        for label, frame in (("all five controllers", scored), ("the paper's four (without our ctc baseline)",
                                                                 paper_only)):
            wins = []
            for _, group in frame[frame.robot == robot].groupby(["task", "disturbance"], sort=False):
                best = tables.ranked(group).iloc[0] if len(group) else None
                if best is not None and best["finished"]:
                    wins.append(best["ctrl"])
            if not wins:
                blocks.append(Paragraph(f"{robot}, {label}: no controller finished any task.", kind="warn"))
                continue
            counts = {c: wins.count(c) for c in dict.fromkeys(wins)}
            top = max(counts, key=counts.get)
            blocks.append(Paragraph(f"{robot}, among {label}: {top} has the lowest score in {counts[top]} of the "
                                    f"{n_groups} task x disturbance groups (wins: {_kv(counts)}; groups where no "
                                    f"controller finished: {n_groups - len(wins)})."))
    # Robots compared where both ran the same orientation task: the beam miss of each one's best run.
    shared = []
    for (task, dist), group in scored[scored["task_kind"] == "euler"].groupby(["task", "disturbance"], sort=False):
        per = {}
        for robot, sub in group.groupby("robot"):
            fin = sub[sub["finished"]]
            per[robot] = float(fin["miss_rms_mm"].min()) if len(fin) else math.inf
        if len(per) >= 2:
            shared.append((task, dist, per))
    if shared:
        lines = []
        better = {}
        for task, dist, per in shared:
            b = min(per, key=per.get)
            better[b] = better.get(b, 0) + 1
            lines.append(f"{task}/{dist}: " + ", ".join(f"{r} {fmt(v) if math.isfinite(v) else 'no finished run'}"
                                                       for r, v in per.items()))
        top = max(better, key=better.get)
        blocks.append(Paragraph(f"Robot against robot on the orientation tasks both ran (best controller's RMS beam "
                                f"miss at 1 m, mm): {top} is better in {better[top]} of {len(shared)} cases. "
                                + "; ".join(lines) + "."))
    blocks.append(Paragraph(
        "How sure: every run is one deterministic simulation (fixed seed; the controllers' model equals the plant, "
        "model_mismatch = 1), so there is no sampling error to quote. The uncertainty lies in the model and task "
        "readings (PAPER_NOTES.md). The evidence for a ranking is its margin (the runner-up's score over the best, "
        "below) and whether the same controller wins with the disturbance on and off and on the printed and "
        "in-workspace task variants (Ranking table).", kind="note"))
    blocks.append(Table(("robot", "task", "disturbance", "best", "score (mrad or mm)", "runner-up (score ratio)",
                         "best's beam miss RMS (mm)", "finished"), tuple(rows),
                        "Best controller per robot, task and disturbance. " + tables.SCORE_DOC, name="summary"))
    return blocks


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


def _claims(scored) -> list:
    results = claims_mod.evaluate_claims(scored)
    tone = {claims_mod.AGREE: "good", claims_mod.DISAGREE: "bad", claims_mod.NOT_COMPARABLE: "warn"}
    rows = []
    for r in results:
        w = dict(r.claim.labels)
        rows.append((text_cell(w.get("robot", ",".join(r.claim.robot))), text_cell(w.get("task", ",".join(r.claim.task))),
                     text_cell(w.get("controller", ",".join(r.claim.ctrl))), text_cell(r.claim.paper),
                     text_cell(r.measured), Cell(r.verdict, tone=tone[r.verdict]), text_cell(r.reason),
                     Cell(r.scaled_verdict or "-", tone=tone.get(r.scaled_verdict, "muted")),
                     text_cell(r.scaled_reason or "-")))
    counts = {v: sum(r.verdict == v for r in results) for v in tone}
    blocks = [Paragraph(f"{len(results)} claims: " + ", ".join(f"{n} {v}" for v, n in counts.items())
                        + ". Generated from conf/claims.yaml and the runs; the vocabulary and the thresholds that "
                          "turn the paper's words into numbers are documented there and in lt/report/claims.py. "
                          "The verdict is on the task as the paper prints it; the last two columns repeat the check "
                          "on the in-workspace variant.")]
    blocks.append(Table(("robot", "task", "controller", "paper says", "our numbers", "verdict", "reason",
                         "in-workspace variant", "variant reason"), tuple(rows),
                        "Paper versus measured, one row per claim of the paper's summary table.", name="claims"))
    return blocks, counts


def _robot(data: ReportData, kind: str):
    rows = data.runs[data.runs["robot_kind"] == kind]
    if len(rows):
        cfg = dict(data.configs[rows["run_id"].iloc[0]].get("robot", {}))
        try:
            return lt.robots.from_config(cfg), str(cfg.get("name", kind))
        except ValueError:
            pass
    return lt.robots.make(kind), kind


def _figures(data: ReportData, not_drawn: list) -> list:
    blocks = []
    sps, sps_name = _robot(data, "3sps")
    pus, pus_name = _robot(data, "6pus")

    def plot(fig, caption, name, what):
        if fig is None:
            not_drawn.append(what)
            blocks.append(Paragraph(f"Not drawn: {what}.", kind="warn"))
        else:
            blocks.append(Plot(fig, caption, name))

    blocks.append(Paragraph("Workspaces and singularities (model data, computed from the robots' parameters)."))
    plot(figures.workspace_3sps(sps, f"3-SPS-1S ({sps_name}) orientation workspace"),
         "3-SPS-1S orientation workspace: the grid poses that pass all five checks (leg lengths, leg collisions, "
         "Euler limits, joint cones, distance from singularity), and how many each check rejects.", "ws-3sps",
         "3-SPS-1S workspace")
    for robot_name in (sps_name, pus_name):
        fig, note = figures.ga_workspaces(data.results_dir, robot_name, f"Fig. 3 analogue: {robot_name} conventional "
                                                                        "vs GA-optimised workspace")
        if fig is None:
            blocks.append(Paragraph(note, kind="note"))
            not_drawn.append(f"Fig. 3 for {robot_name} ({note})")
        else:
            blocks.append(Plot(fig, f"Conventional and GA-optimised workspace of {robot_name} (lt-optimize). {note}",
                               f"ga-{robot_name}"))
    plot(figures.workspace_6pus(pus, f"Fig. 6 analogue: 6-PUS ({pus_name}) workspace and singular loci"),
         "6-PUS constant-orientation workspace at the home orientation with the loci det J_q = 0 (a rod normal to "
         "its slider) and det J_x = 0, in 3-D and in the slice through the home height.", "ws-6pus",
         "6-PUS workspace and singularities")

    blocks.append(Paragraph("Responses: reference (dashed) and output Euler angles per controller, disturbance off "
                            "(blue) and on (red) (Figs. 9-12 analogues)."))
    for robot in data.values("robot"):
        for task in data.values("task"):
            sub = data.select(robot=robot, task=task)
            if sub.empty or sub["task_kind"].iloc[0] != "euler":
                continue
            plot(figures.euler_figure(data, robot, task, f"{robot}, {task}: Euler angles"),
                 f"{robot}, task {task}: reference and measured Euler angles (rad) per controller.",
                 f"euler-{robot}-{task}", f"Euler angles for {robot}/{task} (no timeseries)")
    pos_tasks = [t for t in data.values("task") if not data.select(task=t).empty
                 and data.select(task=t)["task_kind"].iloc[0] == "position"]
    if pos_tasks:
        blocks.append(Paragraph("6-PUS extra tasks (section 6.4.1): actuator forces and lengths (Figs. 13, 15, 17 "
                                "analogues) and the x-y paths."))
        for robot in data.values("robot"):
            for task in pos_tasks:
                if data.select(robot=robot, task=task).empty:
                    continue
                plot(figures.actuator_figure(data, robot, task, f"{robot}, {task}: actuator forces and lengths"),
                     f"{robot}, task {task}: actuator forces tau (N) and slider positions q (m) per controller.",
                     f"act-{robot}-{task}", f"actuators for {robot}/{task}")
            xy = [t for t in ("circle", "letter_m") if t in pos_tasks]
            if xy and not data.select(robot=robot, task=xy).empty:
                plot(figures.xy_paths(data, robot, tuple(xy), f"{robot}: x-y paths"),
                     f"{robot}: platform path in the x-y plane against the reference (mm from home).",
                     f"xy-{robot}", f"x-y paths for {robot}")
    else:
        not_drawn.append("6-PUS extra tasks (no circle / swing3d / letter_m runs)")
        blocks.append(Paragraph("No 6-PUS extra-task runs (circle, swing3d, letter_m): Figs. 13, 15, 17 and the "
                                "x-y paths are not drawn.", kind="warn"))

    blocks.append(Paragraph("Fuzzy rule bases: F-PD control surfaces over (e, de/dt) and F-SMC curves over s, "
                            "normalised universes."))
    for name, fig in figures.fuzzy_figures():
        blocks.append(Plot(fig, f"Rule base {name} (conf/ctrl/rules/{name}.yaml).", f"fuzzy-{name}"))

    fig, stats = figures.fk_validation({sps_name: sps, pus_name: pus}, "Forward kinematics: warm vs cold start")
    text = "; ".join(f"{name} {key}: {s[key][2].mean() * 100:.1f} % converged, mean {s[key][1].mean():.1f} iterations"
                     for name, s in stats.items() for key in ("warm", "cold"))
    blocks.append(Plot(fig, "Forward-kinematics validation on 1000 workspace poses (robot.sample_workspace): the "
                            "pose error and the Newton-Raphson iterations, warm start (the network on the known "
                            f"assembly branch) against a cold start from the home pose. {text}.", "fk"))

    tracking = [t for t in data.values("task") if t.startswith("tracking")
                or data.select(task=t)["task_kind"].iloc[0] == "position"]
    for robot in data.values("robot"):
        mine = [t for t in tracking if not data.select(robot=robot, task=t).empty]
        if mine:
            plot(figures.beam_miss(data, robot, mine, f"{robot}: beam miss distance"),
                 f"{robot}: the beam's miss distance from its target at 1 m over time (mm, log scale), per tracking "
                 "task and disturbance.", f"miss-{robot}", f"beam miss for {robot}")
    return blocks


def _animations(data: ReportData, scored, not_drawn: list) -> list:
    blocks = []
    for robot in data.values("robot"):
        sub = scored[scored["robot"] == robot]
        order = [t for t in data.values("task") if t.startswith("tracking")] + list(data.values("task"))
        chosen = None
        for task in dict.fromkeys(order):
            cand = sub[(sub["task"] == task) & sub["finished"]].sort_values(["disturbance", "rank"], ascending=[True, True])
            cand = cand[[not data.timeseries(r).empty for r in cand["run_id"]]]
            if len(cand):
                chosen = cand.sort_values("rank").iloc[0]
                break
        if chosen is None:
            not_drawn.append(f"animation of {robot} (no finished run with a timeseries)")
            blocks.append(Paragraph(f"No animation of {robot}: no finished run with a timeseries.", kind="warn"))
            continue
        cfg = data.configs[chosen["run_id"]]
        robot_obj = lt.robots.from_config(dict(cfg["robot"]))
        axis = (cfg.get("task") or {}).get("beam_axis", (1.0, 0.0, 0.0))
        label = f"{robot}, {chosen['ctrl']}, {chosen['task']}, {chosen['disturbance']}"
        gif, strip = animate(robot_obj, data.timeseries(chosen["run_id"]), chosen["pose_names"], label, beam_axis=axis)
        if gif is None:
            not_drawn.append(f"animation of {robot}")
            continue
        note = "" if chosen["task"].startswith("tracking") else " (no finished tracking run; another task is shown)"
        blocks.append(Animation(gif, strip, f"{label}: the best-ranked finished run{note}. Grey: base and slider "
                                            "rails; blue: legs or rods; orange: platform; red: the beam (0.25 m).",
                                f"anim-{robot}"))
    return blocks


def _coverage(data: ReportData, not_drawn: list) -> list:
    blocks = [Paragraph(f"{len(data.runs)} runs in {data.results_dir}. Grid found in the data: "
                        + "; ".join(f"{k}: {', '.join(data.values(k))}" for k in COMBO) + ".")]
    if data.missing:
        blocks.append(Paragraph(f"{len(data.missing)} combinations of that grid are missing from the data: "
                                + "; ".join(combo_label(c) for c in data.missing) + ".", kind="warn"))
    else:
        blocks.append(Paragraph("No combination of the grid is missing (apart from those left out on purpose)."))
    if data.left_out:
        blocks.append(Table(("robot", "controller", "task", "disturbance", "why absent"),
                            tuple(tuple(text_cell(v) for v in c) for c in data.left_out),
                            "Combinations absent on purpose.", name="left-out"))
    dup = data.runs.groupby(list(COMBO)).size()
    dup = dup[dup > 1]
    if len(dup):
        blocks.append(Paragraph("Combinations with more than one run (different configs or code versions; each is "
                                "shown as its own row): " + "; ".join(f"{combo_label(k)} ({n})" for k, n in dup.items())
                                + ".", kind="note"))
    if not_drawn:
        blocks.append(Paragraph("Sections or figures that could not be drawn: " + "; ".join(not_drawn) + ".",
                                kind="warn"))
    return blocks


def build_document(data: ReportData) -> tuple[Document, dict]:
    """The report for one results directory, and a summary (claim counts, gaps)."""
    scored = tables.with_scores(data.runs)
    not_drawn: list[str] = []
    claim_blocks, counts = _claims(scored)
    fig_blocks = _figures(data, not_drawn)
    anim_blocks = _animations(data, scored, not_drawn)
    sections = [
        Section("Summary: which robot and controller", "summary", tuple(_summary(data, scored))),
        Section("Setup", "setup", tuple(_setup(data))),
        Section("Comparison tables", "comparison",
                tuple([Paragraph(tables.SCORE_DOC)] + tables.comparison_tables(data, scored)
                      + [tables.ranking_table(scored)])),
        Section("Paper versus measured", "claims", tuple(claim_blocks)),
        Section("Figures", "figures", tuple(fig_blocks)),
        Section("Animation", "animation", tuple(anim_blocks)),
        Section("Infeasibility and failures", "failures", (tables.failure_table(scored),)),
        Section("Coverage: what the data holds and lacks", "coverage", tuple(_coverage(data, not_drawn))),
    ]
    subtitle = (f"Experiment {data.experiment}: {len(data.runs)} runs from {data.results_dir}; "
                f"{len(data.missing)} grid combinations missing; claims: "
                + ", ".join(f"{n} {v}" for v, n in counts.items()) + ".")
    return Document(TITLE, subtitle, tuple(sections)), {"claims": counts, "not_drawn": tuple(not_drawn)}


def _write_text(path: Path, text: str) -> None:
    with atomic_open(path, "w") as fh:
        fh.write(text)


def write_report(results_dir, out_dir=None) -> ReportOutputs:
    """Build the report of ``results_dir`` into ``out_dir`` (default ``reports/<experiment>``).

    Writes ``report.html`` (self-contained) and ``report.pdf``, each atomically.

    Raises
    ------
    lt.report.data.NoRunsError
        When the directory does not exist or holds no runs.
    """
    from lt.report.html import render_html
    from lt.report.pdf import render_pdf

    started = time.perf_counter()
    data = load_report_data(results_dir)
    out = Path(out_dir) if out_dir is not None else Path("reports") / data.experiment
    doc, info = build_document(data)
    html_path, pdf_path = out / "report.html", out / "report.pdf"
    # HTML first: the PDF adds captions to the figures it saves.
    _write_text(html_path, render_html(doc))
    pages = render_pdf(doc, pdf_path)
    return ReportOutputs(html_path, pdf_path, pages, time.perf_counter() - started, tuple(data.missing),
                         info["not_drawn"])
