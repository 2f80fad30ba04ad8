"""The report's figures, drawn from the stored runs and from the robot models.

Every function returns a ``matplotlib.figure.Figure`` bound to the Agg canvas (no
pyplot state, nothing shown), or None when the data to draw it is absent. Signals come
from the stored timeseries (``lt.store.load_timeseries``); workspaces, singular loci,
forward-kinematics statistics and fuzzy surfaces are model data, computed here.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullLocator

from lt.control.fuzzy import RuleBase
from lt.report.data import ANGLE_NAMES, POSITION_NAMES, ReportData, records

__all__ = [
    "RULE_BASES",
    "beam_miss",
    "fk_validation",
    "fuzzy_figures",
    "miss_series",
    "new_figure",
    "one_legend",
    "plot_rule_base",
    "stopped_note",
    "thin_series",
    "workspace_3sps",
    "workspace_6pus",
    "xy_paths",
]

RULE_BASES = ("fpd_3sps", "fpd_6pus", "fsmc_3sps", "fsmc_6pus")
# Scatter plots are vector in the PDF: a few thousand points keep pages light.
_MAX_POINTS = 3000


def new_figure(width: float, height: float, title: str = "", fixed: bool = False) -> Figure:
    """A Figure on the Agg canvas; ``fixed`` uses fixed margins instead of the constrained
    layout (which costs about half the drawing time of a grid of log-scale panels)."""
    if fixed:
        fig = Figure(figsize=(width, height))
        top = 1.0 - (0.55 if title else 0.3) / height
        fig.subplots_adjust(left=0.75 / width, right=1.0 - 0.2 / width, bottom=0.55 / height, top=top,
                            wspace=0.9 / max(width / 4.0, 1.0), hspace=0.6 / max(height / 2.6, 1.0))
    else:
        fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    if title:
        fig.suptitle(title, fontsize=11, y=1.0 - 0.12 / height, va="top")
    return fig


def fixed_spacing(fig: Figure, rows: int, cols: int, vgap: float = 0.8, hgap: float = 0.9) -> None:
    """Gaps between a fixed-margin figure's panels of ``vgap`` and ``hgap`` inches (room for
    a title above and tick labels below every panel)."""
    p = fig.subplotpars
    w, h = fig.get_figwidth() * (p.right - p.left), fig.get_figheight() * (p.top - p.bottom)
    ax_h = max((h - vgap * (rows - 1)) / rows, 0.5)
    ax_w = max((w - hgap * (cols - 1)) / cols, 0.5)
    fig.subplots_adjust(hspace=vgap / ax_h, wspace=hgap / ax_w)


def one_legend(axes, **kwargs) -> None:
    """One legend for a grid of panels whose lines share their labels (a controller has
    one colour in every panel), in the first panel: each label once, in the order drawn.

    A legend per panel repeats the same entries and costs a third of the drawing time
    of a grid of time series.
    """
    handles: dict = {}
    flat = list(np.ravel(axes))
    for ax in flat:
        for line in ax.get_lines():
            label = str(line.get_label())
            if not label.startswith("_"):
                handles.setdefault(label, line)
    if handles:
        flat[0].legend(list(handles.values()), list(handles), **kwargs)


def stopped_note(ax, rows) -> None:
    """List in a panel those of its runs (``rows``: records with ``ctrl``, ``status`` and
    ``stop_time``) that did not finish: one line per status and stop time, e.g.
    "limit at 0.19 s: pid, smc"."""
    by: dict = {}
    for row in rows:
        if row["status"] != "ok":
            by.setdefault(f"{row['status']} at {float(row['stop_time']):.2g} s", []).append(str(row["ctrl"]))
    lines = ["stopped early:"]
    for what, cs in by.items():  # four controllers a line keep the note inside its panel
        lines += [f"  {what}: {', '.join(cs[:4])}"] + [f"    {', '.join(cs[k:k + 4])}" for k in range(4, len(cs), 4)]
    if by:
        ax.text(0.01, 0.99, "\n".join(lines),
                transform=ax.transAxes, ha="left", va="top", fontsize=6, color="#a11d1d")


def thin_series(t: np.ndarray, y: np.ndarray, n: int = 2500) -> tuple[np.ndarray, np.ndarray]:
    """At most about ``n`` samples of a signal, for drawing: of each run of consecutive
    samples its smallest and its largest value, in time order. A spike or the envelope
    of a fast oscillation survives, which keeping every k-th sample would lose or alias."""
    m = len(t)
    if m <= n:
        return t, y
    k = int(np.ceil(2 * m / n))
    runs = m // k
    block = y[: runs * k].reshape(runs, k)
    lo = np.argmin(np.where(np.isnan(block), np.inf, block), axis=1)
    hi = np.argmax(np.where(np.isnan(block), -np.inf, block), axis=1)
    start = np.arange(runs) * k
    idx = np.concatenate([np.column_stack([start + np.minimum(lo, hi), start + np.maximum(lo, hi)]).ravel(),
                          np.arange(runs * k, m)])
    return t[idx], y[idx]


def _thin(points: np.ndarray, n: int = _MAX_POINTS, seed: int = 0) -> np.ndarray:
    if len(points) <= n:
        return points
    return points[np.sort(np.random.default_rng(seed).choice(len(points), n, replace=False))]


def workspace_3sps(robot, title: str, n: int = 31) -> Figure:
    """The wrist's orientation workspace (all five checks) and what limits it."""
    ws = robot.workspace(n=n)
    fig = new_figure(10, 4.6, title)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    pts = _thin(ws.points)
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=2, c=pts[:, 2], cmap="viridis", alpha=0.6, rasterized=False)
    ax.set_xlabel("omega (rad)")
    ax.set_ylabel("phi (rad)")
    ax.set_zlabel("psi (rad)")
    ax.set_title(f"inside: {ws.inside.sum()} of {len(ws.poses)} grid poses, {ws.volume:.3g} {ws.volume_unit}",
                 fontsize=9)
    bx = fig.add_subplot(1, 2, 2)
    counts = ws.rejection_counts()
    bx.barh(list(counts), [100 * v / len(ws.poses) for v in counts.values()], color="C1")
    bx.set_xlabel("grid poses rejected (%)")
    bx.set_ylabel("workspace check")
    bx.set_title("what bounds the workspace (a pose may fail several checks)", fontsize=9)
    return fig


