"""Simulating the welding arm under its controller, and caching the SMR trajectory.

``simulate_arm`` runs the arm (``lt.tasks.arm_plant.ArmPlant``) in the compiled closed
loop of the parallel robots (``lt.sim.loop``: RK4 plant, zero-order hold, the controller
step of ``lt.control``) under a controller from ``lt.control``, the paper's F-SMC by
default; ``demo_computed_torque_controller`` (a computed-torque law on the nominal
model) exists only for tests and demos. ``smr_trajectory`` caches the result as Parquet
keyed by everything it depends on.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lt.io import atomic_open
from lt.tasks.arm_plant import ArmPlant
from lt.tasks.disturbance import Disturbance
from lt.tasks.serial_arm import (
    ArmConfig,
    _controller_config,
    end_effector_motion,
    end_effector_position,
    inverse_dynamics,
    joint_reference,
    yaw_trajectory,
)

__all__ = [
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
# 3: the arm runs in the compiled closed loop of lt.sim.
_CACHE_FORMAT = 3


def controller_identity(controller_cfg) -> str:
    """The cache identity of an ``lt.control`` controller config (canonical JSON)."""
    return "lt.control:" + json.dumps(_controller_config(controller_cfg), sort_keys=True, separators=(",", ":"))


def arm_controller(cfg: ArmConfig, controller_cfg=None):
    """The arm's controller from ``lt.control``, built for ``ArmPlant(cfg)``.

    Parameters
    ----------
    cfg : ArmConfig
    controller_cfg : mapping, optional
        A controller config for ``lt.control.from_config``; default ``cfg.controller``
        (the F-SMC of ``conf/arm/welding.yaml``).

    Returns
    -------
    lt.control.Controller
        ``controller_id`` is its cache identity (``controller_identity``).
    """
    from lt.control import from_config

    spec = _controller_config(cfg.controller if controller_cfg is None else controller_cfg)
    controller = from_config(spec, ArmPlant(cfg))
    controller.controller_id = controller_identity(spec)
    return controller


def demo_computed_torque_controller(cfg: ArmConfig):
    """A computed-torque controller on the nominal model, for tests and demos only.

    tau = M(q) (qdd_d + kd (qd_d - qd) + kp (q_d - q)) + C(q, qd) qd + g(q), with the
    gains ``cfg.kp`` (1/s^2) and ``cfg.kd`` (1/s): ``lt.control``'s CTC scheme at the
    arm's step ``cfg.dt``. The project's arm controller is the fuzzy sliding-mode one.
    """
    spec = {"scheme": "ctc", "rate_hz": 1.0 / cfg.dt, "gains": {"arm": {"kp": cfg.kp, "kd": cfg.kd}}}
    return arm_controller(cfg, spec)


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


def simulate_arm(
    cfg: ArmConfig,
    duration: float,
    controller=None,
    disturbance: Disturbance | None = None,
    q0=None,
    qd0=None,
    max_joint_rate: float = 1e3,
) -> ArmTrajectory:
    """Simulate the arm in the compiled closed loop (``lt.sim.loop``) under its controller.

    At each t_k = k dt the controller samples the true joint state and the reference;
    its torque is held over the step (zero-order hold) while RK4 integrates the arm. The
    floor disturbance, a physical force, is evaluated at every RK4 stage.

    Parameters
    ----------
    cfg : ArmConfig
    duration : float
        Simulated time in s, > 0; n = round(duration / dt) + 1 samples.
    controller : lt.control.Controller, optional
        Built for ``ArmPlant(cfg)`` at the rate 1 / ``cfg.dt``; reset before the run.
        Default: ``arm_controller(cfg)``, the F-SMC of ``cfg.controller``.
    disturbance : Disturbance, optional
        ``sinusoid`` on the axes ("q1", "q2") (J = I, so both injections agree), or
        ``base_motion`` through ``ArmPlant.base_acceleration_force``.
    q0, qd0 : array-like of shape (2,), optional
        Initial state; default q_d(0) + ``cfg.initial_joint_error`` and qd_d(0).
    max_joint_rate : float
        |qd| above this (rad/s) marks the run as diverged.

    Returns
    -------
    ArmTrajectory
    """
    from lt.sim import loop
    from lt.sim.simulate import disturbance_record, run_loop

    duration = float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0 s, got {duration}")
    controller = arm_controller(cfg) if controller is None else controller
    if not hasattr(controller, "record"):
        raise TypeError(f"controller must be an lt.control.Controller built for ArmPlant, got {controller!r}")
    dt = cfg.dt
    if not math.isclose(controller.sample_time, dt, rel_tol=1e-12):
        raise ValueError(f"arm.dt = {dt} s must be the controller's period, 1 / rate_hz = {controller.sample_time} s")
    if disturbance is not None and not isinstance(disturbance, Disturbance):
        raise TypeError(f"disturbance must be an lt.tasks.Disturbance, got {disturbance!r}")
    n = int(round(duration / dt)) + 1
    # One sample more than kept: the loop integrates after every sample but the last,
    # and the kept last sample needs its torque and acceleration.
    t_loop = np.arange(n + 1) * dt
    q_d, qd_d, qdd_d = (np.ascontiguousarray(a) for a in joint_reference(t_loop, cfg))
    plant = ArmPlant(cfg)
    x0 = q_d[0] + cfg.initial_joint_error if q0 is None else np.asarray(q0, dtype=float)
    xd0 = qd_d[0] if qd0 is None else np.asarray(qd0, dtype=float)
    settings = loop.LoopSettings(1, False, 1e-10, 1, np.full(2, np.inf), np.full(2, float(max_joint_rate)))
    (X, XD, XDD, _, _, _, TAU, _, _, _, _, status, stop, _, _), _, _ = run_loop(
        plant, controller, q_d, qd_d, qdd_d, disturbance_record(plant, disturbance), x0, xd0, settings)
    t = t_loop[:n]
    q, qd, qdd, tau = X[:n], XD[:n], XDD[:n], TAU[:n]
    ok = status == loop.OK or stop >= n - 1
    message = "" if ok else f"joint state left bounds at t = {t[stop + 1]:.6g} s"
    yaw, yaw_d, yaw_dd = yaw_trajectory(t, cfg)
    dr = cfg.drift
    true_ll = tuple(np.add(cfg.link_lengths, dr.link_length_errors))
    offs = np.asarray(dr.joint_offsets[1:])
    pos, vel, acc = end_effector_motion(
        yaw + dr.joint_offsets[0], yaw_d, yaw_dd, q + offs, qd, qdd, true_ll, cfg.shoulder_height
    )
    nominal = end_effector_position(yaw, q, cfg.link_lengths, cfg.shoulder_height)
    return ArmTrajectory(
        t=t, position=pos, velocity=vel, acceleration=acc, nominal_position=nominal, yaw=yaw, q=q, qd=qd,
        qdd=qdd, q_d=q_d[:n], tau=tau, status="ok" if ok else "diverged", message=message,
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
    """Content hash (hex, 20 chars) of everything the SMR trajectory depends on.

    That includes the compiled code (``lt.jit_cache.sources_hash``): the arm runs under
    the F-SMC, so an edit to the fuzzy engine or any other kernel, however small its
    effect, must not leave the trajectory the old code computed in place. Every task
    that follows the arm takes it as its reference.
    """
    from lt.jit_cache import sources_hash

    payload = {
        "format": _CACHE_FORMAT,
        "kernels": sources_hash(),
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
    controller=None,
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
    controller : lt.control.Controller, optional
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
