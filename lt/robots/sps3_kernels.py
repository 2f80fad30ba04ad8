"""Compiled kernels of the 3-SPS-1S wrist (see ``lt.robots.sps3`` for the model).

geom = (A (3, 3) base joints, Bp (3, 3) platform joints in the platform frame, an unused
(3, 3) slot, P (3,) the centre); mass = (I_p (3, 3), J_legs (3,), m e (3,), g (3,),
flags (1,): 1 for the printed model). The layout is the one every robot shares, so that
``lt.robots.kernels`` can dispatch on the robot kind inside compiled code.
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
def _ik(X, geom):
    A, Bp, _, P = geom
    Q = np.empty((X.shape[0], 3))
    for n in range(X.shape[0]):
        R = rot_one(X[n])
        for i in range(3):
            acc = 0.0
            for r in range(3):
                v = P[r] + R[r, 0] * Bp[i, 0] + R[r, 1] * Bp[i, 1] + R[r, 2] * Bp[i, 2] - A[i, r]
                acc += v * v
            Q[n, i] = np.sqrt(acc)
    return Q


@njit(cache=True)
def _ik_and_jacobian(x, geom):
    A, Bp, _, P = geom
    R = rot_one(x)
    dR = rot_derivatives_one(x)
    q = np.empty(3)
    J = np.empty((3, 3))
    for i in range(3):
        v = P + mv(R, Bp[i]) - A[i]
        q[i] = np.sqrt(dot(v, v))
        s = v / q[i]
        for k in range(3):
            J[i, k] = dot(s, mv(dR[k], Bp[i]))
    return q, J


@njit(cache=True)
def _system(x, q, geom):
    qx, J = _ik_and_jacobian(x, geom)
    return qx - q, J


@njit(cache=True)
def _jacobian(X, geom):
    out = np.empty((X.shape[0], 3, 3))
    for n in range(X.shape[0]):
        out[n] = _ik_and_jacobian(X[n], geom)[1]
    return out


@njit(cache=True)
def _outer(a, b):
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i] * b[j]
    return out


@njit(cache=True)
def _sandwich(S, Pi, T):
    """S^T Pi T for 3x3 matrices."""
    return mtm(S, mm(Pi, T))


@njit(cache=True)
def _dynamics(x, xd, geom, mass):
    """M_x, h and J for one pose, with M_x xdd + h = J^T tau (see the module docstring)."""
    A, Bp, _, P = geom
    Ib, Jl, me, g, flags = mass
    paper = flags[0]
    R = rot_one(x)
    dR = rot_derivatives_one(x)
    E = euler_rate_one(x)
    dE = euler_rate_derivatives_one(x)
    eye = np.eye(3)
    IbRt = mm(Ib, R.T)
    M = mm(R, IbRt)
    Iw = M.copy()
    dM = np.zeros((3, 3, 3))
    for k in range(3):
        t = mm(dR[k], IbRt)
        dM[k] = t + t.T
    w = mv(E, xd)
    leg_tip = np.zeros(3)
    J = np.empty((3, 3))
    for i in range(3):
        b = mv(R, Bp[i])
        v = P + b - A[i]
        d = np.sqrt(dot(v, v))
        s = v / d
        Pi = eye - _outer(s, s)
        S = skew_one(b)
        c = Jl[i] / (d * d)
        PiS = mm(Pi, S)
        StPiS = mtm(S, PiS)
        M += c * StPiS
        for k in range(3):
            db = mv(dR[k], Bp[i])
            dd = dot(s, db)
            J[i, k] = dd
            ds = mv(Pi, db) / d
            dP = -(_outer(ds, s) + _outer(s, ds))
            dS = skew_one(db)
            dc = -2.0 * Jl[i] * dd / (d * d * d)
            t = mtm(dS, PiS)
            dM[k] += dc * StPiS + c * (t + t.T + _sandwich(S, dP, S))
        leg_tip += c * mv(S, mv(Pi, np.cross(w, np.cross(w, b))))
    ME = mm(M, E)
    Mx = mtm(E, ME)
    h = np.zeros(3)
    if paper > 0.5:
        Ed = np.zeros((3, 3))
        for k in range(3):
            Ed += dE[k] * xd[k]
        torque_g = np.cross(mv(R, me), g)
        h = mv(E.T, np.cross(w, mv(Iw, w)) + leg_tip - torque_g + mv(M, mv(Ed, xd)))
    else:
        dMx = np.empty((3, 3, 3))
        for k in range(3):
            t = mtm(dE[k], ME)
            dMx[k] = t + t.T + _sandwich(E, dM[k], E)
        for k in range(3):
            h += mv(dMx[k], xd) * xd[k]
        for j in range(3):
            h[j] -= 0.5 * dot(xd, mv(dMx[j], xd))
            h[j] -= dot(g, mv(dR[j], me))
    return Mx, h, J


@njit(cache=True)
def _potential(X, geom, mass):
    me, g = mass[2], mass[3]
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        out[n] = -dot(g, mv(rot_one(X[n]), me))
    return out
