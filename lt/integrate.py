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

__all__ = ["DisturbanceRecord", "BaseMotionRecord", "INJECT_POSE", "INJECT_ACTUATORS", "NO_DISTURBANCE", "RK4Work",
           "rk4_work", "rk4_step", "rk4", "simulate_free"]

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


class RK4Work(NamedTuple):
    """The arrays of RK4 steps, made once by a caller that takes many (``rk4_work``).

    M (n, n), h (n,), J (m, n): a stage's dynamics; a1..a4 (n,): the stage accelerations
    (a1 at the step's start); x2, v2, x3, v3 (n,): the stage states, x2 and x3 holding
    the fourth stage's state and rate.
    """

    M: np.ndarray
    h: np.ndarray
    J: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    a3: np.ndarray
    a4: np.ndarray
    x2: np.ndarray
    v2: np.ndarray
    x3: np.ndarray
    v3: np.ndarray


@njit(cache=True)
def rk4_work(n, m):
    """The arrays of RK4 steps of a plant with n pose coordinates and m actuators."""
    return RK4Work(np.empty((n, n)), np.empty(n), np.empty((m, n)), np.empty(n), np.empty(n), np.empty(n),
                   np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n))


@njit(cache=True)
def _stage(x, v, h, out):
    """out = x + h v, element by element (the expression ``x + h * v`` without its temporary)."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * v[i]


@njit(cache=True)
def rk4_step(plant, x, xd, tau, t, dt, dist, work):
    """One classical RK4 step from (x, xd) at t (s) over dt (s), actuator forces tau held,
    in place: x and xd (C-contiguous) become the state at t + dt, and work.a1 holds the
    acceleration at t (the first stage). ``work`` is ``rk4_work(n, m)``: for a robot that
    registers ``dynamics_into``, a loop of steps allocates no array.

    Each stage state is written element by element, with the rounding of the vector
    expression x + h v it replaces, and the new state element by element from the old.
    """
    n = x.shape[0]
    half = 0.5 * dt
    M, h, J = work.M, work.h, work.J
    a1, a2, a3, a4 = work.a1, work.a2, work.a3, work.a4
    v2, v3 = work.v2, work.v3
    # Stage s is evaluated at (xs[s], vs[s], t + offset) into acceleration[s]; the fourth
    # stage's state and rate go into the buffers of x2 and x3, no longer needed then.
    xs = (x, work.x2, work.x3, work.x2)
    vs = (xd, v2, v3, work.x3)
    acceleration = (a1, a2, a3, a4)
    # The stages are one loop, not calls of a stage function: a call takes a reference to
    # every array among its arguments, the plant's among them.
    for stage in range(4):
        xs_, vs_, a = xs[stage], vs[stage], acceleration[stage]
        kernels.dynamics_into(plant, xs_, vs_, M, h, J)
        if not (all_finite(M) and all_finite(h) and all_finite(J)):
            # The stage left the reachable set: the caller sees a non-finite state and stops.
            a[:] = np.nan
        else:
            mtv_sub(J, tau, h, a)
            if dist.amplitude != 0.0:
                offset = 0.0 if stage == 0 else (dt if stage == 3 else half)
                add_disturbance_force(a, plant, xs_, J, t + offset, dist)
            solve_in_place(M, a)
        if stage < 3:
            step = dt if stage == 2 else half
            _stage(x, vs_, step, xs[stage + 1])
            _stage(xd, a, step, vs[stage + 1])
    v4 = work.x3
    sixth = dt / 6.0
    for i in range(n):
        x[i] = x[i] + sixth * (xd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i])
        xd[i] = xd[i] + sixth * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i])


@njit(cache=True)
def rk4(plant, x, xd, tau, t, dt, dist):
    """``rk4_step`` on copies: returns (x, xd) at t + dt and the acceleration at t."""
    work = rk4_work(x.shape[0], tau.shape[0])
    x_new, xd_new = x.copy(), xd.copy()
    rk4_step(plant, x_new, xd_new, tau, t, dt, dist, work)
    return x_new, xd_new, work.a1


@njit(cache=True)
def _free_run(plant, x0, xd0, tau, n, dt, dist):
    X = np.empty((n + 1, x0.shape[0]))
    XD = np.empty((n + 1, x0.shape[0]))
    X[0], XD[0] = x0, xd0
    x, xd = x0.copy(), xd0.copy()
    work = rk4_work(x.shape[0], tau.shape[0])
    for k in range(n):
        rk4_step(plant, x, xd, tau, k * dt, dt, dist, work)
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
