"""Workspace scans and the geometric checks they share.

A workspace is the set of poses that pass every named check of a robot. The result
keeps, for each scanned pose, which checks it failed, so that a report can show why
the workspace has the shape it has.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
from numba import njit

from lt.rotations import add3, dot3, scale3, sub3

__all__ = ["WorkspaceResult", "scan", "segment_distance", "segment_distance3", "segments_farther_than", "grid",
           "cos_deg"]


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


def cos_deg(angle_deg: float) -> float:
    """cos of an angle in degrees: a cone's half-angle as the bound on a dot product."""
    return float(np.cos(np.radians(angle_deg)))


@njit(cache=True)
def segment_distance3(p0, p1, q0, q1):
    """Minimum distance between segments [p0, p1] and [q0, q1], points as 3-tuples (m).

    Closed form of the closest points with both parameters clamped to [0, 1]
    (Ericson, Real-Time Collision Detection, 5.1.9), with the degenerate cases (a point
    instead of a segment) and parallel segments handled.
    """
    d1 = sub3(p1, p0)
    d2 = sub3(q1, q0)
    r = sub3(p0, q0)
    a = dot3(d1, d1)
    e = dot3(d2, d2)
    f = dot3(d2, r)
    c = dot3(d1, r)
    b = dot3(d1, d2)
    eps = 1e-300
    denom = a * e - b * b
    s = _clamp01((b * f - c * e) / denom) if denom > 1e-14 * max(a * e, eps) else 0.0
    t = (b * s + f) / max(e, eps) if e > eps else 0.0
    t_c = _clamp01(t)
    if t != t_c or e <= eps:
        s = _clamp01((b * t_c - c) / max(a, eps))
    if a <= eps:
        s = 0.0
        t_c = 0.0 if e <= eps else _clamp01(f / max(e, eps))
    diff = sub3(add3(p0, scale3(s, d1)), add3(q0, scale3(t_c, d2)))
    return np.sqrt(dot3(diff, diff))


#: How far beyond ``gap`` the midpoint bound must place two segments for
#: ``segments_farther_than`` to answer without the closed form, m: far above the rounding
#: of either computation for points within a kilometre of the origin (about 1e-13 m), far
#: below any clearance a mechanism is built to.
BOUND_MARGIN = 1e-9


@njit(cache=True)
def segments_farther_than(p0, p1, q0, q1, gap):
    """``segment_distance3(p0, p1, q0, q1) > gap``, points as 3-tuples (m), decided by a
    bound where the bound suffices.

    Each segment is its midpoint plus s times its direction vector, |s| <= 1/2, so along
    the unit vector n from one midpoint to the other (D the difference of the midpoints)
    no two points are closer than |D| - (|d1.n| + |d2.n|) / 2: the segments are farther
    apart than that. When it exceeds gap by ``BOUND_MARGIN`` the answer is True, and the
    closed form would say so too; otherwise the closed form decides. The answer is the
    closed form's in every case; a robot's rods or legs that stand well apart are
    cleared at the cost of a few products.
    """
    m = (0.5 * (p0[0] + p1[0] - q0[0] - q1[0]), 0.5 * (p0[1] + p1[1] - q0[1] - q1[1]),
         0.5 * (p0[2] + p1[2] - q0[2] - q1[2]))
    dd = dot3(m, m)
    reach = 0.5 * (abs(dot3(sub3(p1, p0), m)) + abs(dot3(sub3(q1, q0), m)))
    # |D| - reach / |D| > gap + margin, multiplied by |D| and squared (both sides >= 0).
    lower = dd - reach
    if lower > 0.0 and lower * lower > (gap + BOUND_MARGIN) ** 2 * dd:
        return True
    return segment_distance3(p0, p1, q0, q1) > gap


@njit(cache=True)
def _clamp01(v):
    return min(max(v, 0.0), 1.0)


@njit(cache=True)
def _segment_distance_batch(P0, P1, Q0, Q1):
    out = np.empty(P0.shape[0])
    for k in range(P0.shape[0]):
        out[k] = segment_distance3((P0[k, 0], P0[k, 1], P0[k, 2]), (P1[k, 0], P1[k, 1], P1[k, 2]),
                                   (Q0[k, 0], Q0[k, 1], Q0[k, 2]), (Q1[k, 0], Q1[k, 1], Q1[k, 2]))
    return out


def segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """Minimum distance between segments [p0, p1] and [q0, q1] (``segment_distance3``), vectorised.

    All arguments have shape (..., 3) and broadcast; the result has the broadcast
    leading shape, in the units of the input (m).
    """
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (p0, p1, q0, q1)))
    lead = arrays[0].shape[:-1]
    flat = [np.ascontiguousarray(v.reshape(-1, 3)) for v in arrays]
    return _segment_distance_batch(*flat).reshape(lead)
