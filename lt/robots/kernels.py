"""Compiled kernels of every robot behind one switch on the robot kind.

Every robot packs its geometry and mass properties into tuples of the same types
(``geom = (2-D, 2-D, 2-D, 1-D)``, ``mass = (2-D, 1-D, 1-D, 1-D, 1-D)`` float arrays), so
that one compiled function can serve them all by branching on an integer kind. That
keeps every kernel cacheable by numba (a function passed as an argument is not), and
lets a compiled simulation loop call any robot's model.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lt.robots import pus6_kernels as k6
from lt.robots import sps3_kernels as k3
from lt.rotations import mv, solve_small

__all__ = [
    "SPS3", "PUS6", "PUS6_RODS", "CONVERGED", "MAX_ITER", "SINGULAR", "NOT_FINITE", "STATUS_NAMES",
    "ik_batch", "system", "jacobian_batch", "dynamics", "potential_batch", "newton_one", "newton_batch",
    "forward_dynamics_batch", "inverse_dynamics_batch", "mass_bias_batch",
]

#: Robot kinds. PUS6_RODS is the 6-PUS closure written as rod-length errors, which is
#: defined at every pose (its forward kinematics falls back on it).
SPS3, PUS6, PUS6_RODS = 0, 1, 2
CONVERGED, MAX_ITER, SINGULAR, NOT_FINITE = 0, 1, 2, 3
STATUS_NAMES = ("converged", "max_iterations", "singular", "not_finite")


@njit(cache=True)
def ik_batch(kind, X, geom):
    """Actuator coordinates for a batch of poses X (n, n_dof); NaN where unreachable."""
    if kind == SPS3:
        return k3._ik(X, geom)
    return k6._ik(X, geom)


@njit(cache=True)
def system(kind, x, q, geom):
    """(IK(x) - q, dIK/dx) at one pose: the Newton-Raphson system of forward kinematics."""
    if kind == SPS3:
        return k3._system(x, q, geom)
    if kind == PUS6:
        return k6._system(x, q, geom)
    return k6._rod_system(x, q, geom)


@njit(cache=True)
def jacobian_batch(kind, X, geom):
    """The actuator Jacobians (n, n_act, n_dof) with qdot = J xdot."""
    if kind == SPS3:
        return k3._jacobian(X, geom)
    return k6._jacobian(X, geom)


@njit(cache=True)
def dynamics(kind, x, xd, geom, mass):
    """(M, h, J) at one state: M(x) xdd + h(x, xd) = J^T tau in pose coordinates."""
    if kind == SPS3:
        return k3._dynamics(x, xd, geom, mass)
    return k6._dynamics(x, xd, geom, mass)


@njit(cache=True)
def potential_batch(kind, X, geom, mass):
    """Gravity potential energy (J) of a batch of poses."""
    if kind == SPS3:
        return k3._potential(X, geom, mass)
    return k6._potential(X, geom, mass)


@njit(cache=True)
def newton_one(kind, geom, q, x0, tol, max_iter):
    """Newton-Raphson on system(kind) from x0: (x, iterations, |residual| in m, status)."""
    x = x0.copy()
    res = np.inf
    for it in range(max_iter + 1):
        r, jac = system(kind, x, q, geom)
        res = np.sqrt(np.sum(r * r))
        if not np.isfinite(res):
            return x, it, res, NOT_FINITE
        if res < tol:
            return x, it, res, CONVERGED
        if it == max_iter:
            break
        # A step through a (nearly) singular Jacobian is not a Newton step: stop honestly.
        step, pivots = solve_small(jac, r)
        if not pivots > 1e-12:
            return x, it, res, SINGULAR
        x = x - step
    return x, max_iter, res, MAX_ITER


@njit(cache=True)
def newton_batch(kind, geom, Q, X0, tol, max_iter):
    """``newton_one`` for each row of Q (n, n_act) from X0 (n, n_dof)."""
    n = Q.shape[0]
    X = np.empty_like(X0)
    iters = np.empty(n, dtype=np.int64)
    resid = np.empty(n)
    status = np.empty(n, dtype=np.int64)
    for k in range(n):
        X[k], iters[k], resid[k], status[k] = newton_one(kind, geom, Q[k], X0[k], tol, max_iter)
    return X, iters, resid, status


@njit(cache=True)
def _solve_or_nan(A, b):
    """A^-1 b, or NaN where A is singular to working precision (the callers raise)."""
    x, pivots = solve_small(A, b)
    if not pivots > 1e-12:
        x[:] = np.nan
    return x


@njit(cache=True)
def forward_dynamics_batch(kind, geom, mass, X, Xd, Tau):
    out = np.empty_like(X)
    for n in range(X.shape[0]):
        M, h, J = dynamics(kind, X[n], Xd[n], geom, mass)
        out[n] = _solve_or_nan(M, mv(J.T, Tau[n]) - h)
    return out


@njit(cache=True)
def inverse_dynamics_batch(kind, geom, mass, X, Xd, Xdd, n_act):
    out = np.empty((X.shape[0], n_act))
    for n in range(X.shape[0]):
        M, h, J = dynamics(kind, X[n], Xd[n], geom, mass)
        out[n] = _solve_or_nan(np.ascontiguousarray(J.T), mv(M, Xdd[n]) + h)
    return out


@njit(cache=True)
def mass_bias_batch(kind, geom, mass, X, Xd):
    d = X.shape[1]
    Ms = np.empty((X.shape[0], d, d))
    hs = np.empty((X.shape[0], d))
    for n in range(X.shape[0]):
        Ms[n], hs[n], _ = dynamics(kind, X[n], Xd[n], geom, mass)
    return Ms, hs
