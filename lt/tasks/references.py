"""Reference generators for the tasks of paper sections 2 and 6.4.1.

Every task gives x_d, xdot_d and xddot_d on a time grid, analytically where possible,
as a ``Reference``. Euler-angle tasks (3-SPS-1S and 6-PUS):

- ``regulation``: omega = 0.01, phi = 1(t), psi = 3 sat(t).
- ``tracking``: omega = 0.01, phi from the arm's SMR through the pointing geometry
  (about 0.5 sin(2 pi 0.5 t)), psi = 3 sat(t) (or, optionally, psi from the geometry).
- ``paper_literal``: omega = 0.01, phi = 0.5 sin(2 pi 0.5 t), psi = 3 sat(t).
- ``tuning``: the gain-tuning task of ``lt-tune``, two sinusoids at other frequencies
  (``TuningTask``); no evaluation uses it.

sat(t) is the unit ramp clipped at 1, stretched over ``ramp_time`` (1 s): psi reaches
``psi_amplitude`` (3 rad) at 1 s, which leaves the workspace of every robot we model
(``lt.tasks.feasibility`` says where and when); the ``scaled`` option swaps in the
smaller amplitudes ``scaled_psi_amplitude`` and ``scaled_phi_scale``, and the presets
``regulation_scaled`` and ``tracking_scaled`` (``conf/task/``) are the same tasks with
``scaled`` on. 1(t) is the right-continuous unit step, 1(0) = 1. A step is a step: there is no impulse, its xdot_d and xddot_d are 0 and the
controller sees only the jump in x_d. The ramp's kink at ``ramp_time`` gives a finite
jump in xdot_d (from psi_amplitude / ramp_time to 0) and xddot_d = 0 throughout.

6-PUS position tasks (positions relative to the robot's home pose, orientation constant):
``circle`` (x-y circle at z = home + 5 cm), ``swing3d`` (3-D oscillation) and
``letter_m`` (an M through waypoints, minimum-jerk between them, so velocity and
acceleration are continuous). Euler-angle tasks emitted for a 6-dof robot hold x, y, z
at home (0 relative, zero rates).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

import numpy as np

from lt.config import check_scalar_fields
from lt.tasks.disturbance import Disturbance, to_plain_dict
from lt.tasks.pointing import pointing_angles_path, pointing_rates
from lt.tasks.signals import EULER_NAMES, POSE6_NAMES, POSITION_NAMES, Generator, Reference, hermite, time_grid
from lt.tasks.task_settings import (
    CircleTask,
    LetterMTask,
    PaperLiteralTask,
    RegulationTask,
    Swing3DTask,
    TrackingTask,
    TuningTask,
    _Task,
)

__all__ = ["EULER_NAMES", "POSE6_NAMES", "Reference", "TASKS", "task_from_config", "make_reference"]


TASKS: dict[str, type[_Task]] = {
    cls.name: cls
    for cls in (RegulationTask, TrackingTask, PaperLiteralTask, CircleTask, Swing3DTask, LetterMTask, TuningTask)
}


def task_from_config(cfg):
    """The task settings named by ``cfg["name"]`` (a dict or OmegaConf node).

    A preset (``regulation_scaled``) names the task it sets, ``type: regulation``.

    Raises
    ------
    ValueError
        For an unknown task name (listing the known ones), an unknown key, or a bad value;
        the message names the key.
    """
    if isinstance(cfg, _Task):
        return cfg
    d = to_plain_dict(cfg, "task")
    name = d.pop("name", None)
    kind = d.pop("type", name)
    if kind not in TASKS:
        key = "type" if kind != name else "name"
        raise ValueError(f"task.{key} {kind!r} is not a known task; known: {sorted(TASKS)}")
    cls = TASKS[kind]
    d["name"] = str(name)
    known = {f.name for f in fields(cls) if f.init}
    for key in d:
        if key not in known:
            raise ValueError(f"task.{key} is not a key of task {name!r} (known: {sorted(known)})")
    if cls is LetterMTask and "waypoints" in d:
        d["waypoints"] = tuple(tuple(w) for w in d["waypoints"])
    return cls(**check_scalar_fields(cls, d, "task"))


# ------------------------------------------------------------------------- assembling


def _check_names(names: Sequence[str], task) -> tuple[str, ...]:
    names = tuple(names)
    allowed = set(POSE6_NAMES)
    for n in names:
        if n not in allowed:
            raise ValueError(f"pose_names contains {n!r}; known coordinates: {POSE6_NAMES}")
    if task.kind == "position" and not set(POSITION_NAMES) <= set(names):
        raise ValueError(
            f"task {task.name!r} moves x, y, z and needs a 6-dof robot; pose_names = {names}"
        )
    if task.kind == "euler" and not set(EULER_NAMES) <= set(names):
        raise ValueError(f"task {task.name!r} needs omega, phi, psi in pose_names = {names}")
    return names


def _assemble(names, euler, position):
    """Columns in ``names`` order from (m, 3) Euler and position triples (or None: hold 0)."""
    m = (euler or position)[0].shape[0]
    out = []
    for i in range(3):
        cols = []
        for n in names:
            if n in EULER_NAMES:
                src, j = euler, EULER_NAMES.index(n)
            else:
                src, j = position, POSITION_NAMES.index(n)
            cols.append(np.zeros(m) if src is None else src[i][:, j])
        out.append(np.stack(cols, -1))
    return tuple(out)


def _analytic_generator(task, names) -> Generator:
    if task.kind == "euler":
        return lambda t: _assemble(names, task.euler_signals(t), None)
    orient = np.asarray(task.orientation)

    def gen(t):
        z = np.zeros((t.size, 3))
        euler = (np.broadcast_to(orient, (t.size, 3)), z, z)
        return _assemble(names, euler, task.position_signals(t))

    return gen


def _tracking_generator(task: TrackingTask, names, arm_cfg, arm_trajectory, arm_disturbance):
    from lt.tasks.arm_sim import smr_trajectory
    from lt.tasks.serial_arm import arm_from_config

    if arm_trajectory is None:
        arm_trajectory = smr_trajectory(arm_from_config(arm_cfg), task.duration, disturbance=arm_disturbance)
    tr = arm_trajectory
    if tr.t[-1] < task.duration - 1e-9:
        raise ValueError(
            f"the arm trajectory ends at {tr.t[-1]} s, before task.duration = {task.duration} s"
        )
    if tr.status != "ok":
        raise ValueError(f"the arm simulation failed ({tr.status}: {tr.message})")
    grid = time_grid(task.duration, task.dt)
    if len(tr.t) == len(grid) and np.allclose(tr.t, grid):
        p, v, a = tr.position, tr.velocity, tr.acceleration
    else:
        p, v, a = hermite(tr.t, tr.position, tr.velocity, tr.acceleration, grid)
    origin = np.asarray(task.tracker_origin)
    x = pointing_angles_path(p, origin, task.omega, task.beam_axis, initial=task.branch_hint)
    xd, xdd = pointing_rates(x, p, v, a, origin, task.beam_axis)
    g = task.phi_gain
    # Columns 1 (phi) and, with psi_source = "pointing", 2 (psi) come from the geometry.
    geo = [1, 2] if task.psi_source == "pointing" else [1]
    scale = np.array([1.0, g, 1.0])
    y, yd, ydd = (arr * scale for arr in (x, xd, xdd))

    def gen(t):
        om, ps = task._omega_psi(t)
        gv, gd, ga = hermite(grid, y, yd, ydd, t)
        e = [np.stack([om[i], np.zeros_like(t), ps[i]], -1) for i in range(3)]
        for i, src in enumerate((gv, gd, ga)):
            e[i][:, geo] = src[:, geo]
        return _assemble(names, tuple(e), None)

    return gen, grid


def make_reference(
    task,
    pose_names: Sequence[str] = EULER_NAMES,
    *,
    arm=None,
    arm_trajectory=None,
    arm_disturbance: Disturbance | None = None,
) -> Reference:
    """Build the reference of a task on its time grid.

    Parameters
    ----------
    task : mapping, OmegaConf node or task dataclass
        ``conf/task/*.yaml``; ``name`` picks the task (see ``TASKS``).
    pose_names : sequence of str
        The robot's pose coordinates, e.g. ``EULER_NAMES`` (3-SPS-1S) or ``POSE6_NAMES``
        (6-PUS). Coordinates a task does not move are held at home (0, zero rates).
    arm : mapping, OmegaConf node or ArmConfig, optional
        ``tracking`` only: the welding arm (``conf/arm/*.yaml``); default ``conf/arm/welding.yaml``.
    arm_trajectory : ArmTrajectory, optional
        ``tracking`` only: use this SMR trajectory instead of simulating (or loading) one.
    arm_disturbance : Disturbance, optional
        ``tracking`` only: floor torque acting on the arm while it is simulated.

    Returns
    -------
    Reference
        Sampled at t_k = k dt, with a ``generator`` for evaluation at any t.
    """
    task = task_from_config(task)
    names = _check_names(pose_names, task)
    if isinstance(task, TrackingTask):
        gen, grid = _tracking_generator(task, names, arm, arm_trajectory, arm_disturbance)
    else:
        gen, grid = _analytic_generator(task, names), time_grid(task.duration, task.dt)
    x, xd, xdd = gen(grid)
    return Reference(
        t=grid, names=names, x_d=x, xdot_d=xd, xddot_d=xdd, task=task.name, generator=gen,
        allow_singular_start=task.allow_singular_start,
    )
