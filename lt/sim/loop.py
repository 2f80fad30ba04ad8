"""The closed loop of the paper's Fig. 8 as one compiled kernel.

Each controller sample k (t_k = k T_c):

1. the tracker's sensors read the actuator coordinates q = IK(x) and rates J(x) xdot;
   the measured pose is FK(q) by Newton-Raphson from the previous measured pose (or
   the true pose, when ``measure_fk`` is off);
2. the control law (``lt.control.laws``) turns the measured state and the reference
   into a generalised force u;
3. the actuator stage maps u to tau = J^-T u at the measured pose, clipped to the
   force limits (a pose beyond ``max_condition`` ends the run as singular);
4. the plant integrates M xdd + h = J^T tau + p(t) over T_c with ``n_sub`` classical RK4
   steps, tau held (zero-order hold) and the disturbance p(t) evaluated at every stage.

The run stops early, with a status, when the state stops being finite or leaves the
bounds, when forward kinematics fails, or at a singular pose; the arrays keep their
shapes and hold NaN after the stop.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lt.control.laws import actuator_stage, control_law
from lt.robots import kernels
from lt.rotations import mv, rot_derivatives_one, solve_small

__all__ = ["closed_loop", "STATUS", "OK", "DIVERGED", "FK_FAILED", "SINGULAR"]

OK, DIVERGED, FK_FAILED, SINGULAR = 0, 1, 2, 3
STATUS = ("ok", "diverged", "fk_failed", "singular")
#: Where the disturbance enters (``dist[3]``).
INJECT_POSE, INJECT_ACTUATORS, INJECT_BASE_MOTION = 0, 1, 2


@njit(cache=True)
def _finite(v):
    return np.all(np.isfinite(v))


@njit(cache=True)
def _base_motion_force(kind, x, geom, mass, J, a):
    """Q = -(d r_com / dx)^T m a: the inertial force of a base accelerating by a (m/s^2).

    r_com = p + R e, so the angular part is -(dR/dx_k m e) . a; the 6-PUS adds -m a on
    its positions and -J^T (m_s u_i . a) for slider masses.
    """
    n = x.shape[0]
    Q = np.zeros(n)
    dR = rot_derivatives_one(x[n - 3:])
    if kind == kernels.SPS3:
        me = mass[2]
    else:
        m = mass[1][0]
        me = m * mass[2]
        for i in range(3):
            Q[i] = -m * a[i]
        ms = mass[4][0]
        if ms > 0.0:
            U = geom[2]
            f = np.empty(U.shape[0])
            for i in range(U.shape[0]):
                f[i] = -ms * (U[i, 0] * a[0] + U[i, 1] * a[1] + U[i, 2] * a[2])
            Q += mv(J.T, f)
    for k in range(3):
        Q[n - 3 + k] -= np.sum(mv(dR[k], me) * a)
    return Q


@njit(cache=True)
def _acceleration(kind, geom, mass, x, xd, tau, t, dist):
    M, h, J = kernels.dynamics(kind, x, xd, geom, mass)
    if not (_finite(M) and _finite(h) and _finite(J)):
        # An RK4 stage left the reachable set: the loop sees a non-finite state and stops.
        return np.full(x.shape[0], np.nan)
    amp, freq, phase, mode = dist[0], dist[1], dist[2], dist[3]
    force = mv(J.T, tau) - h
    if amp != 0.0:
        s = amp * np.sin(2.0 * np.pi * freq * t + phase)
        if mode == INJECT_ACTUATORS:
            force += mv(J.T, s * dist[4:])
        elif mode == INJECT_BASE_MOTION:
            force += _base_motion_force(kind, x, geom, mass, J, s * dist[4:7])
        else:
            force += s * dist[4:]
    return solve_small(M, force)[0]


@njit(cache=True)
def _rk4(kind, geom, mass, x, xd, tau, t, dt, dist):
    a1 = _acceleration(kind, geom, mass, x, xd, tau, t, dist)
    x2, v2 = x + 0.5 * dt * xd, xd + 0.5 * dt * a1
    a2 = _acceleration(kind, geom, mass, x2, v2, tau, t + 0.5 * dt, dist)
    x3, v3 = x + 0.5 * dt * v2, xd + 0.5 * dt * a2
    a3 = _acceleration(kind, geom, mass, x3, v3, tau, t + 0.5 * dt, dist)
    x4, v4 = x + dt * v3, xd + dt * a3
    a4 = _acceleration(kind, geom, mass, x4, v4, tau, t + dt, dist)
    x_new = x + dt / 6.0 * (xd + 2.0 * v2 + 2.0 * v3 + v4)
    xd_new = xd + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return x_new, xd_new


@njit(cache=True)
def closed_loop(kind, geom, mass, scheme, p, state, rules, model_scale, needs_model, force_limit, max_condition,
                ref_x, ref_xd, ref_xdd, t_c, n_sub, dist, x0, xd0, measure_fk, fk_tol, fk_max_iter,
                error_bound, rate_bound):
    """Simulate the loop over the reference samples; see the module docstring.

    Parameters
    ----------
    kind, geom, mass
        The plant (``robot.kind_id``, ``robot.geom``, ``robot.mass``).
    scheme, p, state, rules
        The controller's law id, packed gains, state (updated in place) and rule base.
    model_scale : float
        The controller's model is model_scale x (M, h) of the plant (mismatch study).
    needs_model : bool
        Whether the law reads (M, h); the others skip computing them.
    force_limit : ndarray (n_act,), N
    max_condition : float
    ref_x, ref_xd, ref_xdd : ndarray (N + 1, n_dof)
        The reference at the controller samples t_k = k t_c.
    t_c : float
        Controller sample period, s.
    n_sub : int
        RK4 plant steps per controller sample.
    dist : ndarray (4 + n_dof,)
        Amplitude, frequency (Hz), phase (rad), where it enters and its weights, for
        s(t) = A sin(2 pi f t + phase): INJECT_POSE adds w_i s(t) to the generalised
        force of pose axis i; INJECT_ACTUATORS adds J^T (w s(t)) (w per actuator);
        INJECT_BASE_MOTION accelerates the base by s(t) d (m/s^2, d = w[:3]).
    x0, xd0 : ndarray (n_dof,)
        Initial pose and rate.
    measure_fk : bool
    fk_tol : float, m
    fk_max_iter : int
    error_bound : ndarray (n_dof,)
        A run whose |x - x_d| exceeds this on any axis has diverged.
    rate_bound : ndarray (n_dof,)
        Likewise for |xdot|.

    Returns
    -------
    X, XD, XM, XDM : (N + 1, n_dof) true and measured poses and rates
    U : (N + 1, n_dof) generalised forces, TAU, Q : (N + 1, n_act) forces and actuator
    coordinates, CLIPPED : (N + 1,) bool, COND : (N + 1,) cond(J), FK_ITER : (N + 1,)
    status : int (``STATUS``), stop : int, the last sample with a valid state.
    """
    N = ref_x.shape[0] - 1
    n = x0.shape[0]
    m = force_limit.shape[0]
    X = np.full((N + 1, n), np.nan)
    XD = np.full((N + 1, n), np.nan)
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
    M0 = np.zeros((n, n))
    h0 = np.zeros(n)
    h_s = t_c / n_sub
    status = OK
    stop = N
    for k in range(N + 1):
        t = k * t_c
        X[k] = x
        XD[k] = xd
        q, J = kernels.system(kind, x, np.zeros(m), geom)
        if not (_finite(q) and _finite(J)):
            status, stop = DIVERGED, k
            break
        Q[k] = q
        if measure_fk:
            xm, it, _, st = kernels.newton_one(kind, geom, q, xm, fk_tol, fk_max_iter)
            FK_ITER[k] = it
            if st != kernels.CONVERGED:
                status, stop = FK_FAILED, k
                break
            Jm = kernels.system(kind, xm, q, geom)[1]
            xdm = solve_small(Jm, mv(J, xd))[0]
        else:
            xm = x.copy()
            xdm = xd.copy()
            Jm = J
        XM[k] = xm
        XDM[k] = xdm
        if k == N:
            break
        if needs_model:
            M, h, _ = kernels.dynamics(kind, xm, xdm, geom, mass)
            M = model_scale * M
            h = model_scale * h
        else:
            M, h = M0, h0
        u = control_law(scheme, p, state, rules, t_c, t, xm, xdm, ref_x[k], ref_xd[k], ref_xdd[k], M, h)
        tau, clipped, cond = actuator_stage(Jm, u, force_limit, max_condition)
        state[2 * n] = 1.0 if clipped else 0.0
        U[k] = u
        TAU[k] = tau
        CLIPPED[k] = clipped
        COND[k] = cond
        if not cond <= max_condition:
            status, stop = SINGULAR, k
            break
        for j in range(n_sub):
            x, xd = _rk4(kind, geom, mass, x, xd, tau, t + j * h_s, h_s, dist)
        bad = not (_finite(x) and _finite(xd))
        if not bad:
            for i in range(n):
                if abs(x[i] - ref_x[k + 1, i]) > error_bound[i] or abs(xd[i]) > rate_bound[i]:
                    bad = True
        if bad:
            status, stop = DIVERGED, k
            break
    return X, XD, XM, XDM, U, TAU, Q, CLIPPED, COND, FK_ITER, status, stop