def workspace_6pus(robot, title: str, n: int = 21) -> Figure:
    """Fig. 6: the constant-orientation workspace and the loci det J_q = 0, det J_x = 0."""
    ws = robot.workspace(n=n)
    sing = robot.singularities(n=n)
    fig = new_figure(10, 4.8, title)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    pts = _thin(ws.points)
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=2, color="C0", alpha=0.35, label="workspace")
    for locus, color, label in ((sing.jq_points, "C3", "det J_q = 0"), (sing.jx_points, "k", "det J_x = 0")):
        p = _thin(locus, 1500)
        if len(p):
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=3, color=color, label=f"{label} ({len(locus)})")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"home orientation; {ws.volume * 1e6:.3g} cm^3 inside", fontsize=9)
    bx = fig.add_subplot(1, 2, 2)
    # A slice through the home height shows the loci against the workspace boundary.
    z0 = robot.home_pose[2]
    zs = np.unique(ws.poses[:, 2])
    zc = zs[np.argmin(np.abs(zs - z0))]
    sl = np.isclose(ws.poses[:, 2], zc)
    bx.scatter(ws.poses[sl & ws.inside, 0], ws.poses[sl & ws.inside, 1], s=6, color="C0", alpha=0.4,
               label="workspace")
    zsg = np.unique(sing.poses[:, 2])
    zcs = zsg[np.argmin(np.abs(zsg - z0))]
    for mask, color, label in ((sing.jq_singular, "C3", "det J_q = 0"), (sing.jx_singular, "k", "det J_x = 0")):
        m = mask & np.isclose(sing.poses[:, 2], zcs)
        bx.scatter(sing.poses[m, 0], sing.poses[m, 1], s=8, color=color, label=label)
    bx.set_aspect("equal")
    bx.set_xlabel("x (m)")
    bx.set_ylabel("y (m)")
    bx.set_title(f"slice z = {zc:.3f} m", fontsize=9)
    bx.legend(fontsize=7)
    return fig


