"""The fixed-step integrator of every plant: classical RK4 of M(x) xdd + h = J^T tau + p(t).

The plant is a robot model record (``lt.robots.kernels``): the 3-SPS-1S, the 6-PUS, the
welding arm (``lt.tasks.arm_plant``) or any registered robot. The closed loop
(``lt.sim.loop``) and the free-motion runs of the robot checks call the same ``rk4``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core.errors import TypingError
from numba.extending import overload

from lt.robots import kernels
from lt.rotations import all_finite, mtv_sub, solve_in_place

__all__ = ["DisturbanceRecord", "BaseMotionRecord", "INJECT_POSE", "INJECT_ACTUATORS", "NO_DISTURBANCE", "rk4",
           "simulate_free"]

#: Where a sinusoidal force enters (``DisturbanceRecord.injection``).
INJECT_POSE, INJECT_ACTUATORS = 0, 1


class DisturbanceRecord(NamedTuple):
    """A force s(t) = amplitude sin(2 pi frequency_hz t + phase) and where it enters.

    INJECT_POSE adds weights_i s(t) to the generalised force of pose axis i (n_dof
    weights); INJECT_ACTUATORS adds J^T (weights s(t)) (n_act weights).
    """

    amplitude: float
    frequency_hz: float
    phase: float
    injection: int
    weights: np.ndarray


class BaseMotionRecord(NamedTuple):
    """The base accelerating by s(t) direction (m/s^2), s(t) as in ``DisturbanceRecord``.

    A type of its own: a plant compiled for the forces above contains no base-motion
    code (the inertial forces of every body), which is most of its compile time.
    """

    amplitude: float
    frequency_hz: float
    phase: float
    direction: np.ndarray


#: No disturbance (any plant: the weights are not read when the amplitude is 0).
NO_DISTURBANCE = DisturbanceRecord(0.0, 0.0, 0.0, INJECT_POSE, np.zeros(0))


def add_disturbance_force(force, plant, x, J, t, dist):
    """force += the disturbance's generalised force at (x, t) (compiled callers only)."""
    raise NotImplementedError("lt.integrate.add_disturbance_force is called from compiled code")


@overload(add_disturbance_force)
def _add_disturbance_force(force, plant, x, J, t, dist):
    if getattr(dist, "instance_class", None) is BaseMotionRecord:
        def base_motion(force, plant, x, J, t, dist):
            s = dist.amplitude * np.sin(2.0 * np.pi * dist.frequency_hz * t + dist.phase)
            Q = kernels.base_force(plant, t, x, J, s * dist.direction)
            for i in range(force.shape[0]):
                force[i] += Q[i]
        return base_motion
    if getattr(dist, "instance_class", None) is DisturbanceRecord:
        def sinusoid(force, plant, x, J, t, dist):
            s = dist.amplitude * np.sin(2.0 * np.pi * dist.frequency_hz * t + dist.phase)
            w = dist.weights
            if dist.injection == INJECT_ACTUATORS:
                # J^T (s w), one column of J at a time.
                for i in range(force.shape[0]):
                    acc = 0.0
                    for l in range(w.shape[0]):
                        acc += J[l, i] * (s * w[l])
                    force[i] += acc
            else:
                for i in range(force.shape[0]):
                    force[i] += s * w[i]
        return sinusoid
    raise TypingError(f"lt.integrate.add_disturbance_force: {dist} is not a disturbance record")


@njit(cache=True)
def _acceleration(plant, x, xd, tau, t, dist):
    M, h, J = kernels.dynamics(plant, x, xd)
    if not (all_finite(M) and all_finite(h) and all_finite(J)):
        # An RK4 stage left the reachable set: the caller sees a non-finite state and stops.
        return np.full(x.shape[0], np.nan)
    force = mtv_sub(J, tau, h)
    if dist.amplitude != 0.0:
        add_disturbance_force(force, plant, x, J, t, dist)
    # M and force are this stage's own (kernels.dynamics returns new arrays).
    solve_in_place(M, force)
    return force


@njit(cache=True)
def _stage(x, v, h, out):
    """out = x + h v, element by element (the expression ``x + h * v`` without its temporary)."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * v[i]
    return out


@njit(cache=True)
def rk4(plant, x, xd, tau, t, dt, dist):
    """One classical RK4 step from (x, xd) at t (s) over dt (s), actuator forces tau held.

    Returns (x, xd) at t + dt and the acceleration at t (the first stage). The stage
    states are written element by element into four buffers (x4 and v4 reuse those of
    x2 and x3), each with the rounding of the vector expression x + h v it replaces.
    """
    n = x.shape[0]
    half = 0.5 * dt
    a1 = _acceleration(plant, x, xd, tau, t, dist)
    x2, v2 = _stage(x, xd, half, np.empty(n)), _stage(xd, a1, half, np.empty(n))
    a2 = _acceleration(plant, x2, v2, tau, t + half, dist)
    x3, v3 = _stage(x, v2, half, np.empty(n)), _stage(xd, a2, half, np.empty(n))
    a3 = _acceleration(plant, x3, v3, tau, t + half, dist)
    x4, v4 = _stage(x, v3, dt, x2), _stage(xd, a3, dt, x3)
    a4 = _acceleration(plant, x4, v4, tau, t + dt, dist)
    sixth = dt / 6.0
    x_new = np.empty(n)
    xd_new = np.empty(n)
    for i in range(n):
        x_new[i] = x[i] + sixth * (xd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
        xd_new[i] = xd[i] + sixth * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])
    return x_new, xd_new, a1


@njit(cache=True)
def _free_run(plant, x0, xd0, tau, n, dt, dist):
    X = np.empty((n + 1, x0.shape[0]))
    XD = np.empty((n + 1, x0.shape[0]))
    X[0], XD[0] = x0, xd0
    x, xd = x0.copy(), xd0.copy()
    for k in range(n):
        x, xd, _ = rk4(plant, x, xd, tau, k * dt, dt, dist)
        X[k + 1], XD[k + 1] = x, xd
    return X, XD


def simulate_free(robot, x0, xdot0, duration: float, dt: float = 1e-3, tau=None) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the robot's dynamics with constant actuator forces tau (N, default 0).

    Returns the poses and pose rates at every step, each of shape (n + 1, n_dof), NaN
    after the state leaves the reachable set.
    """
    if duration <= 0 or dt <= 0:
        raise ValueError(f"duration and dt must be positive, got duration={duration}, dt={dt}")
    n = int(round(duration / dt))
    tau = np.zeros(robot.n_act) if tau is None else np.asarray(tau, float)
    return _free_run(robot.model, np.ascontiguousarray(x0, dtype=float), np.ascontiguousarray(xdot0, dtype=float),
                     np.ascontiguousarray(tau), n, float(dt), NO_DISTURBANCE)
