"""The closed loop of the paper's Fig. 8 as one compiled kernel, for any plant.

Each controller sample k (t_k = k T_c):

1. the tracker's encoders read the actuator coordinates q = IK(x), quantised and noisy
   (``lt.sim.sensing``, Eq. S1); the measured pose is FK of the readings in the
   controller's model of the geometry (``lt.robots.kernels.measure``, Newton-Raphson from
   the previous measured pose, whose IK and Jacobian the last sample computed), and the
   rates come from an observer on the readings (Eq. S2) mapped by the model's Jacobian,
   or, for ideal sensing, from the true J(x) xdot; with ``measure_fk`` off the controller
   sees the true pose;
2. the controller step (``lt.control.step.controller_step``) turns the measured state
   and the reference into u (plus a feedforward u_ff, the same for every scheme) and the
   actuator forces tau = J^-T u at the measured pose, clipped to the force limits (a pose
   beyond ``max_condition`` ends the run as singular);
3. the plant integrates M xdd + h = J^T tau + p(t) over T_c with ``substeps`` classical
   RK4 steps (``lt.integrate.rk4_step``, in place, on arrays made once per run), tau
   held (zero-order hold) and the disturbance p(t) evaluated at every stage.

Before step 1, the reference and then the true pose of sample k go through the plant's
physical checks (``lt.robots.kernels.first_limit``: a passive joint out of its cone, a
collision, an end stop). A sample that fails one is recorded (steps 1 and 2) and is the
run's last: status ``limit``, whatever else stops the run at that sample.

The plant and the controller's model are robot model records (``lt.robots.kernels``);
their types select the compiled code, so one specialisation of this loop holds one
robot's and one law's code. The run stops early, with a status, when the state stops
being finite or leaves the bounds, when forward kinematics fails, at a singular pose or
at a physical limit; the arrays keep their shapes and hold NaN after the stop.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from lt.control.step import controller_step
from lt.integrate import INJECT_ACTUATORS, INJECT_POSE, BaseMotionRecord, DisturbanceRecord, rk4_step, rk4_work
from lt.robots import kernels
from lt.rotations import all_finite, copy_into, mv_into, put_row, solve_in_place
from lt.sim import sensing

__all__ = ["closed_loop", "LoopSettings", "DisturbanceRecord", "STATUS", "OK", "DIVERGED", "FK_FAILED",
           "SINGULAR", "LIMIT", "INJECT_POSE", "INJECT_ACTUATORS", "BaseMotionRecord"]

OK, DIVERGED, FK_FAILED, SINGULAR, LIMIT = 0, 1, 2, 3, 4
STATUS = ("ok", "diverged", "fk_failed", "singular", "limit")


class LoopSettings(NamedTuple):
    """substeps: RK4 plant steps per controller sample; measure_fk, fk_tolerance (m),
    fk_max_iterations: the sensor; error_bound, rate_bound (n_dof,): a run whose
    |x - x_d| or |xdot| exceeds them on any axis has diverged; same_model: the
    controller's model is the plant (then the plant's Jacobian is reused)."""

    substeps: int
    measure_fk: bool
    fk_tolerance: float
    fk_max_iterations: int
    error_bound: np.ndarray
    rate_bound: np.ndarray
    same_model: bool = True


@njit(cache=True)
def closed_loop(plant, model, ctrl, state, ref_x, ref_xd, ref_xdd, u_ff, dist, x0, xd0, settings, sensor, limits):
    """Simulate the loop over the reference samples; see the module docstring.

    Parameters
    ----------
    plant : robot model record
        What is integrated.
    model : robot model record
        The controller's model of the plant, of the plant's type: its forward kinematics
        and Jacobian, and M, h for the model-based laws (``lt.robots.mismatch``).
    ctrl : lt.control.step.ControllerRecord
    state : lt.control.step.ControllerState
        Reset by the caller, updated in place.
    ref_x, ref_xd, ref_xdd : ndarray (N + 1, n_dof)
        The reference at the controller samples t_k = k T_c.
    u_ff : ndarray (N + 1, n_dof)
        The feedforward of each sample, N or N m (``lt.control.gravity``).
    dist : lt.integrate.DisturbanceRecord or lt.integrate.BaseMotionRecord
    x0, xd0 : ndarray (n_dof,)
        Initial pose and rate.
    settings : LoopSettings
    sensor : lt.sim.sensing.SensorRecord
        The encoders' resolution and noise, and how the rates are estimated.
    limits : the plant's limits record (``ParallelRobot.limits``)
        ``lt.robots.kernels.NO_LIMITS`` checks nothing.

    Returns
    -------
    X, XD, XDD, XM, XDM : (N + 1, n_dof) true poses, rates and accelerations (at t_k,
    under tau_k) and measured poses and rates; U : (N + 1, n_dof) generalised forces,
    TAU, Q : (N + 1, n_act) forces and actuator coordinates; CLIPPED : (N + 1,) bool,
    COND : (N + 1,) cond(J), FK_ITER : (N + 1,); status : int (``STATUS``), stop : int,
    the last sample with a valid state; limit_check, limit_source : for status ``limit``,
    the failing check (an index into the plant's ``physical_checks``) and 0 when the
    reference failed it, 1 when the true pose did; -1 otherwise.
    """
    N = ref_x.shape[0] - 1
    n = x0.shape[0]
    m = ctrl.force_limit.shape[0]
    t_c = ctrl.sample_time
    n_sub = settings.substeps
    X = np.full((N + 1, n), np.nan)
    XD = np.full((N + 1, n), np.nan)
    XDD = np.full((N + 1, n), np.nan)
    XM = np.full((N + 1, n), np.nan)
    XDM = np.full((N + 1, n), np.nan)
    U = np.full((N + 1, n), np.nan)
    TAU = np.full((N + 1, m), np.nan)
    Q = np.full((N + 1, m), np.nan)
    CLIPPED = np.zeros(N + 1, dtype=np.bool_)
    COND = np.full(N + 1, np.nan)
    FK_ITER = np.zeros(N + 1, dtype=np.int64)
    x = x0.copy()
    xd = xd0.copy()
    xm = x0.copy()
    # The model's IK and Jacobian at the last measured pose: where the next sample's
    # forward kinematics starts (``lt.robots.kernels.newton_from``).
    zeros = np.zeros(m)  # system(., x, 0) is IK(x): the q of the calls below
    qm, Jm = kernels.system(model, xm, zeros)
    z = np.empty(m)
    # The measured rate: Jm's elimination and the solution, in arrays made once.
    J_solve = np.empty((m, n))
    xdm = np.empty(n)
    q_hat = np.zeros(m)
    v_hat = np.zeros(m)
    h_s = t_c / n_sub
    work = rk4_work(n, m)
    # The records' arrays, read once: each read of an array field takes a reference count.
    noise, resolution = sensor.noise, sensor.resolution
    memory, u_held, tau_held, condition = state.memory, state.u, state.tau, state.condition
    error_bound, rate_bound = settings.error_bound, settings.rate_bound
    status = OK
    stop = N
    limit_check, limit_source = -1, -1
    for k in range(N + 1):
        t = k * t_c
        put_row(X, k, x)
        put_row(XD, k, xd)
        limit_check, limit_source = kernels.first_limit(limits, ref_x[k], x)
        if limit_check >= 0:
            stop = k
        q, J = kernels.system(plant, x, zeros)
        if not (all_finite(q) and all_finite(J)):
            status, stop = DIVERGED, k
            break
        put_row(Q, k, q)
        if settings.measure_fk:
            sensing.read_encoders(q, noise[k], resolution, z)
            xm, it, _, st, Jm, qm = kernels.measure(model, z, xm, qm, Jm, settings.fk_tolerance,
                                                    settings.fk_max_iterations)
            FK_ITER[k] = it
            if st != kernels.CONVERGED:
                status, stop = FK_FAILED, k
                break
            if sensor.rate_mode == sensing.RATE_OBSERVER:
                if k == 0:
                    sensing.observer_reset(q_hat, v_hat, z)
                else:
                    sensing.observer_update(q_hat, v_hat, z, sensor.alpha, sensor.beta, t_c)
                for i in range(m):
                    xdm[i] = v_hat[i]
            else:
                mv_into(J, xd, xdm)
            copy_into(Jm, J_solve)
            solve_in_place(J_solve, xdm)
        else:
            xm = x.copy()
            for i in range(n):
                xdm[i] = xd[i]
            Jm = J if settings.same_model else kernels.system(model, x, q)[1]
        put_row(XM, k, xm)
        put_row(XDM, k, xdm)
        if k == N:
            break
        controller_step(ctrl, model, state, t, xm, xdm, ref_x[k], ref_xd[k], ref_xdd[k], Jm, u_ff[k])
        cond = condition[0]
        put_row(U, k, u_held)
        put_row(TAU, k, tau_held)
        CLIPPED[k] = memory[2 * n] > 0.5
        COND[k] = cond
        if not cond <= ctrl.max_condition:
            status, stop = SINGULAR, k
            break
        if limit_check >= 0:
            break
        for j in range(n_sub):
            rk4_step(plant, x, xd, tau_held, t + j * h_s, h_s, dist, work)
            if j == 0:
                put_row(XDD, k, work.a1)
        bad = not (all_finite(x) and all_finite(xd))
        if not bad:
            for i in range(n):
                if abs(x[i] - ref_x[k + 1, i]) > error_bound[i] or abs(xd[i]) > rate_bound[i]:
                    bad = True
        if bad:
            status, stop = DIVERGED, k
            break
    if limit_check >= 0:
        status = LIMIT
    return X, XD, XDD, XM, XDM, U, TAU, Q, CLIPPED, COND, FK_ITER, status, stop, limit_check, limit_source
