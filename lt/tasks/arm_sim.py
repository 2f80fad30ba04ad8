"""Simulating the welding arm under its controller, and caching the SMR trajectory.

``simulate_arm`` integrates the arm of ``lt.tasks.serial_arm`` with fixed-step RK4 under
a controller from ``lt.control`` (the paper's F-SMC by default, through ``ArmPlant``,
which presents the arm to it: kind "arm", the actuators are the joints, so J = I and
tau = u) or any callable ``ctrl(t, q, qd, q_d, qd_d, qdd_d) -> tau``; the built-in
``demo_computed_torque_controller`` exists only for tests and demos. ``smr_trajectory``
caches the result as Parquet keyed by everything it depends on.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lt.io import atomic_open
from lt.tasks.disturbance import Disturbance
from lt.tasks.serial_arm import (
    JOINT_NAMES,
    ArmConfig,
    Controller,
    _accel,
    _controller_config,
    _q,
    coriolis,
    end_effector_motion,
    end_effector_position,
    gravity_torque,
    inverse_dynamics,
    joint_reference,
    mass_matrix,
    yaw_trajectory,
)

__all__ = [
    "ArmPlant",
    "ArmTrajectory",
    "arm_controller",
    "controller_identity",
    "demo_computed_torque_controller",
    "simulate_arm",
    "ideal_trajectory",
    "cache_dir",
    "trajectory_key",
    "smr_trajectory",
]

# 2: the default controller became the F-SMC, the disturbance record gained "direction".
_CACHE_FORMAT = 2


# ------------------------------------------------------------------------- simulation


def _rk4_step(f, t, h, y, a0, u1, u2):
    """One classical RK4 step of (q1, q2, qd1, qd2) with the torque (u1, u2) held.

    ``a0`` is f at the start of the step, already computed for the log.
    """

    def deriv(tt, s, acc=None):
        acc = acc if acc is not None else f(tt, s[0], s[1], s[2], s[3], u1, u2)
        return (s[2], s[3], acc[0], acc[1])

    def shift(c, k):
        return tuple(yi + c * ki for yi, ki in zip(y, k))

    k1 = deriv(t, y, a0)
    k2 = deriv(t + h / 2, shift(h / 2, k1))
    k3 = deriv(t + h / 2, shift(h / 2, k2))
    k4 = deriv(t + h, shift(h, k3))
    return tuple(
        yi + h / 6 * (d1 + 2 * d2 + 2 * d3 + d4) for yi, d1, d2, d3, d4 in zip(y, k1, k2, k3, k4)
    )




class ArmPlant:
    """The arm as a plant of ``lt.control``: M(q) qdd + h(q, qd) = tau (+ disturbance).

    Satisfies what ``lt.control.Controller`` needs of a robot: ``kind`` ("arm", the key
    of the controller's gains and rules), ``n_dof = n_act = 2``, ``force_limit`` (N m),
    ``mass_matrix``, ``bias_force`` and ``jacobian``. The actuators are the joints, so
    J = I and the generalised force u is the joint torque tau.

    Parameters
    ----------
    cfg : ArmConfig
    """

    kind = "arm"
    pose_names = JOINT_NAMES
    actuator_names = ("tau1", "tau2")

    def __init__(self, cfg: ArmConfig):
        self.cfg = cfg

    def __repr__(self) -> str:
        return f"ArmPlant({self.cfg!r})"

    @property
    def n_dof(self) -> int:
        return 2

    @property
    def n_act(self) -> int:
        return 2

    @property
    def force_limit(self) -> np.ndarray:
        """Largest |tau| per joint, N m."""
        return np.full(2, self.cfg.force_limit)

    @property
    def home_pose(self) -> np.ndarray:
        """q_d(0), rad."""
        return joint_reference(np.zeros(1), self.cfg)[0][0]

    def mass_matrix(self, x) -> np.ndarray:
        """M(q), shape (..., 2, 2), kg m^2."""
        return mass_matrix(x, self.cfg.p)

    def bias_force(self, x, xdot) -> np.ndarray:
        """h = C(q, qd) qd + g(q), shape (..., 2), N m."""
        C = coriolis(x, xdot, self.cfg.p)
        return np.einsum("...ij,...j->...i", C, _q(xdot)) + gravity_torque(x, self.cfg.p, self.cfg.gravity)

    def jacobian(self, x) -> np.ndarray:
        """The identity, shape (..., 2, 2): qdot_actuator = qd."""
        return np.broadcast_to(np.eye(2), _q(x).shape[:-1] + (2, 2)).copy()

    def base_acceleration_force(self, t: float, x, a) -> np.ndarray:
        """Joint torques of a uniform base acceleration a (m/s^2, base frame) at time t.

        The links' first moments in the arm's (reach, height) plane are
        S(q) = p4 (cos q1, sin q1) + p5 (cos(q1 + q2), sin(q1 + q2)) (kg m), so the
        fictitious forces have the potential V = a_plane . S(q), with a_plane the
        components of a along the reach direction (cos yaw, sin yaw, 0) and e_z, and
        Q = -dV/dq. a = g e_z gives -g(q), the gravity torque, as it must. The component
        normal to the arm's plane loads the (stiff, prescribed) yaw drive and is dropped.

        Returns
        -------
        ndarray of shape (..., 2), N m
        """
        q = _q(x)
        a = np.asarray(a, dtype=float)
        yaw = yaw_trajectory(float(t), self.cfg)[0]
        a_r = a[0] * math.cos(yaw) + a[1] * math.sin(yaw)
        a_z = a[2]
        p4, p5 = self.cfg.p[3], self.cfg.p[4]
        s1, c1 = np.sin(q[..., 0]), np.cos(q[..., 0])
        s12, c12 = np.sin(q[..., 0] + q[..., 1]), np.cos(q[..., 0] + q[..., 1])
        q2 = -(-a_r * p5 * s12 + a_z * p5 * c12)
        q1 = -(-a_r * p4 * s1 + a_z * p4 * c1) + q2
        return np.stack([q1, q2], -1)


def controller_identity(controller_cfg) -> str:
    """The cache identity of an ``lt.control`` controller config (canonical JSON)."""
    return "lt.control:" + json.dumps(_controller_config(controller_cfg), sort_keys=True, separators=(",", ":"))


def arm_controller(cfg: ArmConfig, controller_cfg=None) -> Controller:
    """The arm's controller from ``lt.control``, as a ``ctrl(t, q, qd, q_d, qd_d, qdd_d)``.

    Parameters
    ----------
    cfg : ArmConfig
    controller_cfg : mapping, optional
        A controller config for ``lt.control.from_config``; default ``cfg.controller``
        (the F-SMC of ``conf/arm/welding.yaml``).

    Returns
    -------
    Controller
        Samples at the controller's rate with zero-order hold, clips tau to
        ``cfg.force_limit``; ``ctrl.controller`` is the ``lt.control.Controller`` and
        ``ctrl.controller_id`` its cache identity.
    """
    from lt.control import from_config

    spec = _controller_config(cfg.controller if controller_cfg is None else controller_cfg)
    return _wrap(from_config(spec, ArmPlant(cfg)), controller_identity(spec))


def _wrap(controller, identity: str | None) -> Controller:
    """An ``lt.control.Controller`` as an arm callable: u, then the clipping stage."""
    controller.reset()

    def ctrl(t, q, qd, q_d, qd_d, qdd_d):
        u = controller(t, q, qd, q_d, qd_d, qdd_d)
        return controller.actuator_forces(q, u).tau

    ctrl.controller = controller
    if identity is not None:
        ctrl.controller_id = identity
    return ctrl


def demo_computed_torque_controller(cfg: ArmConfig) -> Controller:
    """A computed-torque controller on the nominal model, for tests and demos only.

    tau = M(q) (qdd_d + kd (qd_d - qd) + kp (q_d - q)) + C(q, qd) qd + g(q), with the
    gains ``cfg.kp`` (1/s^2) and ``cfg.kd`` (1/s). The project's arm controller is the
    fuzzy sliding-mode controller of the controllers package, passed in by the caller.
    """
    p, g, kp, kd = cfg.p, cfg.gravity, cfg.kp, cfg.kd

    def ctrl(t, q, qd, q_d, qd_d, qdd_d):
        v = qdd_d + kd * (qd_d - qd) + kp * (q_d - q)
        return inverse_dynamics(q, qd, v, p, g)

    ctrl.controller_id = f"demo_computed_torque(kp={kp!r},kd={kd!r})"
    return ctrl


@dataclass(frozen=True, eq=False)
class ArmTrajectory:
    """A simulated arm run; every array has n rows whatever the status.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times, s (multiples of ``dt``).
    position, velocity, acceleration : ndarray (n, 3)
        True (drifted) SMR motion in the arm base frame: m, m/s, m/s^2.
    nominal_position : ndarray (n, 3)
        SMR position from the nominal kinematics (what the arm believes), m.
    yaw : ndarray (n,)
        Base yaw, rad.
    q, qd, qdd : ndarray (n, 2)
        Joint states: rad, rad/s, rad/s^2.
    q_d : ndarray (n, 2)
        Joint reference, rad.
    tau : ndarray (n, 2)
        Controller torque held over [t_k, t_k+1), N m.
    status : {"ok", "diverged"}
    message : str
        Empty when ok; after a divergence the remaining rows are NaN.
    """

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    nominal_position: np.ndarray
    yaw: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q_d: np.ndarray
    tau: np.ndarray
    status: str = "ok"
    message: str = ""

    _COLUMNS = {
        "position": ("x", "y", "z"),
        "velocity": ("vx", "vy", "vz"),
        "acceleration": ("ax", "ay", "az"),
        "nominal_position": ("x_nominal", "y_nominal", "z_nominal"),
        "q": ("q1", "q2"),
        "qd": ("qd1", "qd2"),
        "qdd": ("qdd1", "qdd2"),
        "q_d": ("q1_d", "q2_d"),
        "tau": ("tau1", "tau2"),
    }

    def columns(self) -> dict[str, np.ndarray]:
        """Flat columns (t, yaw, x, y, z, vx, ...) for a table."""
        out = {"t": self.t, "yaw": self.yaw}
        for attr, names in self._COLUMNS.items():
            arr = getattr(self, attr)
            for i, name in enumerate(names):
                out[name] = arr[:, i]
        return out

    @classmethod
    def from_columns(cls, cols, status: str = "ok", message: str = "") -> ArmTrajectory:
        kw = {"t": np.asarray(cols["t"], float), "yaw": np.asarray(cols["yaw"], float)}
        for attr, names in cls._COLUMNS.items():
            kw[attr] = np.stack([np.asarray(cols[n], float) for n in names], -1)
        return cls(**kw, status=status, message=message)


def _joint_disturbance(cfg: ArmConfig, disturbance):
    """The disturbance as a fast d(t, q1, q2) -> (2,) joint torque, N m."""
    if disturbance is None:
        return lambda _t, _a, _b: (0.0, 0.0)
    if not isinstance(disturbance, Disturbance):
        return lambda tt, _a, _b: disturbance(tt)
    if disturbance.kind == "base_motion":
        plant = ArmPlant(cfg)
        return lambda tt, a1, a2: disturbance.generalised_force(tt, plant, (a1, a2))
    # J = I, so both injection points give the same torque; the scalar-time form is the
    # fast one, as it is called at every RK4 stage.
    fn = disturbance.as_callable(JOINT_NAMES)
    if fn is None:
        return lambda _t, _a, _b: (0.0, 0.0)
    return lambda tt, _a, _b: fn(tt)


def simulate_arm(
    cfg: ArmConfig,
    duration: float,
    controller: Controller | None = None,
    disturbance: Disturbance | Callable[[float], np.ndarray] | None = None,
    q0=None,
    qd0=None,
    max_joint_rate: float = 1e3,
) -> ArmTrajectory:
    """Simulate the arm with fixed-step RK4 and a sampled controller.

    At each t_k = k dt the controller is called once with the state and the reference;
    its torque is held over the step (zero-order hold). The floor disturbance, a physical
    force, is evaluated at every RK4 stage.

    Parameters
    ----------
    cfg : ArmConfig
    duration : float
        Simulated time in s, > 0; n = round(duration / dt) + 1 samples.
    controller : Controller or lt.control.Controller, optional
        ``ctrl(t, q, qd, q_d, qd_d, qdd_d) -> tau`` (N m), or an ``lt.control``
        controller built for ``ArmPlant(cfg)`` (reset, and its output clipped to the force
        limit). Default: ``arm_controller(cfg)``, the F-SMC of ``cfg.controller``.
    disturbance : Disturbance or callable t -> (2,), optional
        Joint torque (N m): a callable of t, or a ``Disturbance`` (``sinusoid`` on the
        axes ("q1", "q2"), or ``base_motion`` through ``ArmPlant.base_acceleration_force``).
    q0, qd0 : array-like of shape (2,), optional
        Initial state; default q_d(0) + ``cfg.initial_joint_error`` and qd_d(0).
    max_joint_rate : float
        |qd| above this (rad/s) marks the run as diverged.

    Returns
    -------
    ArmTrajectory
    """
    duration = float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    dt = cfg.dt
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    q_d, qd_d, qdd_d = joint_reference(t, cfg)
    if controller is None:
        ctrl = arm_controller(cfg)
    elif hasattr(controller, "actuator_forces"):
        ctrl = _wrap(controller, None)
    else:
        ctrl = controller
    dist = _joint_disturbance(cfg, disturbance)
    p, g = cfg.p, cfg.gravity

    q = np.full((n, 2), np.nan)
    qd = np.full((n, 2), np.nan)
    qdd = np.full((n, 2), np.nan)
    tau = np.full((n, 2), np.nan)
    x = np.array(q_d[0] + cfg.initial_joint_error if q0 is None else q0, dtype=float)
    v = np.array(qd_d[0] if qd0 is None else qd0, dtype=float)
    q1, q2, w1, w2 = float(x[0]), float(x[1]), float(v[0]), float(v[1])
    status, message = "ok", ""

    def f(tt, a1, a2, b1, b2, u1, u2):
        d = dist(tt, a1, a2)
        return _accel(a1, a2, b1, b2, u1 + d[0], u2 + d[1], p, g)

    for k in range(n):
        tk = float(t[k])
        finite = all(math.isfinite(s) for s in (q1, q2, w1, w2))
        # Bounds as well as finiteness: an unstable loop can stay finite for a long time.
        if not finite or max(abs(w1), abs(w2)) > max_joint_rate:
            status, message = "diverged", f"joint state left bounds at t = {tk:.6g} s"
            break
        qk, vk = np.array([q1, q2]), np.array([w1, w2])
        u = np.asarray(ctrl(tk, qk, vk, q_d[k], qd_d[k], qdd_d[k]), dtype=float).reshape(-1)
        if u.shape != (2,) or not np.all(np.isfinite(u)):
            status, message = "diverged", f"controller returned {u!r} at t = {tk:.6g} s"
            break
        u1, u2 = float(u[0]), float(u[1])
        q[k], qd[k], tau[k] = qk, vk, u
        a1, a2 = f(tk, q1, q2, w1, w2, u1, u2)
        qdd[k] = (a1, a2)
        if k == n - 1:
            break
        q1, q2, w1, w2 = _rk4_step(f, tk, dt, (q1, q2, w1, w2), (a1, a2), u1, u2)

    yaw, yaw_d, yaw_dd = yaw_trajectory(t, cfg)
    dr = cfg.drift
    true_ll = tuple(np.add(cfg.link_lengths, dr.link_length_errors))
    offs = np.asarray(dr.joint_offsets[1:])
    pos, vel, acc = end_effector_motion(
        yaw + dr.joint_offsets[0], yaw_d, yaw_dd, q + offs, qd, qdd, true_ll, cfg.shoulder_height
    )
    nominal = end_effector_position(yaw, q, cfg.link_lengths, cfg.shoulder_height)
    return ArmTrajectory(
        t=t, position=pos, velocity=vel, acceleration=acc, nominal_position=nominal,
        yaw=yaw, q=q, qd=qd, qdd=qdd, q_d=q_d, tau=tau, status=status, message=message,
    )


def ideal_trajectory(cfg: ArmConfig, duration: float) -> ArmTrajectory:
    """The SMR motion of a perfectly tracking arm, q = q_d(t), with no simulation.

    A smooth, exactly differentiated baseline (a simulated arm's acceleration jumps by
    O(dt) at each sample because its torque is held): for tests and for separating the
    tracker's errors from the arm's. tau is the nominal inverse dynamics, drift applies.
    """
    duration = float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    t = np.arange(int(round(duration / cfg.dt)) + 1) * cfg.dt
    q, qd, qdd = joint_reference(t, cfg)
    yaw, yaw_d, yaw_dd = yaw_trajectory(t, cfg)
    dr = cfg.drift
    true_ll = tuple(np.add(cfg.link_lengths, dr.link_length_errors))
    pos, vel, acc = end_effector_motion(
        yaw + dr.joint_offsets[0], yaw_d, yaw_dd, q + np.asarray(dr.joint_offsets[1:]),
        qd, qdd, true_ll, cfg.shoulder_height,
    )
    return ArmTrajectory(
        t=t, position=pos, velocity=vel, acceleration=acc,
        nominal_position=end_effector_position(yaw, q, cfg.link_lengths, cfg.shoulder_height),
        yaw=yaw, q=q, qd=qd, qdd=qdd, q_d=q, tau=inverse_dynamics(q, qd, qdd, cfg.p, cfg.gravity),
    )


# ----------------------------------------------------------------------------- cache


def cache_dir() -> Path:
    """Cache root: ``$LT_CACHE_DIR``, else ``~/.cache/lt``."""
    root = os.environ.get("LT_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "lt"


def trajectory_key(
    cfg: ArmConfig, duration: float, disturbance: Disturbance | None, controller_id: str
) -> str:
    """Content hash (hex, 20 chars) of everything the SMR trajectory depends on."""
    payload = {
        "format": _CACHE_FORMAT,
        "arm": cfg.to_dict(),
        "duration": float(duration),
        "disturbance": (disturbance or Disturbance()).to_dict(),
        "controller": str(controller_id),
    }
    blob = json.dumps(payload, sort_keys=True, separators=(",", ":")).encode()
    return hashlib.sha256(blob).hexdigest()[:20]


def _read_cached(path: Path, key: str) -> ArmTrajectory | None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
        meta = table.schema.metadata or {}
        if meta.get(b"lt.key", b"").decode() != key:
            return None
        cols = {name: table.column(name).to_numpy() for name in table.column_names}
        return ArmTrajectory.from_columns(
            cols,
            status=meta.get(b"lt.status", b"ok").decode(),
            message=meta.get(b"lt.message", b"").decode(),
        )
    except (OSError, pa.ArrowException, KeyError, ValueError):
        # A truncated or foreign file is the same as no file: recompute it.
        return None


def _write_cached(path: Path, key: str, traj: ArmTrajectory, record: dict) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table(traj.columns())
    table = table.replace_schema_metadata(
        {
            "lt.key": key,
            "lt.format": str(_CACHE_FORMAT),
            "lt.status": traj.status,
            "lt.message": traj.message,
            "lt.config": json.dumps(record, sort_keys=True),
        }
    )
    with atomic_open(path) as fh:
        pq.write_table(table, fh)


def smr_trajectory(
    cfg: ArmConfig,
    duration: float,
    *,
    disturbance: Disturbance | None = None,
    controller: Controller | None = None,
    controller_id: str | None = None,
    use_cache: bool = True,
    root: Path | None = None,
) -> ArmTrajectory:
    """The SMR trajectory of an arm run, cached as Parquet keyed by a config hash.

    Parameters
    ----------
    cfg : ArmConfig
    duration : float
        s.
    disturbance : Disturbance, optional
        Floor torque on the arm's joints.
    controller : Controller, optional
        Default: ``arm_controller(cfg)``, the F-SMC of ``cfg.controller``.
    controller_id : str, optional
        Identifies ``controller`` in the cache key (e.g. its class and gains). A custom
        controller without an id is simulated but never cached, since its output cannot
        be keyed. The ids of ``arm_controller`` (its config as canonical JSON) and of
        the demo controller are built in; ``cfg.controller`` is in the key as well.
    use_cache : bool
        False always simulates and writes nothing.
    root : Path, optional
        Cache root; default ``cache_dir()``. Files go to ``root / "arm"``.

    Returns
    -------
    ArmTrajectory
    """
    if controller is None:
        controller = arm_controller(cfg)
        controller_id = controller.controller_id
    if controller_id is None:
        controller_id = getattr(controller, "controller_id", None)
    if not use_cache or controller_id is None:
        return simulate_arm(cfg, duration, controller, disturbance)
    key = trajectory_key(cfg, duration, disturbance, controller_id)
    path = (root or cache_dir()) / "arm" / f"smr_{key}.parquet"
    if path.exists():
        cached = _read_cached(path, key)
        if cached is not None:
            return cached
    traj = simulate_arm(cfg, duration, controller, disturbance)
    record = {
        "arm": cfg.to_dict(),
        "duration": float(duration),
        "disturbance": (disturbance or Disturbance()).to_dict(),
        "controller": controller_id,
    }
    _write_cached(path, key, traj, record)
    return traj
