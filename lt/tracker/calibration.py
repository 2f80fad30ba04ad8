"""Calibrating the welding arm with a tracker: identification, identifiability, detection.

The arm's error parameters are the drift of ``lt.tasks.serial_arm.ArmDrift``: joint
offsets (yaw, q1, q2) in rad and link-length errors (l1, l2) in m. The SMR is at

    p(theta) = (rho cos y, rho sin y, h + z),  y = yaw + d_yaw,
    rho = (l1 + d_l1) cos a + (l2 + d_l2) cos b,  z = (l1 + d_l1) sin a + (l2 + d_l2) sin b,
    a = q1 + d_q1,  b = q1 + q2 + d_q1 + d_q2,

in the arm's base frame, which is also the tracker's world frame (the registration of
the two frames is taken as known). The tracker measures p at N poses; residuals are
whitened by the instrument's noise along and across its line of sight, and
``scipy.optimize.least_squares(method="lm")`` finds theta. Before anything is fitted the
whitened Jacobian at the nominal parameters is checked: its column-normalised singular
values give the rank and the condition number, and a parameter with a component in the
null space is named in an ``UnobservableParameter`` error. The observability index
O1 = (s_1 ... s_m)^(1/m) / sqrt(N) (Borm and Menq, 1991) uses the singular values of the
unweighted position Jacobian (m per parameter unit).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from lt.tasks.serial_arm import ArmConfig
from lt.tracker.instrument import transverse_basis

__all__ = [
    "ARM_PARAMETERS",
    "UnobservableParameter",
    "Identifiability",
    "CalibrationResult",
    "arm_points",
    "arm_jacobian",
    "calibration_poses",
    "NoiseModel",
    "identifiability",
    "identify",
]

#: The arm's error parameters, in the order of ``theta``: rad, rad, rad, m, m.
ARM_PARAMETERS = ("joint_offset_yaw", "joint_offset_q1", "joint_offset_q2",
                  "link_length_error_l1", "link_length_error_l2")


class UnobservableParameter(ValueError):
    """The calibration poses cannot observe some parameters (named in the message)."""


def _full(theta, names) -> np.ndarray:
    full = np.zeros(5)
    full[[ARM_PARAMETERS.index(n) for n in names]] = theta
    return full


def arm_points(yaw, q, theta, cfg: ArmConfig) -> np.ndarray:
    """SMR positions (..., n, 3), m, for base yaw (n,) rad, joints q (n, 2) rad and the
    five error parameters ``theta`` (..., 5) in the order of ``ARM_PARAMETERS``."""
    th = np.asarray(theta, dtype=float)[..., None, :]
    l1, l2 = cfg.link_lengths[0] + th[..., 3], cfg.link_lengths[1] + th[..., 4]
    a = q[:, 0] + th[..., 1]
    b = q[:, 0] + q[:, 1] + th[..., 1] + th[..., 2]
    y = yaw + th[..., 0]
    rho = l1 * np.cos(a) + l2 * np.cos(b)
    z = l1 * np.sin(a) + l2 * np.sin(b)
    return np.stack([rho * np.cos(y), rho * np.sin(y), cfg.shoulder_height + z], -1)


def arm_jacobian(yaw, q, theta, cfg: ArmConfig) -> np.ndarray:
    """d p / d theta, shape (n, 3, 5): m/rad for the offsets, m/m for the lengths."""
    th = np.asarray(theta, dtype=float)
    l1, l2 = cfg.link_lengths[0] + th[3], cfg.link_lengths[1] + th[4]
    a = q[:, 0] + th[1]
    b = q[:, 0] + q[:, 1] + th[1] + th[2]
    y = yaw + th[0]
    cy, sy = np.cos(y), np.sin(y)
    rho = l1 * np.cos(a) + l2 * np.cos(b)

    def planar(drho, dz):
        return np.stack([drho * cy, drho * sy, dz], -1)

    cols = [
        np.stack([-rho * sy, rho * cy, np.zeros_like(rho)], -1),
        planar(-l1 * np.sin(a) - l2 * np.sin(b), l1 * np.cos(a) + l2 * np.cos(b)),
        planar(-l2 * np.sin(b), l2 * np.cos(b)),
        planar(np.cos(a), np.sin(a)),
        planar(np.cos(b), np.sin(b)),
    ]
    return np.stack(cols, -1)


def calibration_poses(cfg: ArmConfig, reach_m, height_m, yaw_rad, n: int, rng: np.random.Generator):
    """n arm poses with the wrist uniform in a reach x height box and yaw in an interval.

    Returns yaw (n,) rad and q (n, 2) rad, by the arm's inverse kinematics (its elbow
    branch); a box point out of reach raises ValueError naming the box.
    """
    l1, l2 = cfg.link_lengths
    rho = rng.uniform(*reach_m, n)
    z = rng.uniform(*height_m, n)
    c2 = (rho**2 + z**2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    if np.any(np.abs(c2) >= 1.0):
        raise ValueError(f"tracker.calibration.reach_m / height_m reach outside the arm's annulus "
                         f"|l1 - l2| < d < l1 + l2 = {l1 + l2} m")
    q2 = np.arccos(c2) * (-1.0 if cfg.elbow == "up" else 1.0)
    q1 = np.arctan2(z, rho) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return rng.uniform(*yaw_rad, n), np.stack([q1, q2], -1)


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """Per-point 1-sigma noise along (radial) and across (transverse) the line of sight.

    line_of_sight : (n, 3) unit vectors; radial_m, transverse_m : (n,) m.
    """

    line_of_sight: np.ndarray
    radial_m: np.ndarray
    transverse_m: np.ndarray

    def whiten(self, vectors) -> np.ndarray:
        """Whitened components of (n, 3, ...) vectors, shape (3 n, ...)."""
        t1, t2 = transverse_basis(self.line_of_sight)
        v = np.asarray(vectors, dtype=float)
        extra = (None,) * (v.ndim - 2)
        comps = [
            np.einsum("ni,ni...->n...", self.line_of_sight, v) / self.radial_m[(slice(None),) + extra],
            np.einsum("ni,ni...->n...", t1, v) / self.transverse_m[(slice(None),) + extra],
            np.einsum("ni,ni...->n...", t2, v) / self.transverse_m[(slice(None),) + extra],
        ]
        return np.stack(comps, 1).reshape((-1,) + v.shape[2:])


@dataclass(frozen=True)
class Identifiability:
    """rank, condition (column-normalised, whitened Jacobian) and O1 (m per unit)."""

    rank: int
    condition: float
    o1: float
    singular_values: tuple[float, ...]


def identifiability(yaw, q, cfg: ArmConfig, names, noise: NoiseModel, tolerance: float) -> Identifiability:
    """Check that the poses observe every parameter in ``names``.

    Raises
    ------
    UnobservableParameter
        Naming each parameter with a component (> 0.05) in the numerical null space of
        the column-normalised whitened Jacobian (singular values below ``tolerance`` times
        the largest).
    """
    cols = [ARM_PARAMETERS.index(n) for n in names]
    J = arm_jacobian(yaw, q, np.zeros(5), cfg)[..., cols]
    Jw = noise.whiten(J)
    norms = np.linalg.norm(Jw, axis=0)
    dead = [names[k] for k in np.flatnonzero(norms == 0)]
    if dead:
        raise UnobservableParameter(f"the calibration poses cannot observe {', '.join(dead)} (no effect at all)")
    _, s, vt = np.linalg.svd(Jw / norms, full_matrices=False)
    null = s < tolerance * s[0]
    if null.any():
        weight = np.sqrt(np.sum(vt[null] ** 2, axis=0))
        bad = [names[k] for k in np.flatnonzero(weight > 0.05)]
        raise UnobservableParameter(
            f"the calibration poses cannot observe {', '.join(bad)}: the identification Jacobian has rank "
            f"{int((~null).sum())} of {len(names)} (singular values {np.array2string(s / s[0], precision=2)} "
            f"relative); choose poses that move these joints independently"
        )
    s_raw = np.linalg.svd(J.reshape(-1, len(cols)), compute_uv=False)
    o1 = float(np.prod(s_raw) ** (1.0 / len(cols)) / np.sqrt(len(yaw)))
    return Identifiability(rank=len(cols), condition=float(s[0] / s[-1]), o1=o1,
                           singular_values=tuple(float(v) for v in s))


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """An identified drift.

    names : the parameters; estimate (m,) and covariance (m, m) in their units;
    identifiability : rank, condition, O1; status, message : the optimiser's;
    chi2 : whitened residual sum of squares at the solution; n_residuals : 3 N.
    """

    names: tuple[str, ...]
    estimate: np.ndarray
    covariance: np.ndarray
    identifiability: Identifiability
    status: int
    message: str
    chi2: float
    n_residuals: int

    @property
    def standard_errors(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))

    def full(self) -> np.ndarray:
        """The five parameters of ``ARM_PARAMETERS`` (unidentified ones at 0)."""
        return _full(self.estimate, self.names)


def identify(measured, yaw, q, cfg: ArmConfig, names, noise: NoiseModel, tolerance: float = 1e-6) -> CalibrationResult:
    """Identify the arm's error parameters from measured SMR positions.

    Parameters
    ----------
    measured : array-like of shape (n, 3)
        Tracker readings of the SMR, m, at poses (yaw (n,), q (n, 2)) of the nominal arm.
    names : sequence of str
        Parameters to identify (from ``ARM_PARAMETERS``); the others are held at 0.
    noise : NoiseModel
        The instrument's noise at each point (the whitening; the covariance assumes it).

    Returns
    -------
    CalibrationResult
        ``covariance = (J^T J)^-1`` of the whitened Jacobian at the solution.
    """
    names = tuple(names)
    measured = np.asarray(measured, dtype=float)
    ident = identifiability(yaw, q, cfg, names, noise, tolerance)
    cols = [ARM_PARAMETERS.index(n) for n in names]

    def residual(theta):
        return noise.whiten((arm_points(yaw, q, _full(theta, names), cfg) - measured)[..., None])[:, 0]

    def jac(theta):
        return noise.whiten(arm_jacobian(yaw, q, _full(theta, names), cfg)[..., cols])

    sol = least_squares(residual, np.zeros(len(names)), jac=jac, method="lm", xtol=1e-14, ftol=1e-14)
    J = jac(sol.x)
    cov = np.linalg.inv(J.T @ J)
    return CalibrationResult(names=names, estimate=sol.x, covariance=cov, identifiability=ident,
                             status=int(sol.status), message=str(sol.message), chi2=float(2.0 * sol.cost),
                             n_residuals=int(sol.fun.size))
