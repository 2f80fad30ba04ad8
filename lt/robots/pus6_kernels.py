"""Compiled kernels of the 6-PUS platform (see ``lt.robots.pus6`` for the model).

geom = (A (6, 3) slider zero points, Bp (6, 3) platform joints in the platform frame,
U (6, 3) slider axes, (r, branch_1..6) (7,): rod length and the +-1 root of each limb);
mass = (I (3, 3) about the centre of mass in the platform frame, (m,) (1,), e (3,) the
centre-of-mass offset in the platform frame, g (3,), (m_s,) (1,) the slider mass). The
layout is the one every robot shares (``lt.robots.kernels``). An unreachable limb gives
NaN here; the Python wrappers raise.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lt.rotations import (
    dot,
    euler_rate_derivatives_one,
    euler_rate_one,
    mm,
    mtm,
    mv,
    rot_derivatives_one,
    rot_one,
    skew_one,
)


@njit(cache=True)
def _limbs(x, geom):
    """Slider positions q (6,), rods rho (6, 3), R b_i (6, 3) and dq/dx (6, 6) for one pose."""
    A, Bp, U, s_ = geom
    r, branch = s_[0], s_[1:]
    R = rot_one(x[3:])
    dR = rot_derivatives_one(x[3:])
    q = np.empty(6)
    rho = np.empty((6, 3))
    Rb = np.empty((6, 3))
    J = np.empty((6, 6))
    for i in range(6):
        b = mv(R, Bp[i])
        Rb[i] = b
        v = x[:3] + b - A[i]
        uv = dot(U[i], v)
        disc = uv * uv - dot(v, v) + r * r
        if disc < 0.0:
            q[i] = np.nan
            rho[i] = np.nan
            J[i] = np.nan
            continue
        q[i] = uv + branch[i] * np.sqrt(disc)
        rho[i] = v - q[i] * U[i]
        # Implicit differentiation of |rho|^2 = r^2: dq = rho.dv / rho.u.
        ru = dot(rho[i], U[i])
        for k in range(3):
            J[i, k] = rho[i, k] / ru
            J[i, 3 + k] = dot(rho[i], mv(dR[k], Bp[i])) / ru
    return q, rho, Rb, J


@njit(cache=True)
def _ik(X, geom):
    Q = np.empty((X.shape[0], 6))
    for n in range(X.shape[0]):
        Q[n] = _limbs(X[n], geom)[0]
    return Q


@njit(cache=True)
def _system(x, q, geom):
    qx, _, _, J = _limbs(x, geom)
    return qx - q, J


@njit(cache=True)
def _rod_system(x, q, geom):
    """The closure written as rod-length errors, (|rho_i|^2 - r^2) / 2r in m, and its
    Jacobian. Unlike IK(x) - q it is defined at every pose, so Newton steps that leave
    the reachable set can come back; it does not know the slider branch."""
    A, Bp, U, s_ = geom
    r = s_[0]
    R = rot_one(x[3:])
    dR = rot_derivatives_one(x[3:])
    f = np.empty(6)
    jac = np.empty((6, 6))
    for i in range(6):
        rho = x[:3] + mv(R, Bp[i]) - A[i] - q[i] * U[i]
        f[i] = (dot(rho, rho) - r * r) / (2.0 * r)
        for k in range(3):
            jac[i, k] = rho[k] / r
            jac[i, 3 + k] = dot(rho, mv(dR[k], Bp[i])) / r
    return f, jac


@njit(cache=True)
def _jacobian(X, geom):
    out = np.empty((X.shape[0], 6, 6))
    for n in range(X.shape[0]):
        out[n] = _limbs(X[n], geom)[3]
    return out


@njit(cache=True)
def _screw_jacobians(X, geom):
    """J_x (n, 6, 6), rows (n_i, R b_i x n_i), and the diagonal of J_q (n, 6), n_i . u_i."""
    U, r = geom[2], geom[3][0]
    Jx = np.empty((X.shape[0], 6, 6))
    jq = np.empty((X.shape[0], 6))
    for n in range(X.shape[0]):
        _, rho, Rb, _ = _limbs(X[n], geom)
        for i in range(6):
            s = rho[i] / r
            Jx[n, i, :3] = s
            Jx[n, i, 3:] = np.cross(Rb[i], s)
            jq[n, i] = dot(s, U[i])
    return Jx, jq


@njit(cache=True)
def _dynamics(x, xd, geom, mass):
    """M_x, h and J for one pose, with M_x xdd + h = J^T tau (see the module docstring)."""
    Ib, a_, e, g, c_ = mass
    m, ms = a_[0], c_[0]
    thd = xd[3:]
    R = rot_one(x[3:])
    dR = rot_derivatives_one(x[3:])
    E = euler_rate_one(x[3:])
    dE = euler_rate_derivatives_one(x[3:])
    c = mv(R, e)
    C = skew_one(c)
    # Centre-of-mass velocity v_c = p' - C E thd; angular velocity w = E thd.
    Ac = mm(C, E)
    IbRt = mm(Ib, R.T)
    Iw = mm(R, IbRt)
    IwE = mm(Iw, E)
    M = np.zeros((6, 6))
    for i in range(3):
        M[i, i] = m
    M[:3, 3:] = -m * Ac
    M[3:, :3] = -m * Ac.T
    M[3:, 3:] = m * mtm(Ac, Ac) + mtm(E, IwE)
    h = np.zeros(6)
    dM = np.zeros((6, 6))
    for k in range(3):
        dc = mv(dR[k], e)
        dA = mm(skew_one(dc), E) + mm(C, dE[k])
        t = mm(dR[k], IbRt)
        dIw = t + t.T
        tA = mtm(dA, Ac)
        tE = mtm(dE[k], IwE)
        dM[:3, 3:] = -m * dA
        dM[3:, :3] = -m * dA.T
        dM[3:, 3:] = m * (tA + tA.T) + tE + tE.T + mtm(E, mm(dIw, E))
        # Lagrange: d/dt(M xd) - dT/dx = M xdd + sum_k (dM_k xd) xd_k - xd^T dM xd / 2.
        dMxd = mv(dM, xd)
        h += dMxd * thd[k]
        h[3 + k] -= 0.5 * dot(xd, dMxd) + m * dot(g, dc)
    h[:3] -= m * g
    q, rho, Rb, J = _limbs(x, geom)
    if ms > 0.0:
        # T_s = m_s |J xd|^2 / 2 gives m_s J^T (J xdd + Jdot xd); Jdot xd from
        # differentiating rho.(v' - qdot u) = 0 once more.
        U = geom[2]
        w = mv(E, thd)
        Ed = np.zeros((3, 3))
        for k in range(3):
            Ed += dE[k] * thd[k]
        wd = mv(Ed, thd)
        qd = mv(J, xd)
        bias = np.empty(6)
        for i in range(6):
            b = Rb[i]
            rhod = xd[:3] + np.cross(w, b) - qd[i] * U[i]
            quad = np.cross(wd, b) + np.cross(w, np.cross(w, b))
            bias[i] = (dot(rho[i], quad) + dot(rhod, rhod)) / dot(rho[i], U[i]) - dot(g, U[i])
        M += ms * mtm(J, J)
        h += ms * mv(J.T, bias)
    return M, h, J


@njit(cache=True)
def _potential(X, geom, mass):
    Ib, a_, e, g, c_ = mass
    m, ms = a_[0], c_[0]
    A, U = geom[0], geom[2]
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        out[n] = -m * dot(g, X[n, :3] + mv(rot_one(X[n, 3:]), e))
        if ms > 0.0:
            q = _limbs(X[n], geom)[0]
            for i in range(6):
                out[n] -= ms * dot(g, A[i] + q[i] * U[i])
    return out
