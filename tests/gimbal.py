"""A 2-axis pan-tilt gimbal that exists only in the tests: what adding a robot takes.

Its model (``Gimbal``, ``GimbalParams``), its kernels (``GimbalModel`` and the compiled
functions registered for it) and its YAML (``tests/data/gimbal.yaml``); the test adds the
registry line ``lt.robots.KINDS["gimbal"] = (Gimbal, GimbalParams)``. Nothing in
``lt/sim``, ``lt/control``, ``lt/report`` or ``lt/tasks`` knows it.

Pose x = (pan psi, tilt theta), rad. The two motors drive it through a bevel-gear
differential: q = (psi + theta, psi - theta), rad, so J = [[1, 1], [1, -1]] and the
motor torques tau (N m) give u = J^T tau. The tilting head has its centre of mass at
distance l along its pointing axis e = (cos theta cos psi, cos theta sin psi, sin theta);
with D(theta) = I_pan + a cos^2 theta + b sin^2 theta the Lagrangian is

    L = D psi'^2 / 2 + J_tilt theta'^2 / 2 + m l g . e,

so M = diag(D, J_tilt) and h = (D' theta' psi' + dV/dpsi, -D' psi'^2 / 2 + dV/dtheta),
V = -m l g . e, D' = 2 (b - a) sin theta cos theta.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property
from typing import NamedTuple

import numpy as np
from numba import njit

from lt.robots import kernels
from lt.robots.base import ParallelRobot


class GimbalModel(NamedTuple):
    """pan_inertia I_pan, head_inertia (a, b) about the vertical with the head level and
    pointing up, tilt_inertia J_tilt (kg m^2), first_moment m l (kg m), gravity (3,) m/s^2."""

    pan_inertia: float
    head_inertia: np.ndarray
    tilt_inertia: float
    first_moment: float
    gravity: np.ndarray


@njit(cache=True)
def _ik(model, X):
    Q = np.empty_like(X)
    for n in range(X.shape[0]):
        Q[n, 0] = X[n, 0] + X[n, 1]
        Q[n, 1] = X[n, 0] - X[n, 1]
    return Q


@njit(cache=True)
def _differential():
    J = np.empty((2, 2))
    J[0, 0], J[0, 1], J[1, 0], J[1, 1] = 1.0, 1.0, 1.0, -1.0
    return J


@njit(cache=True)
def _system(model, x, q):
    r = np.empty(2)
    r[0] = x[0] + x[1] - q[0]
    r[1] = x[0] - x[1] - q[1]
    return r, _differential()


@njit(cache=True)
def _jacobian(model, X):
    out = np.empty((X.shape[0], 2, 2))
    for n in range(X.shape[0]):
        out[n] = _differential()
    return out


@njit(cache=True)
def _potential_gradient(model, x):
    psi, th = x[0], x[1]
    g, ml = model.gravity, model.first_moment
    d_psi = -ml * (-g[0] * np.cos(th) * np.sin(psi) + g[1] * np.cos(th) * np.cos(psi))
    d_th = -ml * (-g[0] * np.sin(th) * np.cos(psi) - g[1] * np.sin(th) * np.sin(psi) + g[2] * np.cos(th))
    return d_psi, d_th


@njit(cache=True)
def _dynamics(model, x, xd):
    a, b = model.head_inertia[0], model.head_inertia[1]
    c, s = np.cos(x[1]), np.sin(x[1])
    M = np.zeros((2, 2))
    M[0, 0] = model.pan_inertia + a * c * c + b * s * s
    M[1, 1] = model.tilt_inertia
    dD = 2.0 * (b - a) * s * c
    d_psi, d_th = _potential_gradient(model, x)
    h = np.empty(2)
    h[0] = dD * xd[1] * xd[0] + d_psi
    h[1] = -0.5 * dD * xd[0] * xd[0] + d_th
    return M, h, _differential()


@njit(cache=True)
def _potential(model, X):
    g, ml = model.gravity, model.first_moment
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        psi, th = X[n, 0], X[n, 1]
        out[n] = -ml * (g[0] * np.cos(th) * np.cos(psi) + g[1] * np.cos(th) * np.sin(psi) + g[2] * np.sin(th))
    return out


@njit(cache=True)
def _base_force(model, t, x, J, a):
    """A base accelerating by a weighs like gravity -a: Q = -grad(m l a . e)."""
    psi, th = x[0], x[1]
    ml = model.first_moment
    Q = np.empty(2)
    Q[0] = -ml * (-a[0] * np.cos(th) * np.sin(psi) + a[1] * np.cos(th) * np.cos(psi))
    Q[1] = -ml * (-a[0] * np.sin(th) * np.cos(psi) - a[1] * np.sin(th) * np.sin(psi) + a[2] * np.cos(th))
    return Q


kernels.register(GimbalModel, ik=_ik, system=_system, jacobian=_jacobian, dynamics=_dynamics, potential=_potential,
                 base_force=_base_force)


@dataclass(frozen=True)
class GimbalParams:
    """The gimbal's parameters (SI units); ``home_pose`` (pan, tilt) in rad."""

    pan_inertia: float = 0.02
    head_inertia: tuple[float, float] = (0.004, 0.009)
    tilt_inertia: float = 0.01
    head_mass: float = 1.2
    com_distance: float = 0.03
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    force_limit: float = 5.0
    tilt_limit: float = 1.2
    home_pose: tuple[float, float] = (0.0, 0.2)

    def __post_init__(self):
        for name in ("pan_inertia", "tilt_inertia", "head_mass", "force_limit", "tilt_limit"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if min(self.head_inertia) < 0:
            raise ValueError(f"head_inertia must be >= 0, got {self.head_inertia}")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


class Gimbal(ParallelRobot):
    """The pan-tilt gimbal on its two differential motors."""

    kind = "gimbal"
    pose_names = ("pan", "tilt")
    actuator_names = ("motor_1", "motor_2")
    kinematic_fields = ()
    workspace_labels = ("pan (rad)", "tilt (rad)", "")

    @cached_property
    def model(self) -> GimbalModel:
        p = self.params
        return GimbalModel(float(p.pan_inertia), np.array(p.head_inertia, dtype=float), float(p.tilt_inertia),
                           float(p.head_mass * p.com_distance), np.array(p.gravity, dtype=float))

    @property
    def force_limit(self) -> np.ndarray:
        return np.full(2, self.params.force_limit)

    def workspace_box(self) -> tuple[np.ndarray, np.ndarray]:
        lim = self.params.tilt_limit
        return np.array([-np.pi, -lim]), np.array([np.pi, lim])

    def workspace_checks(self) -> dict:
        lim = self.params.tilt_limit
        return {"tilt_limit": lambda x: np.abs(np.asarray(x)[..., 1]) <= lim}

    def potential_energy(self, x) -> np.ndarray:
        X, lead = self._flat(x, 2, "x")
        return kernels.potential_batch(self.model, X).reshape(lead)
