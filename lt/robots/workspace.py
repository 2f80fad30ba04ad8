"""Workspace scans and the geometric checks they share.

A workspace is the set of poses that pass every named check of a robot. The result
keeps, for each scanned pose, which checks it failed, so that a report can show why
the workspace has the shape it has.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

__all__ = ["WorkspaceResult", "scan", "segment_distance", "grid"]


@dataclass(frozen=True)
class WorkspaceResult:
    """Outcome of a workspace scan.

    Attributes
    ----------
    poses : ndarray of shape (n, n_dof)
        Every scanned pose.
    failed : ndarray of bool, shape (n, n_checks)
        ``failed[j, c]`` is True when pose j fails check ``check_names[c]``.
    check_names : tuple of str
    cell_volume : float
        The volume one scanned pose stands for, in ``volume_unit``.
    volume_unit : str
        ``"rad^3"`` for orientation workspaces, ``"m^3"`` for position workspaces.
    """

    poses: np.ndarray
    failed: np.ndarray
    check_names: tuple[str, ...]
    cell_volume: float
    volume_unit: str

    @property
    def inside(self) -> np.ndarray:
        """Boolean mask of shape (n,): the pose passes every check."""
        return ~self.failed.any(axis=1)

    @property
    def points(self) -> np.ndarray:
        """The poses inside the workspace, shape (k, n_dof)."""
        return self.poses[self.inside]

    @property
    def volume(self) -> float:
        """Estimated workspace volume in ``volume_unit`` (inside count x cell volume)."""
        return float(self.inside.sum() * self.cell_volume)

    @property
    def rejected_by(self) -> np.ndarray:
        """The first failed check's name for each pose, "" for poses inside."""
        first = np.argmax(self.failed, axis=1)
        names = np.array(self.check_names, dtype=object)[first]
        names[self.inside] = ""
        return names

    def rejection_counts(self) -> dict[str, int]:
        """How many scanned poses each check rejects (a pose may fail several)."""
        return {name: int(n) for name, n in zip(self.check_names, self.failed.sum(axis=0))}


def grid(lower, upper, n) -> tuple[np.ndarray, float]:
    """A regular grid over the box [lower, upper] with n points per axis.

    Returns the points, shape (n**d, d), and the volume of one cell (box volume / n**d),
    so that ``inside_count * cell`` estimates the volume of a region of the box.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    if lower.shape != upper.shape or lower.ndim != 1:
        raise ValueError(f"grid bounds must be 1-D of equal length, got {lower.shape} and {upper.shape}")
    if np.any(upper <= lower):
        raise ValueError(f"grid upper bounds must exceed lower bounds: {lower} .. {upper}")
    n = int(n)
    if n < 2:
        raise ValueError(f"grid needs at least 2 points per axis, got n={n}")
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(lower, upper)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, lower.size)
    return pts, float(np.prod(upper - lower) / n ** lower.size)


def scan(
    poses: np.ndarray,
    checks: Mapping[str, Callable[[np.ndarray], np.ndarray]],
    cell_volume: float,
    volume_unit: str,
    chunk: int = 200_000,
) -> WorkspaceResult:
    """Run every check over the poses in chunks; each check returns a pass mask (n,)."""
    names = tuple(checks)
    failed = np.empty((poses.shape[0], len(names)), dtype=bool)
    for start in range(0, poses.shape[0], chunk):
        block = poses[start : start + chunk]
        for c, name in enumerate(names):
            failed[start : start + chunk, c] = ~checks[name](block)
    return WorkspaceResult(poses, failed, names, cell_volume, volume_unit)


def segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Minimum distance between segments [p0, p1] and [q0, q1], vectorised.

    All arguments have shape (..., 3) and broadcast; the result has the broadcast
    leading shape, in the units of the input (m). Closed form of the closest points
    with both parameters clamped to [0, 1] (parallel segments handled).
    """
    d1 = np.asarray(p1) - p0
    d2 = np.asarray(q1) - q0
    r = np.asarray(p0) - q0
    a = np.einsum("...i,...i", d1, d1)
    e = np.einsum("...i,...i", d2, d2)
    f = np.einsum("...i,...i", d2, r)
    c = np.einsum("...i,...i", d1, r)
    b = np.einsum("...i,...i", d1, d2)
    eps = 1e-300
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        # Ericson, Real-Time Collision Detection, 5.1.9, with the degenerate cases
        # (a point instead of a segment) folded in by safe divisions.
        s = np.where(denom > 1e-14 * np.maximum(a * e, eps), np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = np.where(e > eps, (b * s + f) / np.maximum(e, eps), 0.0)
        t_c = np.clip(t, 0.0, 1.0)
        s = np.where((t != t_c) | (e <= eps), np.clip((b * t_c - c) / np.maximum(a, eps), 0.0, 1.0), s)
        s = np.where(a <= eps, 0.0, s)
        t_c = np.where(a <= eps, np.clip(f / np.maximum(e, eps), 0.0, 1.0), t_c)
        t_c = np.where((a <= eps) & (e <= eps), 0.0, t_c)
    diff = (np.asarray(p0) + s[..., None] * d1) - (np.asarray(q0) + t_c[..., None] * d2)
    return np.sqrt(np.einsum("...i,...i", diff, diff))