def _series(data: ReportData, rid: str):
    ts = data.timeseries(rid)
    return None if ts.empty else ts


def xy_paths(data: ReportData, robot: str, tasks: tuple, title: str) -> Figure | None:
    """The platform's x-y path against the reference (positions relative to home, mm)."""
    present = [t for t in tasks if not data.select(robot=robot, task=t).empty]
    if not present:
        return None
    fig = new_figure(5 * len(present), 4.8, title, fixed=True)
    fixed_spacing(fig, 1, len(present))
    axes = fig.subplots(1, len(present), squeeze=False)[0]
    for ax, task in zip(axes, present):
        runs = data.select(robot=robot, task=task)
        ref_drawn = False
        for k, row in enumerate(records(runs)):
            ts = _series(data, row["run_id"])
            if ts is None or "x_x" not in ts:
                continue
            home = np.asarray(data.configs[row["run_id"]].get("robot", {}).get("home_pose", [0, 0, 0]), float)[:2]
            ref_x, ref_y, x, y = (ts[c].to_numpy(float) for c in ("ref_x", "ref_y", "x_x", "x_y"))
            if not ref_drawn:
                ax.plot(1e3 * (ref_x - home[0]), 1e3 * (ref_y - home[1]), "k--", lw=1.2, label="reference")
                ref_drawn = True
            lab = f"{row['ctrl']} {row['disturbance']}" + ("" if row["status"] == "ok" else f" ({row['status']})")
            ax.plot(1e3 * (x - home[0]), 1e3 * (y - home[1]), lw=0.8, color=f"C{k % 10}", label=lab)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(task, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, loc="upper right")
    return fig


