"""The serial welding arm that carries the SMR (paper section 2).

The paper's six-axis welding robot moves as three degrees of freedom: a base that yaws
from side to side and, with three joints locked, a planar two-link arm whose end
effector makes an up-down sinusoid r(t) = 0.5 sin(2 pi 0.5 t). The two-link arm has the
standard rigid-body dynamics

    M(q) qdd + C(q, qd) qd + g(q) = tau,

    M = [[p1 + p2 + 2 p3 cos q2, p2 + p3 cos q2], [p2 + p3 cos q2, p2]],
    C = [[-p3 sin q2 qd2, -p3 sin q2 (qd1 + qd2)], [p3 sin q2 qd1, 0]],
    g = [p4 g cos q1 + p5 g cos(q1 + q2), p5 g cos(q1 + q2)],

with the standard two-link benchmark parametrisation p = [2.9, 0.76, 0.87, 3.04, 0.87]
(kg m^2 for p1..p3, kg m for p4, p5) and g = 9.8 m/s^2. Angles are measured from the
horizontal, q2 relative to link 1, so the potential energy is
V = g (p4 sin q1 + p5 sin(q1 + q2)). det M = p1 p2 - p3^2 cos^2 q2 > 0 and
Mdot - 2C = p3 sin q2 (2 qd1 + qd2) [[0, 1], [-1, 0]] is skew, as the tests check.
p3 / p5 = m2 l1 lc2 / (m2 lc2) = l1 = 1.0 m, which is why link 1 defaults to 1.0 m.

The base yaw is kinematic (prescribed): it sweeps the arm's plane but does not enter
the planar dynamics (the yaw drive is taken as stiff and the yaw-rate coupling into the
planar joints, of order p * yaw_rate^2, is neglected).

The arm is controlled by the paper's F-SMC (Eq. 20) from ``lt.control``;
``lt.tasks.arm_sim`` simulates it and caches the SMR trajectory. ``ArmConfig.controller``
is the controller's config (``conf/arm/welding.yaml``).

A decalibrated arm (``ArmDrift``) keeps its nominal dynamics and joint reference (what
its controller believes), while the SMR position uses the drifted joint offsets and
link lengths: the difference is what the laser tracker is there to find.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np

from lt.tasks.disturbance import to_plain_dict

__all__ = [
    "JOINT_NAMES",
    "ArmDrift",
    "ArmConfig",
    "arm_from_config",
    "mass_matrix",
    "coriolis",
    "gravity_torque",
    "forward_dynamics",
    "inverse_dynamics",
    "kinetic_energy",
    "potential_energy",
    "energy",
    "planar_position",
    "end_effector_position",
    "end_effector_motion",
    "yaw_trajectory",
    "joint_reference",
]

#: Names of the two dynamic joints (for per-axis disturbance weights).
JOINT_NAMES = ("q1", "q2")


def _controller_config(value) -> dict:
    """A controller config as a plain, JSON-normal dict; ValueError naming the key."""
    d = to_plain_dict(value, "arm.controller")
    try:
        d = json.loads(json.dumps(d, sort_keys=True))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"arm.controller must hold plain numbers, strings, lists and mappings: {exc}") from exc
    if not isinstance(d.get("scheme"), str):
        raise ValueError(f"arm.controller.scheme must name a controller scheme, got {d.get('scheme')!r}")
    gains = d.get("gains")
    if not isinstance(gains, dict) or not isinstance(gains.get("arm"), dict):
        raise ValueError("arm.controller.gains needs an 'arm' entry (the gains for robot kind 'arm')")
    if "rate_hz" in d:
        rate = float(d["rate_hz"])
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"arm.controller.rate_hz must be > 0 Hz, got {d['rate_hz']!r}")
    return d


def _finite_tuple(value, n: int, key: str) -> tuple[float, ...]:
    a = np.asarray(value, dtype=float).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{key} must have {n} entries, got {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{key} must be finite, got {value!r}")
    return tuple(float(v) for v in a)


def _finite(value, key: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{key} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class ArmDrift:
    """Decalibration of the arm: what the true SMR position uses, not the controller.

    Parameters
    ----------
    joint_offsets : tuple of 3 float
        Offsets (yaw, q1, q2) in rad added to the measured joint angles.
    link_length_errors : tuple of 2 float
        Errors in m added to the nominal link lengths.
    """

    joint_offsets: tuple[float, float, float] = (0.0, 0.0, 0.0)
    link_length_errors: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(
            self, "joint_offsets", _finite_tuple(self.joint_offsets, 3, "drift.joint_offsets")
        )
        object.__setattr__(
            self,
            "link_length_errors",
            _finite_tuple(self.link_length_errors, 2, "drift.link_length_errors"),
        )


@dataclass(frozen=True)
class ArmConfig:
    """The welding arm: dynamics, kinematics, prescribed motion and simulation settings.

    Parameters
    ----------
    p : tuple of 5 float
        Dynamic parameters (p1..p5), see the module docstring. M must be positive definite.
    gravity : float
        g in m/s^2, >= 0.
    link_lengths : tuple of 2 float
        l1, l2 in m, > 0 (end-effector kinematics only).
    shoulder_height : float
        Height of the shoulder joint above the arm base, m.
    yaw_amplitude, yaw_frequency, yaw_offset : float
        Base yaw theta(t) = offset + amplitude sin(2 pi f t), in rad, Hz, rad.
    reading : {"height", "shoulder"}
        How r(t) is read. ``"height"`` (the welding arm's): the end effector's height above the
        shoulder is ``height + r(t)`` (m) at a fixed horizontal reach ``reach``, which is
        the paper's "up-down sinusoid motion for its end effector"; the joint reference
        follows by inverse kinematics. ``"shoulder"``: q1_d = joint_mean[0] + r(t) (rad),
        q2_d = joint_mean[1].
    amplitude, frequency : float
        r(t) = amplitude sin(2 pi frequency t); paper 0.5 (m or rad) and 0.5 Hz.
    reach, height : float
        Mean horizontal reach from the shoulder and mean height above it, m ("height").
    elbow : {"up", "down"}
        Inverse-kinematics branch ("height"). "up" puts the elbow above the wrist line.
    joint_mean : tuple of 2 float
        Mean joint angles in rad ("shoulder").
    dt : float
        Fixed RK4 step and controller period in s (zero-order hold on tau).
    initial_joint_error : tuple of 2 float
        q(0) - q_d(0) in rad; qd(0) = qd_d(0).
    kp, kd : float
        Gains of the demo computed-torque controller, 1/s^2 and 1/s.
    force_limit : float
        Largest |tau| each joint drive gives, N m (> 0); the controller clips to it.
    controller : mapping
        The arm's controller for ``lt.control.from_config`` (``scheme``, ``rate_hz``,
        ``gains: {default, arm}``, ``rules: {arm}``).
    drift : ArmDrift
        Decalibration of the true kinematics.
    """

    p: tuple[float, ...]
    gravity: float
    link_lengths: tuple[float, float]
    shoulder_height: float
    yaw_amplitude: float
    yaw_frequency: float
    yaw_offset: float
    reading: Literal["height", "shoulder"]
    amplitude: float
    frequency: float
    reach: float
    height: float
    elbow: Literal["up", "down"]
    joint_mean: tuple[float, float]
    dt: float
    initial_joint_error: tuple[float, float]
    kp: float
    kd: float
    force_limit: float
    controller: dict
    drift: ArmDrift = field(default_factory=ArmDrift)

    def __post_init__(self):
        p = _finite_tuple(self.p, 5, "arm.p")
        object.__setattr__(self, "p", p)
        # M is positive definite for every q2 iff p2 > 0, p1 p2 > p3^2 (det) and the
        # (1,1) entry's minimum p1 + p2 - 2|p3| > 0.
        if not (p[1] > 0 and p[0] * p[1] > p[2] ** 2 and p[0] + p[1] - 2 * abs(p[2]) > 0):
            raise ValueError(f"arm.p gives a mass matrix that is not positive definite: {p}")
        for key in ("gravity", "shoulder_height", "yaw_amplitude", "yaw_frequency",
                    "yaw_offset", "amplitude", "frequency", "reach", "height", "dt",
                    "kp", "kd", "force_limit"):
            object.__setattr__(self, key, _finite(getattr(self, key), f"arm.{key}"))
        for key in ("gravity", "yaw_frequency", "frequency", "kp", "kd"):
            if getattr(self, key) < 0:
                raise ValueError(f"arm.{key} must be >= 0, got {getattr(self, key)}")
        if self.dt <= 0:
            raise ValueError(f"arm.dt must be > 0 s, got {self.dt}")
        if self.force_limit <= 0:
            raise ValueError(f"arm.force_limit must be > 0 N m, got {self.force_limit}")
        object.__setattr__(self, "controller", _controller_config(self.controller))
        ll = _finite_tuple(self.link_lengths, 2, "arm.link_lengths")
        if min(ll) <= 0:
            raise ValueError(f"arm.link_lengths must be > 0 m, got {ll}")
        object.__setattr__(self, "link_lengths", ll)
        object.__setattr__(self, "joint_mean", _finite_tuple(self.joint_mean, 2, "arm.joint_mean"))
        object.__setattr__(
            self,
            "initial_joint_error",
            _finite_tuple(self.initial_joint_error, 2, "arm.initial_joint_error"),
        )
        if self.reading not in ("height", "shoulder"):
            raise ValueError(f"arm.reading must be 'height' or 'shoulder', got {self.reading!r}")
        if self.elbow not in ("up", "down"):
            raise ValueError(f"arm.elbow must be 'up' or 'down', got {self.elbow!r}")
        if isinstance(self.drift, dict):
            object.__setattr__(self, "drift", ArmDrift(**self.drift))
        if not isinstance(self.drift, ArmDrift):
            raise ValueError(f"arm.drift must be an ArmDrift or a mapping, got {self.drift!r}")
        true_ll = np.add(ll, self.drift.link_length_errors)
        if np.any(true_ll <= 0):
            raise ValueError(f"drift.link_length_errors make a link length <= 0: {true_ll}")
        if self.reading == "height":
            if self.reach < 0:
                raise ValueError(f"arm.reach must be >= 0 m, got {self.reach}")
            # The wrist must stay strictly inside the annulus |l1 - l2| < d < l1 + l2,
            # away from the straight-arm singularity (det J = l1 l2 sin q2 = 0).
            z_far = abs(self.height) + abs(self.amplitude)
            z_near = max(0.0, abs(self.height) - abs(self.amplitude))
            d_far = math.hypot(self.reach, z_far)
            d_near = math.hypot(self.reach, z_near)
            if d_far >= 0.999 * (ll[0] + ll[1]):
                raise ValueError(
                    f"arm.reach/arm.height/arm.amplitude take the wrist to {d_far:.3f} m, "
                    f"beyond the reach l1 + l2 = {ll[0] + ll[1]:.3f} m"
                )
            if d_near <= 1.001 * abs(ll[0] - ll[1]):
                raise ValueError(
                    f"arm.reach/arm.height/arm.amplitude bring the wrist to {d_near:.3f} m, "
                    f"inside the inner limit |l1 - l2| = {abs(ll[0] - ll[1]):.3f} m"
                )

    def to_dict(self) -> dict:
        """Plain-dict form (for hashes and records)."""
        d = asdict(self)
        d["drift"] = asdict(self.drift)
        d["controller"] = json.loads(json.dumps(self.controller, sort_keys=True))
        return d


def arm_from_config(cfg=None) -> ArmConfig:
    """An ``ArmConfig`` from a dict or OmegaConf node (``conf/arm/*.yaml``); keys it does
    not set (all of them for None) are those of the welding arm, ``conf/arm/welding.yaml``.

    Unknown keys raise ValueError naming the key.
    """
    from lt.config import load_group_yaml

    if cfg is None:
        cfg = {}
    if isinstance(cfg, ArmConfig):
        return cfg
    d = {**load_group_yaml("arm", "welding"), **to_plain_dict(cfg, "arm")}
    d.pop("name", None)
    d.pop("source", None)
    known = set(ArmConfig.__dataclass_fields__)
    for key in d:
        if key not in known:
            raise ValueError(f"arm.{key} is not a known key (known: {sorted(known)})")
    drift = d.get("drift")
    if drift is not None and not isinstance(drift, ArmDrift):
        drift = dict(drift)
        for key in drift:
            if key not in ArmDrift.__dataclass_fields__:
                raise ValueError(f"arm.drift.{key} is not a known key")
        d["drift"] = ArmDrift(**drift)
    elif drift is None:
        d.pop("drift", None)
    return ArmConfig(**d)


# --------------------------------------------------------------------------- dynamics


def _q(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (2,):
        raise ValueError(f"joint arrays must have shape (..., 2), got {q.shape}")
    return q


def mass_matrix(q, p: Sequence[float]) -> np.ndarray:
    """M(q) of shape (..., 2, 2) in kg m^2 for joint angles q of shape (..., 2) in rad."""
    q = _q(q)
    c2 = np.cos(q[..., 1])
    m11 = p[0] + p[1] + 2.0 * p[2] * c2
    m12 = p[1] + p[2] * c2
    m22 = np.full_like(c2, p[1])
    return np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)


def coriolis(q, qd, p: Sequence[float]) -> np.ndarray:
    """C(q, qd) of shape (..., 2, 2) in kg m^2/s, with Mdot - 2C skew-symmetric."""
    q, qd = _q(q), _q(qd)
    h = p[2] * np.sin(q[..., 1])
    z = np.zeros_like(h)
    c11 = -h * qd[..., 1]
    c12 = -h * (qd[..., 0] + qd[..., 1])
    c21 = h * qd[..., 0]
    return np.stack([np.stack([c11, c12], -1), np.stack([c21, z], -1)], -2)


def gravity_torque(q, p: Sequence[float], g: float) -> np.ndarray:
    """g(q) of shape (..., 2) in N m (the gradient of ``potential_energy``)."""
    q = _q(q)
    c12 = np.cos(q[..., 0] + q[..., 1])
    return np.stack([p[3] * g * np.cos(q[..., 0]) + p[4] * g * c12, p[4] * g * c12], -1)


def inverse_dynamics(q, qd, qdd, p: Sequence[float], g: float):
    """tau = M qdd + C qd + g, shape (..., 2) in N m, for q, qd, qdd of shape (..., 2)."""
    M, C = mass_matrix(q, p), coriolis(q, qd, p)
    return (
        np.einsum("...ij,...j->...i", M, _q(qdd))
        + np.einsum("...ij,...j->...i", C, _q(qd))
        + gravity_torque(q, p, g)
    )


def forward_dynamics(q, qd, tau, p: Sequence[float], g: float):
    """qdd = M^-1 (tau - C qd - g), shape (..., 2) in rad/s^2; tau in N m."""
    M, C = mass_matrix(q, p), coriolis(q, qd, p)
    b = _q(tau) - np.einsum("...ij,...j->...i", C, _q(qd)) - gravity_torque(q, p, g)
    return np.linalg.solve(M, b[..., None])[..., 0]


def kinetic_energy(q, qd, p: Sequence[float]) -> np.ndarray:
    """T = qd^T M qd / 2, shape (...,), in J."""
    return 0.5 * np.einsum("...i,...ij,...j->...", _q(qd), mass_matrix(q, p), _q(qd))


def potential_energy(q, p: Sequence[float], g: float) -> np.ndarray:
    """V = g (p4 sin q1 + p5 sin(q1 + q2)), shape (...,), in J (zero with both links level)."""
    q = _q(q)
    return g * (p[3] * np.sin(q[..., 0]) + p[4] * np.sin(q[..., 0] + q[..., 1]))


def energy(q, qd, p: Sequence[float], g: float) -> np.ndarray:
    """Total energy T + V, shape (...,), in J."""
    return kinetic_energy(q, qd, p) + potential_energy(q, p, g)


# ------------------------------------------------------------------------- kinematics


def planar_position(q, link_lengths: Sequence[float] = (1.0, 0.8)) -> np.ndarray:
    """(reach, height) of the wrist from the shoulder, shape (..., 2), in m."""
    q = _q(q)
    l1, l2 = link_lengths
    a, b = q[..., 0], q[..., 0] + q[..., 1]
    return np.stack([l1 * np.cos(a) + l2 * np.cos(b), l1 * np.sin(a) + l2 * np.sin(b)], -1)


def end_effector_position(
    yaw, q, link_lengths: Sequence[float] = (1.0, 0.8), shoulder_height: float = 0.8
) -> np.ndarray:
    """SMR position in the arm base frame, shape (..., 3), in m.

    Parameters
    ----------
    yaw : array-like of shape (...,)
        Base yaw in rad, about the base z axis (z up).
    q : array-like of shape (..., 2)
        Shoulder and elbow angles in rad (q1 from the horizontal, q2 relative to link 1).
    link_lengths : (l1, l2) in m
    shoulder_height : float
        Shoulder above the base origin, m.
    """
    rz = planar_position(q, link_lengths)
    yaw = np.asarray(yaw, dtype=float)
    return np.stack(
        [rz[..., 0] * np.cos(yaw), rz[..., 0] * np.sin(yaw), shoulder_height + rz[..., 1]], -1
    )


def end_effector_motion(
    yaw, yaw_rate, yaw_acc, q, qd, qdd,
    link_lengths: Sequence[float] = (1.0, 0.8), shoulder_height: float = 0.8,
):
    """SMR position, velocity and acceleration by the exact chain rule.

    Parameters
    ----------
    yaw, yaw_rate, yaw_acc : array-like of shape (n,)
        Base yaw (rad) and its first two time derivatives (rad/s, rad/s^2).
    q, qd, qdd : array-like of shape (n, 2)
        Joint angles (rad), rates (rad/s) and accelerations (rad/s^2).

    Returns
    -------
    position, velocity, acceleration : ndarray of shape (n, 3)
        In m, m/s and m/s^2, arm base frame.
    """
    q, qd, qdd = _q(q), _q(qd), _q(qdd)
    l1, l2 = link_lengths
    a, b = q[..., 0], q[..., 0] + q[..., 1]
    ad, bd = qd[..., 0], qd[..., 0] + qd[..., 1]
    add, bdd = qdd[..., 0], qdd[..., 0] + qdd[..., 1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    rho = l1 * ca + l2 * cb
    z = l1 * sa + l2 * sb
    rho_d = -l1 * sa * ad - l2 * sb * bd
    z_d = l1 * ca * ad + l2 * cb * bd
    rho_dd = -l1 * (ca * ad**2 + sa * add) - l2 * (cb * bd**2 + sb * bdd)
    z_dd = l1 * (ca * add - sa * ad**2) + l2 * (cb * bdd - sb * bd**2)
    th, thd, thdd = (np.asarray(v, dtype=float) for v in (yaw, yaw_rate, yaw_acc))
    ct, st = np.cos(th), np.sin(th)
    pos = np.stack([rho * ct, rho * st, shoulder_height + z], -1)
    vel = np.stack([rho_d * ct - rho * st * thd, rho_d * st + rho * ct * thd, z_d], -1)
    acc = np.stack(
        [
            rho_dd * ct - 2 * rho_d * st * thd - rho * (ct * thd**2 + st * thdd),
            rho_dd * st + 2 * rho_d * ct * thd - rho * (st * thd**2 - ct * thdd),
            z_dd,
        ],
        -1,
    )
    return pos, vel, acc


def yaw_trajectory(t, cfg: ArmConfig):
    """Prescribed base yaw theta(t) and its two derivatives, each shape like t (rad, /s, /s^2)."""
    t = np.asarray(t, dtype=float)
    w = 2.0 * np.pi * cfg.yaw_frequency
    s, c = np.sin(w * t), np.cos(w * t)
    return cfg.yaw_offset + cfg.yaw_amplitude * s, cfg.yaw_amplitude * w * c, -cfg.yaw_amplitude * w**2 * s


def joint_reference(t, cfg: ArmConfig):
    """Joint reference for r(t) = A sin(2 pi f t) (paper section 2), exactly differentiated.

    Parameters
    ----------
    t : array-like of shape (n,)
        Time in s.
    cfg : ArmConfig
        ``cfg.reading`` picks the reading of r(t); see ``ArmConfig``.

    Returns
    -------
    q_d, qd_d, qdd_d : ndarray of shape (n, 2)
        Reference joint angles (rad), rates (rad/s) and accelerations (rad/s^2), from the
        nominal kinematics (what the arm's controller believes).
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    w = 2.0 * np.pi * cfg.frequency
    r = cfg.amplitude * np.sin(w * t)
    rd = cfg.amplitude * w * np.cos(w * t)
    rdd = -(w**2) * r
    if cfg.reading == "shoulder":
        q_d = np.stack([cfg.joint_mean[0] + r, np.full_like(r, cfg.joint_mean[1])], -1)
        z = np.zeros_like(r)
        return q_d, np.stack([rd, z], -1), np.stack([rdd, z], -1)
    l1, l2 = cfg.link_lengths
    rho = np.full_like(r, cfg.reach)
    z = cfg.height + r
    c2 = (rho**2 + z**2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    q2 = np.arccos(np.clip(c2, -1.0, 1.0))
    if cfg.elbow == "up":
        q2 = -q2
    s2 = np.sin(q2)
    q1 = np.arctan2(z, rho) - np.arctan2(l2 * s2, l1 + l2 * c2)
    q12 = q1 + q2
    # Task-space Jacobian of (reach, height) and its velocity product Jdot qd.
    j11, j12 = -l1 * np.sin(q1) - l2 * np.sin(q12), -l2 * np.sin(q12)
    j21, j22 = l1 * np.cos(q1) + l2 * np.cos(q12), l2 * np.cos(q12)
    det = j11 * j22 - j12 * j21

    def solve(b1, b2):
        return (j22 * b1 - j12 * b2) / det, (j11 * b2 - j21 * b1) / det

    qd1, qd2 = solve(np.zeros_like(rd), rd)
    qd12 = qd1 + qd2
    jdq1 = -l1 * np.cos(q1) * qd1**2 - l2 * np.cos(q12) * qd12**2
    jdq2 = -l1 * np.sin(q1) * qd1**2 - l2 * np.sin(q12) * qd12**2
    qdd1, qdd2 = solve(-jdq1, rdd - jdq2)
    return np.stack([q1, q2], -1), np.stack([qd1, qd2], -1), np.stack([qdd1, qdd2], -1)
