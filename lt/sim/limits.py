"""Physical limits end a run: a passive joint out of its cone, legs that collide, an
actuator at its end stop.

A real mechanism cannot pass through these, so a run that reaches one is not a tracking
result: it stops with status ``limit`` at the first sample where either the reference
(what the controller is told to reach) or the robot's true pose fails one of the robot's
physical checks (``robot.physical_checks``, of ``robot.workspace_checks()``). The Euler-angle
box and the distance from a singularity are not physical stops; the loop has its own
``singular`` status for the latter.

The check runs on the finished loop's samples. The loop is causal, so cutting its output
at the first violation gives the same samples as stopping it there.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["LimitHit", "first_limit", "stop_at_limit"]


@dataclass(frozen=True)
class LimitHit:
    """The first sample at which a physical check fails, and what failed.

    index : sample number; time : s; check : the check's name (the first of
    ``robot.physical_checks`` that fails there); source : "reference" or "robot".
    """

    index: int
    time: float
    check: str
    source: Literal["reference", "robot"]

    @property
    def message(self) -> str:
        if self.source == "reference":
            return f"not comparable: the reference leaves the workspace ({self.check}) at t = {self.time:.3f} s"
        return f"physical limit: {self.check} fails on the robot's pose at t = {self.time:.3f} s"


def _first_failure(robot, poses: np.ndarray) -> tuple[int, str] | None:
    """(first failing row, its first failing check) over finite rows of poses (n, n_dof)."""
    names = tuple(getattr(robot, "physical_checks", ()))
    if not names:
        return None  # a mechanism that declares no passive-joint or collision limits has none to violate
    checks = robot.workspace_checks()
    rows = np.flatnonzero(np.all(np.isfinite(poses), axis=1))
    if rows.size == 0:
        return None
    x = np.ascontiguousarray(poses[rows])
    failed = np.empty((rows.size, len(names)), dtype=bool)
    for c, name in enumerate(names):
        with np.errstate(invalid="ignore", divide="ignore"):
            failed[:, c] = ~np.asarray(checks[name](x), dtype=bool)
    bad = failed.any(axis=1)
    if not bad.any():
        return None
    j = int(np.argmax(bad))
    return int(rows[j]), names[int(np.argmax(failed[j]))]


def first_limit(robot, t: np.ndarray, x_d: np.ndarray, x: np.ndarray) -> LimitHit | None:
    """The first physical-limit violation of the reference or the true pose, or None.

    Parameters
    ----------
    robot : lt.robots.ParallelRobot
        The plant.
    t : ndarray (N + 1,), s
    x_d, x : ndarray (N + 1, n_dof)
        Absolute reference and true poses (NaN rows, after a stop, are skipped).
    """
    hits = []
    for source, poses in (("reference", x_d), ("robot", x)):
        found = _first_failure(robot, np.asarray(poses, float))
        if found is not None:
            hits.append(LimitHit(found[0], float(t[found[0]]), found[1], source))
    return min(hits, key=lambda h: (h.index, h.source != "reference")) if hits else None


def stop_at_limit(result, robot):
    """``result`` cut at its first physical-limit violation, with status ``limit``.

    A run that stopped for another reason before any violation keeps its status. The
    arrays keep their shapes; samples after the violation are NaN (``clipped`` False).
    """
    stop = int(np.searchsorted(result.t, result.stop_time + 1e-12, side="right")) - 1
    hit = first_limit(robot, result.t[: stop + 1], result.x_d[: stop + 1], result.x[: stop + 1])
    if hit is None:
        return result
    after = slice(hit.index + 1, None)
    cut = {}
    for name in ("x", "xdot", "x_measured", "u", "tau", "q", "condition"):
        arr = np.array(getattr(result, name), dtype=float)
        arr[after] = np.nan
        cut[name] = arr
    clipped = np.array(result.clipped)
    clipped[after] = False
    fk_iterations = np.array(result.fk_iterations)
    fk_iterations[after] = 0
    extras = dict(result.extras)
    extras["limit_check"] = hit.check
    extras["limit_source"] = hit.source
    return dataclasses.replace(result, **cut, clipped=clipped, fk_iterations=fk_iterations, status="limit",
                               message=hit.message, stop_time=float(result.t[hit.index]), extras=extras)