def plot_rule_base(rule_base: RuleBase, points: int = 101) -> Figure:
    """Draw the control surface (two inputs) or curve (one input) of a rule base.

    Parameters
    ----------
    rule_base : RuleBase
        One or two inputs.
    points : int
        Samples per input axis on [-1, 1].

    Returns
    -------
    matplotlib.figure.Figure
        A figure bound to the Agg canvas (no pyplot state, nothing shown); a filled
        contour map with a colour bar for two inputs, a curve for one.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from lt.control.fuzzy_inference import UNIVERSE

    if rule_base.n_inputs not in (1, 2):
        raise ValueError(
            f"can draw rule bases with 1 or 2 inputs, {rule_base.name!r} has {rule_base.n_inputs}"
        )
    if points < 2:
        raise ValueError(f"points must be at least 2, got {points}")
    grid = np.linspace(UNIVERSE[0], UNIVERSE[1], points)
    fig = Figure(figsize=(5.5, 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    out_name = rule_base.output.name
    if rule_base.n_inputs == 1:
        ax.plot(grid, rule_base.evaluate(grid[:, None]), color="C0")
        ax.axhline(0.0, color="0.7", linewidth=0.8)
        ax.axvline(0.0, color="0.7", linewidth=0.8)
        ax.set_xlabel(f"{rule_base.inputs[0].name} (normalised)")
        ax.set_ylabel(f"{out_name} (normalised)")
        ax.set_xlim(*UNIVERSE)
        ax.grid(True, alpha=0.3)
    else:
        first, second = np.meshgrid(grid, grid, indexing="ij")
        surface = rule_base.evaluate(np.column_stack([first.ravel(), second.ravel()]))
        surface = surface.reshape(first.shape)
        filled = ax.contourf(second, first, surface, levels=21, cmap="RdBu_r")
        ax.contour(second, first, surface, levels=filled.levels[::4], colors="k", linewidths=0.5)
        fig.colorbar(filled, ax=ax, label=f"{out_name} (normalised)")
        ax.set_xlabel(f"{rule_base.inputs[1].name} (normalised)")
        ax.set_ylabel(f"{rule_base.inputs[0].name} (normalised)")
        ax.set_aspect("equal")
    ax.set_title(rule_base.description or rule_base.name)
    return fig


def fuzzy_figures() -> list[tuple[str, Figure]]:
    """The F-PD control surfaces and F-SMC curves of the four rule bases."""
    from lt.control.registry import load_rules

    out = []
    for name in RULE_BASES:
        try:
            fig = plot_rule_base(load_rules(name))
        except ValueError:
            continue
        fig.suptitle(f"rule base {name}", fontsize=10)
        out.append((name, fig))
    return out


def fk_statistics(robot, n: int = 1000, seed: int = 0) -> dict:
    """Forward kinematics on ``n`` workspace poses: warm start (the network on the known
    branch) against a cold start (Newton from the home pose).

    Returns
    -------
    dict
        ``warm``/``cold``: (errors in m or rad as max |x - x_true|, iterations, converged mask).
    """
    x = robot.sample_workspace(n, seed=seed)
    q = robot.inverse_kinematics(x)
    out = {}
    for name, kwargs in (("warm", dict(branch=robot.branch_of(x))), ("cold", dict(guess=robot.home_pose))):
        res = robot.solve_forward_kinematics(q, **kwargs)
        err = np.max(np.abs(np.asarray(res.x) - x), axis=-1)
        out[name] = (err, np.asarray(res.iterations), np.asarray(res.converged))
    return out


def fk_validation(robots: dict, title: str, n: int = 1000) -> tuple[Figure, dict]:
    """Histograms of the pose error and the Newton iterations, warm against cold start."""
    fig = new_figure(10, 3.2 * len(robots) + 0.6, title, fixed=True)
    fixed_spacing(fig, len(robots), 2)
    axes = fig.subplots(len(robots), 2, squeeze=False)
    stats = {}
    for i, (name, robot) in enumerate(robots.items()):
        s = fk_statistics(robot, n)
        stats[name] = s
        for key, color in (("warm", "C0"), ("cold", "C1")):
            err, it, conv = s[key]
            e = np.log10(np.clip(err, 1e-16, None))
            axes[i, 0].hist(e, bins=40, alpha=0.6, color=color, histtype="stepfilled",
                            label=f"{key}: {conv.mean() * 100:.1f} % converged, median {np.median(err):.1e}")
            axes[i, 1].hist(it, bins=np.arange(-0.5, max(int(it.max()), 1) + 1.5), alpha=0.6, color=color,
                            histtype="stepfilled",
                            label=f"{key}: mean {it.mean():.1f}")
        axes[i, 0].set_xlabel("log10 max |x_fk - x_true| (m or rad)")
        axes[i, 0].set_ylabel(f"{name}: poses")
        axes[i, 1].set_xlabel("Newton-Raphson iterations")
        axes[i, 1].set_ylabel(f"{name}: poses")
        for ax in axes[i]:
            ax.legend(fontsize=7)
            ax.grid(True, alpha=0.3)
    return fig, stats


def miss_series(data: ReportData, row) -> tuple[np.ndarray, np.ndarray] | None:
    """The beam miss distance over time (s, mm) from a run's stored poses.

    The same construction as ``lt.sim.experiment.miss_distance``: the target is where
    the reference pose's beam reaches at ``metrics.beam_range_m``, the miss is its
    distance from the actual beam (``lt.tasks.pointing.miss_distance``).
    """
    from lt.tasks import pointing

    ts = _series(data, row["run_id"])
    if ts is None:
        return None
    cfg = data.configs.get(row["run_id"], {})
    names = list(row["pose_names"])
    if not all(f"x_{n}" in ts for n in ANGLE_NAMES):
        return None
    beam_range = float((cfg.get("metrics") or {}).get("beam_range_m", 1.0))
    axis = np.asarray((cfg.get("task") or {}).get("beam_axis", pointing.E_X), float)
    home = np.asarray((cfg.get("robot") or {}).get("home_pose", np.zeros(len(names))), float)
    pos = [n for n in POSITION_NAMES if n in names]

    def columns(names):  # one column at a time: a list of columns costs pandas an index lookup
        return np.column_stack([ts[c].to_numpy(float) for c in names])

    ref_ang = columns([f"ref_{n}" for n in ANGLE_NAMES])
    act_ang = columns([f"x_{n}" for n in ANGLE_NAMES])
    if pos:
        ref_org = columns([f"ref_{n}" for n in pos]) - home[:3]
        act_org = columns([f"x_{n}" for n in pos]) - home[:3]
    else:
        ref_org = act_org = np.zeros((len(ts), 3))
    target = ref_org + beam_range * pointing.beam_direction(ref_ang, axis)
    miss = np.full(len(ts), np.nan)
    ok = np.all(np.isfinite(act_ang), axis=1) & np.all(np.isfinite(act_org), axis=1)
    miss[ok] = pointing.miss_distance(act_ang[ok], act_org[ok], target[ok], axis)
    return ts["t"].to_numpy(float), 1e3 * miss


def beam_miss(data: ReportData, robot: str, tasks: list[str], title: str) -> Figure | None:
    """The beam miss distance (mm, log scale) over time for each controller."""
    from lt.report.compare_figures import ctrl_color, not_run_reason

    present = [t for t in tasks if not data.select(robot=robot, task=t).empty]
    dists = data.values("disturbance")
    if not present:
        return None
    fig = new_figure(10, 2.9 * len(present) + 0.6, title, fixed=True)
    fixed_spacing(fig, len(present), len(dists))
    axes = fig.subplots(len(present), len(dists), squeeze=False, sharey=True)
    order = data.values("ctrl")
    drawn = False
    for i, task in enumerate(present):
        for j, dist in enumerate(dists):
            ax = axes[i, j]
            drawn_rows = []
            for row in records(data.select(robot=robot, task=task, disturbance=dist)):
                series = miss_series(data, row)
                if series is None:
                    continue
                t, m = thin_series(*series)
                ax.plot(t, np.clip(m, 1e-6, None), lw=0.8, label=row["ctrl"], color=ctrl_color(row["ctrl"], order))
                drawn_rows.append(row)
                drawn = True
            ax.set_title(f"{task}, disturbance {dist}", fontsize=9)
            ax.set_xlabel("t (s)")
            ax.set_ylabel("beam miss at 1 m (mm)")
            if ax.lines:
                ax.set_yscale("log")
                ax.yaxis.set_major_locator(LogLocator(numticks=7))
                ax.yaxis.set_minor_locator(NullLocator())
                stopped_note(ax, drawn_rows)
            else:
                why = sorted({not_run_reason(data, (robot, c, task, dist)) for c in data.values("ctrl")})
                ax.set_axis_off()
                ax.text(0.5, 0.5, f"{task}, disturbance {dist}: not run ({'; '.join(why)})", transform=ax.transAxes,
                        ha="center", va="center", fontsize=8, color="#8a5a00", wrap=True)
            ax.grid(True, alpha=0.3)
            # Shared, but the panel beside it may be switched off: every panel labels its own scale.
            ax.tick_params(labelleft=True)
    one_legend(axes, fontsize=6, loc="lower right", ncol=2)
    return fig if drawn else None
