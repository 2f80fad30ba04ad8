"""The welding arm as a plant of the compiled closed loop (``lt.sim.loop``).

``ArmModel`` is the arm's model record and the functions here its compiled kernels
(``lt.robots.kernels``): the actuators are the joints, so q = x, J = I and tau = u, and
the dynamics are those of ``lt.tasks.serial_arm``, M(q) qdd + C(q, qd) qd + g(q) = tau.
``ArmPlant`` presents the arm to ``lt.control`` and ``lt.sim``: kind "arm" (the key of
a controller config's gains and rules), ``model``, ``n_dof = n_act = 2`` and the force
limit.
"""

from __future__ import annotations

from functools import cached_property
from typing import NamedTuple

import numpy as np
from numba import njit

from lt.robots import kernels
from lt.robots.base import ParallelRobot
from lt.tasks.serial_arm import JOINT_NAMES, ArmConfig, joint_reference

__all__ = ["ArmModel", "ArmPlant"]


class ArmModel(NamedTuple):
    """The arm as the compiled kernels see it.

    p : (5,) the benchmark parameters p1..p5 (kg m^2, kg m); gravity : m/s^2;
    yaw_offset, yaw_amplitude (rad), yaw_frequency (Hz): the prescribed base yaw, which
    orients a base acceleration in the arm's plane.
    """

    p: np.ndarray
    gravity: float
    yaw_offset: float
    yaw_amplitude: float
    yaw_frequency: float


@njit(cache=True)
def _ik(model, X):
    return X.copy()


@njit(cache=True)
def _system(model, x, q):
    return x - q, np.eye(2)


@njit(cache=True)
def _jacobian(model, X):
    out = np.zeros((X.shape[0], 2, 2))
    for n in range(X.shape[0]):
        out[n, 0, 0] = out[n, 1, 1] = 1.0
    return out


@njit(cache=True)
def _dynamics(model, x, xd):
    """(M, h, I) with h = C(q, qd) qd + g(q) (``lt.tasks.serial_arm``)."""
    p, g = model.p, model.gravity
    c2, s2 = np.cos(x[1]), np.sin(x[1])
    M = np.empty((2, 2))
    M[0, 0] = p[0] + p[1] + 2.0 * p[2] * c2
    M[0, 1] = M[1, 0] = p[1] + p[2] * c2
    M[1, 1] = p[1]
    hs = p[2] * s2
    c12 = np.cos(x[0] + x[1])
    w1, w2 = xd[0], xd[1]
    h = np.empty(2)
    h[0] = -hs * w2 * w1 - hs * (w1 + w2) * w2 + p[3] * g * np.cos(x[0]) + p[4] * g * c12
    h[1] = hs * w1 * w1 + p[4] * g * c12
    return M, h, np.eye(2)


@njit(cache=True)
def _potential(model, X):
    p, g = model.p, model.gravity
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        out[n] = g * (p[3] * np.sin(X[n, 0]) + p[4] * np.sin(X[n, 0] + X[n, 1]))
    return out


@njit(cache=True)
def _base_force(model, t, x, J, a):
    """Joint torques of a uniform base acceleration a (m/s^2, base frame) at time t.

    The links' first moments in the arm's (reach, height) plane are
    S(q) = p4 (cos q1, sin q1) + p5 (cos(q1 + q2), sin(q1 + q2)) (kg m), so the
    fictitious forces have the potential V = a_plane . S(q), with a_plane the components
    of a along the reach direction (cos yaw, sin yaw, 0) and e_z, and Q = -dV/dq. The
    component normal to the arm's plane loads the (stiff, prescribed) yaw drive.
    """
    p = model.p
    yaw = model.yaw_offset + model.yaw_amplitude * np.sin(2.0 * np.pi * model.yaw_frequency * t)
    a_r = a[0] * np.cos(yaw) + a[1] * np.sin(yaw)
    a_z = a[2]
    s1, c1 = np.sin(x[0]), np.cos(x[0])
    s12, c12 = np.sin(x[0] + x[1]), np.cos(x[0] + x[1])
    Q = np.empty(2)
    Q[1] = -(-a_r * p[4] * s12 + a_z * p[4] * c12)
    Q[0] = -(-a_r * p[3] * s1 + a_z * p[3] * c1) + Q[1]
    return Q


kernels.register(ArmModel, ik=_ik, system=_system, jacobian=_jacobian, dynamics=_dynamics, potential=_potential,
                 base_force=_base_force)


class ArmPlant(ParallelRobot):
    """The arm as a plant of ``lt.control`` and ``lt.sim``: M(q) qdd + h(q, qd) = tau.

    The shared robot machinery (``lt.robots.base``) gives it ``mass_matrix``,
    ``bias_force``, ``jacobian`` (the identity), ``forward_dynamics`` and
    ``base_acceleration_force`` from the kernels above.

    Parameters
    ----------
    cfg : ArmConfig
    """

    kind = "arm"
    pose_names = JOINT_NAMES
    actuator_names = ("tau1", "tau2")
    kinematic_fields = ()

    @property
    def cfg(self) -> ArmConfig:
        return self.params

    @cached_property
    def model(self) -> ArmModel:
        c = self.cfg
        return ArmModel(np.array(c.p, dtype=float), float(c.gravity), float(c.yaw_offset), float(c.yaw_amplitude),
                        float(c.yaw_frequency))

    @property
    def force_limit(self) -> np.ndarray:
        """Largest |tau| per joint, N m."""
        return np.full(2, self.cfg.force_limit)

    @property
    def home_pose(self) -> np.ndarray:
        """q_d(0), rad."""
        return joint_reference(np.zeros(1), self.cfg)[0][0]
