"""Model figures of the robots the runs used, as report-data builders (``FigureJob``s).

Each builder takes the ``ReportData`` first, rebuilds the robot from the runs' stored
config (so a worker process needs only the results directory), and returns a Figure.

Fig. 3 (the GA's workspaces) comes from one of two sources, in this order:
``<results_dir>/optimize/<robot>/workspaces.parquet`` when ``lt-optimize`` ran into the
results directory; otherwise the GA-optimised preset shipped with the package
(``conf/robot/<robot>_optimized.yaml``, written by ``lt-optimize``), whose workspace and
the conventional one are computed here on the same grid. ``ga_source`` says which, or
why neither exists.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

import lt.robots
from lt.config import conf_dir
from lt.report.data import ReportData

__all__ = ["GA_GRID", "fk_figure", "fuzzy_figure", "ga_figure", "ga_source", "robot_of", "robots_in",
           "workspace_figure"]

#: Grid points per axis of the workspaces Fig. 3 computes from a shipped preset.
GA_GRID = 25


def robots_in(data: ReportData) -> list[str]:
    """The robot presets of the runs, in the report's order."""
    return data.values("robot")


def robot_of(data: ReportData, name: str):
    """The robot of preset ``name`` as the runs configured it (or the preset itself)."""
    rows = data.runs[data.runs["robot"] == name]
    if len(rows):
        cfg = dict(data.configs[rows["run_id"].iloc[0]].get("robot", {}))
        try:
            return lt.robots.from_config(cfg)
        except ValueError:
            pass
    return lt.robots.make(name)


def has_positions(robot) -> bool:
    return "x" in tuple(robot.pose_names)


def workspace_figure(data: ReportData, name: str):
    """The workspace of one robot: Euler angles for a wrist, positions and singular loci otherwise."""
    from lt.report import figures

    robot = robot_of(data, name)
    if has_positions(robot):
        return figures.workspace_6pus(robot, f"Fig. 6 analogue: {name} workspace and singular loci")
    return figures.workspace_3sps(robot, f"{name} orientation workspace")


def ga_source(results_dir, name: str) -> tuple[str, str]:
    """(source, note) of Fig. 3 for robot preset ``name``: source "results", "preset" or ""."""
    folder = Path(results_dir) / "optimize" / name
    if (folder / "workspaces.parquet").is_file():
        note = "From lt-optimize's output in the results directory"
        summary = folder / "summary.json"
        if summary.is_file():
            try:
                s = json.loads(summary.read_text())
                note += (f": volume {s.get('conventional_volume', float('nan')):.4g} -> "
                         f"{s.get('optimized_volume', float('nan')):.4g} {s.get('volume_unit', '')} "
                         f"(x{s.get('volume_gain', float('nan')):.3g})")
            except (OSError, ValueError, TypeError):
                pass
        return "results", note + "."
    preset = conf_dir() / "robot" / f"{name}_optimized.yaml"
    if preset.is_file():
        header = " ".join(line.lstrip("# ").strip() for line in preset.read_text().splitlines()[:3]
                          if line.startswith("#"))
        return "preset", (f"From the GA-optimised preset shipped as conf/robot/{preset.name} ({header}); both "
                          f"workspaces computed here on a {GA_GRID}-point grid.")
    return "", (f"Fig. 3 for {name} is not drawn: no GA output in {folder} and no shipped preset "
                f"conf/robot/{name}_optimized.yaml. Run lt-optimize with results_dir={results_dir} "
                f"(optimize={name} for a robot other than the default).")


def ga_figure(data: ReportData, name: str):
    """Fig. 3: the conventional and the GA-optimised workspace of one robot preset."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from lt.optimize import plot_workspaces
    from lt.report.figures import _thin

    source, _ = ga_source(data.results_dir, name)
    if source == "results":
        frame = pd.read_parquet(Path(data.results_dir) / "optimize" / name / "workspaces.parquet")
        cols = [c for c in frame.columns if c != "design"][:3]
        conv = frame.loc[frame["design"] == "conventional", cols].to_numpy(float)
        opt = frame.loc[frame["design"] != "conventional", cols].to_numpy(float)
        units = "m" if cols and cols[0] in ("x", "y", "z") else "rad"
        labels = tuple(f"{c} ({units})" for c in cols)
    elif source == "preset":
        conventional = robot_of(data, name)
        optimised = lt.robots.make(f"{name}_optimized")
        conv = conventional.workspace(n=GA_GRID).points
        opt = optimised.workspace(n=GA_GRID).points
        names = list(conventional.pose_names)[:3]
        units = "m" if names[0] in ("x", "y", "z") else "rad"
        labels = tuple(f"{c} ({units})" for c in names)
    else:
        return None
    fig = plot_workspaces(_thin(np.asarray(conv)), _thin(np.asarray(opt)), labels=labels)
    FigureCanvasAgg(fig)
    fig.suptitle(f"Fig. 3 analogue: {name} conventional and GA-optimised workspaces", fontsize=11)
    return fig


def fuzzy_figure(name: str):
    """One fuzzy rule base (F-PD surface or F-SMC curve)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from lt.control.registry import load_rules
    from lt.report.figures import plot_rule_base

    fig = plot_rule_base(load_rules(name))
    FigureCanvasAgg(fig)
    fig.suptitle(f"rule base {name}", fontsize=10)
    return fig


def fk_figure(data: ReportData, n: int = 1000):
    """Forward-kinematics validation, warm against cold start, for every robot of the runs."""
    from lt.report.figures import fk_validation

    robots = {name: robot_of(data, name) for name in robots_in(data)}
    fig, _ = fk_validation(robots, "Forward kinematics: warm vs cold start", n=n)
    return fig
