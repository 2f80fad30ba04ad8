"""What the design optimisation writes: the optimised preset, the workspace points and
their figure, each file written atomically."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from lt.io import write_bytes_atomic
from lt.optimize.space import DesignSpace

__all__ = ["write_parquet_atomic", "preset_mapping", "preset_yaml", "workspace_frame", "plot_workspaces"]


def write_parquet_atomic(frame, path: Path) -> None:
    """``frame.to_parquet`` with the same atomic-replace guarantee."""
    import io

    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    write_bytes_atomic(path, buf.getvalue())


def preset_mapping(space: DesignSpace, x, decimals: int = 6) -> dict:
    """The optimised design as a robot preset: defaults on the conventional preset,
    ``name: <preset>_optimized`` and the changed fields rounded to ``decimals``."""
    changes = {}
    for key, value in space.changes(x).items():
        changes[key] = [round(v, decimals) for v in value] if isinstance(value, list) else round(value, decimals)
    return {"defaults": [space.preset, "_self_"], "name": f"{space.preset}_optimized", **changes}


def preset_yaml(mapping: Mapping, header: str = "") -> str:
    """YAML text of a preset mapping, with ``header`` lines as leading comments."""
    from omegaconf import OmegaConf

    comments = "".join(f"# {line}\n" for line in header.splitlines())
    return comments + OmegaConf.to_yaml(OmegaConf.create(dict(mapping)))


def workspace_frame(results: Mapping, pose_names) -> object:
    """The inside points of several workspace scans as one long table.

    Parameters
    ----------
    results : mapping of str to WorkspaceResult
        e.g. ``{"conventional": ws0, "optimized": ws1}``.
    pose_names : sequence of str
        Column names of the pose coordinates (rad or m).

    Returns
    -------
    pandas.DataFrame
        Columns ``design`` and the pose names, one row per inside point.
    """
    import pandas as pd

    frames = []
    for design, ws in results.items():
        frame = pd.DataFrame(ws.points, columns=list(pose_names))
        frame.insert(0, "design", design)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def _points(value) -> np.ndarray:
    pts = value.points if hasattr(value, "points") else np.asarray(value, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 3:
        raise ValueError(f"workspace points must have shape (k, >= 3), got {pts.shape}")
    return pts[:, :3]


def plot_workspaces(conventional, optimized, labels=("omega (rad)", "phi (rad)", "psi (rad)"),
                    titles=("conventional", "optimised")):
    """Fig. 3: the conventional and the optimised workspace side by side.

    Parameters
    ----------
    conventional, optimized : WorkspaceResult or array-like of shape (k, >= 3)
        Workspace scans, or their inside points; the first three coordinates are drawn
        (the Euler angles of the wrist; the positions x, y, z of the 6-PUS).
    labels : three str
        Axis labels with units.
    titles : two str

    Returns
    -------
    matplotlib.figure.Figure
        Built without pyplot (no global state, rendered by Agg on ``savefig``).
    """
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    sets = [_points(conventional), _points(optimized)]
    both = np.vstack(sets) if sum(len(s) for s in sets) else np.zeros((1, 3))
    lo, hi = both.min(axis=0), both.max(axis=0)
    fig = Figure(figsize=(11, 5), layout="constrained")
    for k, (pts, title) in enumerate(zip(sets, titles)):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=2, alpha=0.5, c=pts[:, 2], cmap="viridis")
        # Shared limits, so the two panels compare by eye.
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_zlabel(labels[2])
        ax.set_title(f"{title} ({len(pts)} points)")
    return fig
