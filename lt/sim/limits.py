"""Physical limits end a run: a passive joint out of its cone, legs that collide, an
actuator at its end stop.

A real mechanism cannot pass through these, so a run that reaches one is not a tracking
result: it stops with status ``limit`` at the first sample where either the reference
(what the controller is told to reach) or the robot's true pose fails one of the robot's
physical checks (``robot.physical_checks``, compiled as ``lt.robots.kernels.physical``).
The closed loop checks every sample as it runs (``lt.sim.loop``); ``first_limit`` finds
the same sample in stored poses. The Euler-angle box and the distance from a singularity
are not physical stops; the loop has its own ``singular`` status for the latter.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = ["LimitHit", "first_limit"]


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


def first_limit(robot, t: np.ndarray, x_d: np.ndarray, x: np.ndarray) -> LimitHit | None:
    """The first physical-limit violation of the reference or the true pose, or None.

    The reference wins a tie, and the first failing check in ``robot.physical_checks``
    is named, as in the loop.

    Parameters
    ----------
    robot : lt.robots.ParallelRobot
        The plant.
    t : ndarray (N + 1,), s
    x_d, x : ndarray (N + 1, n_dof)
        Absolute reference and true poses (rows that are not finite, after a stop, are
        skipped).
    """
    names = tuple(robot.physical_checks)
    if not names:
        return None
    hits = []
    for source, poses in (("reference", x_d), ("robot", x)):
        poses = np.asarray(poses, float)
        finite = np.all(np.isfinite(poses), axis=1)
        failed = ~robot.physical_pass(poses) & finite[:, None]
        bad = failed.any(axis=1)
        if bad.any():
            j = int(np.argmax(bad))
            hits.append(LimitHit(j, float(t[j]), names[int(np.argmax(failed[j]))], source))
    return min(hits, key=lambda h: (h.index, h.source != "reference")) if hits else None
