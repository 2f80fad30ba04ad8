"""Is a reference inside the robot's workspace? Checked before any simulation.

Every sample x_d(t_k) of a ``Reference`` is put through every workspace check of the
robot (``robot.workspace_checks()``: leg lengths or slider stroke, collisions, joint
cones, Euler-angle limits and the distance from a singularity), each check called once
on all samples. The answer is data: a ``Feasibility`` that a simulator stores in the
run's record. An infeasible reference may still be run; it is flagged, never clipped.

Position coordinates of a reference are relative to the robot's home pose (see
``lt.tasks.references``), so x, y, z get the home position added before the checks;
Euler angles are absolute.

The singularity check is reported twice: with the others (it counts towards
``feasible``) and on its own as ``singular_first_time``. The default 3-SPS-1S is
singular at phi = psi = 0 for every omega, its home pose, and the paper's tracking
reference starts there (phi(0) = 0, psi(0) = 3 sat(0) = 0) and ramps away at once. With
``allow_singular_start=True`` (the task key ``allow_singular_start``) the run of singular
samples at the very start of the reference is tolerated: it is still counted and
reported, but does not make the reference infeasible. A later return to a singularity
always does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

__all__ = ["SINGULARITY_CHECK", "Feasibility", "check_feasibility", "reference_poses"]

#: The name both robots give their distance-from-singularity check.
SINGULARITY_CHECK = "singularity_distance"
_POSITION_NAMES = ("x", "y", "z")


def _frozen_map(value, key: str, kind) -> Mapping:
    try:
        d = {str(k): kind(v) for k, v in dict(value).items()}
    except (TypeError, ValueError) as exc:
        raise ValueError(f"feasibility.{key} must map check names to numbers, got {value!r}") from exc
    return MappingProxyType(d)


@dataclass(frozen=True)
class Feasibility:
    """Whether every sample of a reference lies inside the robot's workspace.

    Attributes
    ----------
    feasible : bool
        Every sample passes every check (a singular start excepted when allowed).
    first_time : float
        Time of the first sample that makes the reference infeasible, s; NaN if feasible.
    first_check : str
        The first check (in the robot's order) that this sample fails; "" if feasible.
    checks_at_first_time : tuple of str
        Every check the sample at ``first_time`` fails.
    fraction_inside : float
        Fraction of the samples that pass every check, in [0, 1].
    failing_samples : mapping of str to int
        Per check, how many samples fail it.
    first_failure_times : mapping of str to float
        Per check, the time of its first failing sample, s (NaN if none).
    singular_first_time : float
        Time of the first sample failing the singularity check, s (NaN if none), whether
        or not a singular start is allowed.
    singular_start : bool
        The first sample already fails the singularity check.
    allow_singular_start : bool
        Whether an initial run of singular samples was tolerated.
    n_samples : int
        Number of samples checked (> 0).
    robot, task : str
        The robot's preset name (its kind if it has none) and the reference's task
        name, for the record.
    """

    feasible: bool
    first_time: float
    first_check: str
    checks_at_first_time: tuple[str, ...]
    fraction_inside: float
    failing_samples: Mapping[str, int]
    first_failure_times: Mapping[str, float]
    singular_first_time: float
    singular_start: bool
    allow_singular_start: bool
    n_samples: int
    robot: str = ""
    task: str = ""
    check_names: tuple[str, ...] = field(init=False)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "failing_samples", _frozen_map(self.failing_samples, "failing_samples", int))
        set_(self, "first_failure_times", _frozen_map(self.first_failure_times, "first_failure_times", float))
        set_(self, "check_names", tuple(self.failing_samples))
        set_(self, "checks_at_first_time", tuple(str(c) for c in self.checks_at_first_time))
        if set(self.first_failure_times) != set(self.failing_samples):
            raise ValueError("feasibility.first_failure_times must name the same checks as failing_samples")
        if int(self.n_samples) <= 0:
            raise ValueError(f"feasibility.n_samples must be > 0, got {self.n_samples}")
        if not 0.0 <= float(self.fraction_inside) <= 1.0:
            raise ValueError(f"feasibility.fraction_inside must be in [0, 1], got {self.fraction_inside}")
        if self.feasible:
            if self.first_check or not math.isnan(self.first_time):
                raise ValueError("feasibility.first_check must be '' and first_time NaN when feasible")
        elif self.first_check not in self.failing_samples:
            raise ValueError(f"feasibility.first_check {self.first_check!r} is not one of {self.check_names}")

    @property
    def message(self) -> str:
        """One line for a log or a report."""
        inside = f"{100 * self.fraction_inside:.1f} % of {self.n_samples} samples inside"
        sing = ""
        if not math.isnan(self.singular_first_time):
            sing = f"; {SINGULARITY_CHECK} first fails at t = {self.singular_first_time:.4g} s"
            if self.singular_start and self.allow_singular_start:
                sing += " (a singular start, allowed)"
        if self.feasible:
            return f"feasible ({inside}{sing})"
        return f"infeasible: {self.first_check} fails first, at t = {self.first_time:.4g} s ({inside}{sing})"

    def to_dict(self) -> dict:
        """Plain, JSON-ready form for a run's record (NaN times become None)."""

        def num(v):
            return None if math.isnan(v) else float(v)

        return {
            "robot": self.robot,
            "task": self.task,
            "feasible": bool(self.feasible),
            "first_time": num(self.first_time),
            "first_check": self.first_check,
            "checks_at_first_time": list(self.checks_at_first_time),
            "fraction_inside": float(self.fraction_inside),
            "failing_samples": dict(self.failing_samples),
            "first_failure_times": {k: num(v) for k, v in self.first_failure_times.items()},
            "singular_first_time": num(self.singular_first_time),
            "singular_start": bool(self.singular_start),
            "allow_singular_start": bool(self.allow_singular_start),
            "n_samples": int(self.n_samples),
        }


def _robot_name(robot) -> str:
    """The preset name (e.g. "3sps_offset60") when the robot has one, else its kind."""
    name = getattr(getattr(robot, "params", None), "name", None)
    return str(name or getattr(robot, "kind", ""))


def reference_poses(robot, reference, relative_positions: bool = True) -> np.ndarray:
    """The reference's samples as absolute poses in the robot's coordinate order.

    Parameters
    ----------
    robot : lt.robots.Robot
        Gives ``pose_names`` and ``home_pose``.
    reference : Reference
        Its ``names`` must be the robot's pose names (in any order).
    relative_positions : bool
        Add the home position to x, y, z (the convention of ``lt.tasks.references``).

    Returns
    -------
    ndarray of shape (n, n_dof)
        m and rad.
    """
    names = tuple(robot.pose_names)
    if sorted(reference.names) != sorted(names):
        raise ValueError(
            f"reference.names {reference.names} do not match the robot's pose_names {names}"
        )
    cols = [reference.names.index(n) for n in names]
    poses = np.array(reference.x_d[:, cols], dtype=float)
    if relative_positions:
        home = np.asarray(robot.home_pose, dtype=float)
        for i, n in enumerate(names):
            if n in _POSITION_NAMES:
                poses[:, i] += home[i]
    return poses


def check_feasibility(robot, reference, *, allow_singular_start: bool | None = None,
                      relative_positions: bool = True) -> Feasibility:
    """Check every reference sample against every workspace check of the robot.

    Pure: nothing is simulated, cached or changed.

    Parameters
    ----------
    robot : lt.robots.Robot
        Needs ``workspace_checks()`` (name -> fn(poses (n, n_dof)) -> pass mask (n,)),
        ``pose_names`` and ``home_pose``; ``kind`` is recorded if present.
    reference : Reference
        From ``lt.tasks.references.make_reference`` for this robot's pose names.
    allow_singular_start : bool, optional
        Tolerate the run of samples failing ``SINGULARITY_CHECK`` that starts at the
        first sample (a reference leaving a singular home pose); see the module
        docstring. Default: the reference's own setting (the task key of that name).
    relative_positions : bool
        See ``reference_poses``.

    Returns
    -------
    Feasibility
    """
    if allow_singular_start is None:
        allow_singular_start = bool(getattr(reference, "allow_singular_start", False))
    if not isinstance(allow_singular_start, bool):
        raise ValueError(f"allow_singular_start must be true or false, got {allow_singular_start!r}")
    poses = reference_poses(robot, reference, relative_positions)
    t = np.asarray(reference.t, dtype=float)
    n = poses.shape[0]
    checks = robot.workspace_checks()
    names = tuple(checks)
    failed = np.empty((n, len(names)), dtype=bool)
    for c, name in enumerate(names):
        # Poses beyond reach give NaN actuator coordinates inside some checks; they fail.
        with np.errstate(invalid="ignore", divide="ignore"):
            ok = np.asarray(checks[name](np.ascontiguousarray(poses)), dtype=bool)
        if ok.shape != (n,):
            raise ValueError(f"workspace check {name!r} returned shape {ok.shape}, expected {(n,)}")
        failed[:, c] = ~ok

    counted = failed.copy()
    singular_first, singular_start = math.nan, False
    if SINGULARITY_CHECK in names:
        s = names.index(SINGULARITY_CHECK)
        bad = np.flatnonzero(failed[:, s])
        if bad.size:
            singular_first = float(t[bad[0]])
            singular_start = bool(bad[0] == 0)
        if allow_singular_start and singular_start:
            run = int(np.argmin(failed[:, s])) if not failed[:, s].all() else n
            counted[:run, s] = False

    any_failed = counted.any(axis=1)
    feasible = not any_failed.any()
    if feasible:
        first_time, first_check, at_first = math.nan, "", ()
    else:
        k = int(np.argmax(any_failed))
        first_time = float(t[k])
        at_first = tuple(nm for nm, f in zip(names, counted[k]) if f)
        first_check = at_first[0]
    first_times = {}
    for c, name in enumerate(names):
        bad = np.flatnonzero(failed[:, c])
        first_times[name] = float(t[bad[0]]) if bad.size else math.nan
    return Feasibility(
        feasible=feasible,
        first_time=first_time,
        first_check=first_check,
        checks_at_first_time=at_first,
        fraction_inside=float(np.mean(~failed.any(axis=1))),
        failing_samples={name: int(failed[:, c].sum()) for c, name in enumerate(names)},
        first_failure_times=first_times,
        singular_first_time=singular_first,
        singular_start=singular_start,
        allow_singular_start=allow_singular_start,
        n_samples=n,
        robot=_robot_name(robot),
        task=str(getattr(reference, "task", "")),
    )
