"""Compiled kernels of every robot, chosen by the type of the robot's model record.

Each robot describes its geometry and mass properties as one ``NamedTuple`` (its
*model record*, e.g. ``lt.robots.sps3_kernels.SPS3Model``) and registers the compiled
functions that implement the operations below for that type (``register``). A compiled
caller, such as the closed loop, calls ``dynamics(model, x, xd)``; numba picks the
implementation from the record's type while typing, so a loop compiled for one robot
contains that robot's code only, and a record of a type nobody registered fails at
typing with an error naming it. There is no default branch.

Operations (``model`` first; one pose x (n_dof,) unless the name ends in ``_batch``):

=====================  ===========================================================
``ik(model, X)``        actuator coordinates (n, n_act) of poses X (n, n_dof), m or
                        rad; NaN where unreachable
``system(model, x, q)`` (IK(x) - q, dIK/dx): the Newton-Raphson system of forward
                        kinematics
``jacobian(model, X)``  actuator Jacobians (n, n_act, n_dof), qdot = J xdot
``dynamics(model, x, xd)`` (M, h, J) with M xdd + h = J^T tau
``dynamics_into(model, x, xd, M, h, J)`` the same written into the caller's
                        arrays M (n_dof, n_dof), h (n_dof,), J (n_act, n_dof)
``potential(model, X)`` gravity potential energy (n,), J
``base_force(model, t, x, J, a)`` generalised force of the base accelerating by a
                        (3,) m/s^2 at time t (s)
``measure(model, q, x0, q0, J0, tol, max_iter)`` forward kinematics from x0,
                        whose IK(x0) = q0 and Jacobian J0 the caller has, for the
                        loop's sensor: (x, iterations, |residual|, status, J, IK(x)),
                        J the actuator Jacobian at x
``physical(limits, x)`` pass flags (n_checks,) of the robot's physical checks
                        (``ParallelRobot.physical_checks``, in that order) at pose x;
                        registered on the robot's *limits record*
                        (``ParallelRobot.limits``), not on its model record
=====================  ===========================================================

``dynamics_into`` is optional: without it, the arrays that ``dynamics`` returns are
copied. The plant's RK4 step calls it four times per step, into arrays that it keeps
for the whole run, so a robot whose kernel writes into them spares the loop three heap
allocations per stage.

``measure`` defaults to Newton-Raphson on ``system`` (``newton_from``), which must
then be IK(x) - q computed as IK(x), then minus q. The loop hands each sample's
``measure`` the IK and Jacobian that the last sample's solve returned at the measured
pose, so that forward kinematics from there costs one ``system`` call less. A mechanism
without physical limits uses ``NO_LIMITS``, whose ``physical`` passes every pose.
Every operation returns new arrays, never arrays of the record, so that a caller may
overwrite them: the plant's RK4 stage solves in its M and Newton-Raphson steps in its
residual (``lt.rotations.solve_in_place``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core.errors import TypingError
from numba.extending import overload

from lt.rotations import all_finite, copy_into, mv, put_row, rot_derivatives_one, solve_in_place, solve_small

__all__ = [
    "OPERATIONS", "CONVERGED", "MAX_ITER", "SINGULAR", "NOT_FINITE", "STATUS_NAMES", "register", "registered",
    "ik", "system", "jacobian", "dynamics", "dynamics_into", "potential", "base_force", "measure", "newton_one",
    "newton_from", "ik_batch", "jacobian_batch", "potential_batch", "newton_batch", "forward_dynamics_batch",
    "inverse_dynamics_batch", "mass_bias_batch", "base_force_one", "dynamics_one", "system_one",
    "add_moment_base_force", "physical", "physical_batch", "physical_one", "first_limit", "NoLimits", "NO_LIMITS",
    "MODEL_OPERATIONS",
]

OPERATIONS = ("ik", "system", "jacobian", "dynamics", "dynamics_into", "potential", "base_force", "measure",
              "physical")
#: The operations of a robot's model record; ``physical`` belongs to its limits record.
MODEL_OPERATIONS = tuple(op for op in OPERATIONS if op != "physical")
#: Operations made of another one when a robot does not register them.
_DERIVED = {"measure": "system", "dynamics_into": "dynamics"}
CONVERGED, MAX_ITER, SINGULAR, NOT_FINITE = 0, 1, 2, 3
STATUS_NAMES = ("converged", "max_iterations", "singular", "not_finite")

_KERNELS: dict[type, dict] = {}


def register(record_type: type, **operations) -> None:
    """Make the compiled ``operations`` (name -> njit function) the kernels of ``record_type``.

    A record type may register a subset (a closure used only by forward kinematics
    registers ``system``); ``measure`` defaults to ``newton_from`` and ``dynamics_into``
    to a copy of ``dynamics``.
    """
    unknown = sorted(set(operations) - set(OPERATIONS))
    if unknown:
        raise ValueError(f"unknown kernel operation(s) {unknown} for {record_type.__name__}; known: {OPERATIONS}")
    _KERNELS[record_type] = dict(operations)


def registered(record) -> tuple[str, ...]:
    """The operations registered for the type of ``record`` (empty for an unknown type)."""
    ops = _KERNELS.get(type(record), {})
    return tuple(op for op in OPERATIONS if op in ops or _DERIVED.get(op) in ops)


def _kernel(op: str, record_type):
    cls = getattr(record_type, "instance_class", None)
    table = _KERNELS.get(cls)
    if table is None:
        known = ", ".join(c.__name__ for c in _KERNELS)
        raise TypingError(f"lt.robots.kernels.{op}: no robot kernels registered for {record_type}; known: {known}")
    if op not in table:
        if _DERIVED.get(op) in table:
            return None
        raise TypingError(f"lt.robots.kernels.{op}: {cls.__name__} registers no {op!r} kernel")
    return table[op]


def _operation(op: str):
    """The stub compiled callers call as ``op(model, ...)``; numba's typing picks the
    kernel registered for the type of ``model``, or makes it of another (``_DERIVED``).

    The overload is the kernel's own Python function, which numba compiles in the
    caller's place, not a function that calls the kernel: each call level takes a
    reference to every array among its arguments (the record's too) and drops it on
    return, two atomic reference counts per array, and the loop calls these operations
    several times per step.
    """

    def stub(model, *args):
        raise NotImplementedError(f"lt.robots.kernels.{op} is called from compiled code (see the *_batch entries)")

    stub.__name__ = stub.__qualname__ = op

    @overload(stub, strict=False)
    def _typed(model, *args):
        kernel = _kernel(op, model)
        if kernel is None:
            kernel = newton_from if op == "measure" else _dynamics_into_of
        return kernel.py_func

    return stub


ik, system, jacobian, dynamics, dynamics_into, potential, base_force, measure, physical = (
    _operation(op) for op in OPERATIONS)


@njit(cache=True)
def _dynamics_into_of(model, x, xd, M, h, J):
    """``dynamics_into`` of a robot that registers ``dynamics`` only: its arrays, copied."""
    M1, h1, J1 = dynamics(model, x, xd)
    for i in range(h.shape[0]):
        h[i] = h1[i]
    copy_into(M1, M)
    copy_into(J1, J)


class NoLimits(NamedTuple):
    """The limits record of a mechanism with no physical limits: every pose passes."""

    n_checks: int = 0


@njit(cache=True)
def _no_physical(limits, x):
    return np.ones(0, dtype=np.bool_)


register(NoLimits, physical=_no_physical)
NO_LIMITS = NoLimits()


@njit(cache=True)
def first_limit(limits, x_ref, x):
    """The first physical check that the reference x_ref, then the pose x, fails.

    Returns (check, source): the index into ``physical_checks`` and 0 for the reference
    or 1 for the pose; (-1, -1) when both pass. A pose that is not finite is not checked.
    """
    for source in range(2):
        pose = x_ref if source == 0 else x
        if all_finite(pose):
            ok = physical(limits, pose)
            for c in range(ok.shape[0]):
                if not ok[c]:
                    return c, source
    return -1, -1


@njit(cache=True)
def newton_one(model, q, x0, tol, max_iter):
    """Newton-Raphson on ``system(model)`` from x0: (x, iterations, |residual| in m, status,
    J), J the system's Jacobian at the returned x (the sensor's Jacobian, for free).
    Any system: the rod closure of ``lt.robots.pus6_kernels`` too."""
    r, jac = system(model, x0, q)
    x, it, res, status, jac, _ = _newton(model, q, x0, r, jac, r, False, tol, max_iter)
    return x, it, res, status, jac


@njit(cache=True)
def newton_from(model, q, x0, q0, jac0, tol, max_iter):
    """``newton_one`` on IK(x) - q from x0, given q0 = IK(x0) and its Jacobian jac0 (the
    last ``newton_from``'s returned IK and J, say): (x, iterations, |residual|, status, J,
    IK(x)). The same iterates to the bit as ``newton_one``, as ``system(model, x, 0)`` is
    IK(x) and ``system(model, x, q)`` is IK(x) - q."""
    return _newton(model, q, x0, q0 - q, jac0, q0, True, tol, max_iter)


@njit(cache=True)
def _newton(model, q, x, r, jac, qx, ik_form, tol, max_iter):
    """The iterations of ``newton_one`` and ``newton_from`` from x (not overwritten) with
    residual r (overwritten by the step) and Jacobian jac (not overwritten); with
    ``ik_form`` the residual is computed as qx = system(model, x, 0), r = qx - q, and qx
    at the returned x is returned too. A singular step stops with status SINGULAR and r
    overwritten: a caller keeps nothing of it."""
    x = x.copy()
    res = np.inf
    zeros = np.zeros(q.shape[0])
    for it in range(max_iter + 1):
        res = np.sqrt(np.sum(r * r))
        if not np.isfinite(res):
            return x, it, res, NOT_FINITE, jac, qx
        if res < tol:
            return x, it, res, CONVERGED, jac, qx
        if it == max_iter:
            break
        # A step through a (nearly) singular Jacobian is not a Newton step: stop honestly.
        # The step through (a copy of) jac: the caller gets the Jacobian at the returned x.
        pivots = solve_in_place(jac.copy(), r)
        if not pivots > 1e-12:
            return x, it, res, SINGULAR, jac, qx
        for i in range(x.shape[0]):
            x[i] -= r[i]
        if ik_form:
            qx, jac = system(model, x, zeros)
            for i in range(r.shape[0]):  # r = qx - q, in r's array (the step's, spent)
                r[i] = qx[i] - q[i]
        else:
            r, jac = system(model, x, q)
    return x, max_iter, res, MAX_ITER, jac, qx


@njit(cache=True)
def add_moment_base_force(Q, x, first_moment, a):
    """Q[-3:] -= (dR/dx_k c) . a for the Euler angles x[-3:], c = m e (kg m, platform frame).

    The rotational part of -(d r_com / dx)^T m a, the inertial force of a base
    accelerating by a (m/s^2), with r_com = p + R e.
    """
    n = x.shape[0]
    dR = rot_derivatives_one(x[n - 3:])
    for k in range(3):
        Q[n - 3 + k] -= np.sum(mv(dR[k], first_moment) * a)


# -- entry points from Python ---------------------------------------------------------


@njit(cache=True)
def ik_batch(model, X):
    return ik(model, X)


@njit(cache=True)
def jacobian_batch(model, X):
    return jacobian(model, X)


@njit(cache=True)
def potential_batch(model, X):
    return potential(model, X)


@njit(cache=True)
def base_force_one(model, t, x, J, a):
    return base_force(model, t, x, J, a)


@njit(cache=True)
def dynamics_one(model, x, xd):
    return dynamics(model, x, xd)


@njit(cache=True)
def system_one(model, x, q):
    return system(model, x, q)


@njit(cache=True)
def newton_batch(model, Q, X0, tol, max_iter):
    """``measure`` (forward kinematics, Newton-Raphson with the robot's fallbacks) for each
    row of Q (n, n_act) from X0 (n, n_dof)."""
    n = Q.shape[0]
    X = np.empty_like(X0)
    iters = np.empty(n, dtype=np.int64)
    resid = np.empty(n)
    status = np.empty(n, dtype=np.int64)
    zeros = np.zeros(Q.shape[1])
    for k in range(n):
        q0, jac0 = system(model, X0[k], zeros)
        x, iters[k], resid[k], status[k], _, _ = measure(model, Q[k], X0[k], q0, jac0, tol, max_iter)
        put_row(X, k, x)
    return X, iters, resid, status


@njit(cache=True)
def physical_one(limits, x):
    return physical(limits, x)


@njit(cache=True)
def physical_batch(limits, X, n_checks):
    """Pass flags (n, n_checks) of the physical checks for each row of X; False for a
    row that is not finite."""
    out = np.zeros((X.shape[0], n_checks), dtype=np.bool_)
    for k in range(X.shape[0]):
        if not all_finite(X[k]):
            continue
        ok = physical(limits, X[k])
        for c in range(n_checks):
            out[k, c] = ok[c]
    return out


@njit(cache=True)
def _solve_or_nan(A, b):
    """A^-1 b, or NaN where A is singular to working precision (the callers raise)."""
    x, pivots = solve_small(A, b)
    if not pivots > 1e-12:
        x[:] = np.nan
    return x


@njit(cache=True)
def forward_dynamics_batch(model, X, Xd, Tau):
    out = np.empty_like(X)
    for n in range(X.shape[0]):
        M, h, J = dynamics(model, X[n], Xd[n])
        out[n] = _solve_or_nan(M, mv(J.T, Tau[n]) - h)
    return out


@njit(cache=True)
def inverse_dynamics_batch(model, X, Xd, Xdd, n_act):
    out = np.empty((X.shape[0], n_act))
    for n in range(X.shape[0]):
        M, h, J = dynamics(model, X[n], Xd[n])
        out[n] = _solve_or_nan(np.ascontiguousarray(J.T), mv(M, Xdd[n]) + h)
    return out


@njit(cache=True)
def mass_bias_batch(model, X, Xd):
    d = X.shape[1]
    Ms = np.empty((X.shape[0], d, d))
    hs = np.empty((X.shape[0], d))
    for n in range(X.shape[0]):
        Ms[n], hs[n], _ = dynamics(model, X[n], Xd[n])
    return Ms, hs
