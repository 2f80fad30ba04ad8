"""Compiled kernels of the 3-SPS-1S wrist (see ``lt.robots.sps3`` for the model).

The robot's data is one ``SPS3Model`` record; ``lt.robots.kernels`` dispatches on its type.

The kernels work on 3-tuples (``lt.rotations.dot3`` and friends), not small arrays:
they run several times per controller sample inside the compiled closed loop, where each
temporary array would cost a heap allocation. Derivatives of R use dR/dx_k = a_k* R,
with a_k the k-th column of E (``lt.rotations.euler_axes_one``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from lt.robots import kernels
from lt.robots.workspace import segments_farther_than

from lt.rotations import (
    add3,
    cross3,
    dot,
    dot3,
    euler_axes_one,
    euler_axis_derivatives_one,
    mv,
    rot_one,
    rot_rows_one,
    rows_mv3,
    scale3,
    sub3,
)


class SPS3Model(NamedTuple):
    """The 3-SPS-1S as the compiled kernels see it (SI units, base frame unless noted).

    base_joints : (3, 3) A_i, m; platform_joints : (3, 3) B_i in the platform frame, m;
    center : (3,) P, the central spherical joint, m; platform_inertia : (3, 3) I_p about
    P in the platform frame, kg m^2; leg_inertia : (3,) J_i, kg m^2; mass_moment : (3,)
    m e, the platform's first moment about P in the platform frame, kg m; gravity : (3,)
    m/s^2; paper_dynamics : True for Eq. 3 as printed, False for the Lagrangian model.
    """

    base_joints: np.ndarray
    platform_joints: np.ndarray
    center: np.ndarray
    platform_inertia: np.ndarray
    leg_inertia: np.ndarray
    mass_moment: np.ndarray
    gravity: np.ndarray
    paper_dynamics: bool


class SPS3Limits(NamedTuple):
    """The wrist's physical limits (``SPS3.physical_checks``) for the compiled checks.

    d_min, d_max : leg stroke, m; leg_diameter : m; central_clearance : half the sum of
    the leg and central-leg diameters, m; cos_base_cone, cos_platform_cone,
    cos_center_cone : cosines of the spherical joints' cone half-angles.
    """

    model: SPS3Model
    d_min: float
    d_max: float
    leg_diameter: float
    central_clearance: float
    cos_base_cone: float
    cos_platform_cone: float
    cos_center_cone: float


@njit(cache=True)
def _ik(model, X):
    """Eq. 1: d_i = |P + R b_i - a_i| for every pose of X (n, 3)."""
    A, Bp, P = model.base_joints, model.platform_joints, model.center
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
def _system(model, x, q):
    """(IK(x) - q, J) at one pose: leg lengths minus q (3,) in m and J = dq/dx (3, 3),
    J_ik = s_i . (a_k x R b_i)."""
    A, Bp, P = model.base_joints, model.platform_joints, model.center
    R = rot_rows_one(x)
    a0, a1, a2 = euler_axes_one(x)
    f = np.empty(3)
    J = np.empty((3, 3))
    for i in range(3):
        b = rows_mv3(R, (Bp[i, 0], Bp[i, 1], Bp[i, 2]))
        v = (P[0] + b[0] - A[i, 0], P[1] + b[1] - A[i, 1], P[2] + b[2] - A[i, 2])
        d = np.sqrt(dot3(v, v))
        f[i] = d - q[i]
        bs = cross3(b, v)
        J[i, 0] = dot3(a0, bs) / d
        J[i, 1] = dot3(a1, bs) / d
        J[i, 2] = dot3(a2, bs) / d
    return f, J


@njit(cache=True)
def _jacobian(model, X):
    out = np.empty((X.shape[0], 3, 3))
    zeros = np.zeros(3)
    for n in range(X.shape[0]):
        out[n] = _system(model, X[n], zeros)[1]
    return out


@njit(cache=True)
def _leg_energy_gradient(beta, b, s, d, c, u, su, quad, w):
    """d/dx_k of c |Pi (b x w)|^2 at fixed w, where beta = db/dx_k = a_k x b.

    With u = b x w, |Pi u|^2 = |u|^2 - (s.u)^2 (= quad); d, s and c = J/d^2 follow b.
    """
    dd = dot3(s, beta)
    ds = scale3(1.0 / d, sub3(beta, scale3(dd, s)))
    du = cross3(beta, w)
    dc = -2.0 * c * dd / d
    return dc * quad + 2.0 * c * (dot3(u, du) - su * (dot3(ds, u) + dot3(s, du)))


@njit(cache=True)
def _dynamics(model, x, xd):
    """(M_x, h, J) of ``_dynamics_into`` in new arrays."""
    Mx, h, J = np.empty((3, 3)), np.empty(3), np.empty((3, 3))
    _dynamics_into(model, x, xd, Mx, h, J)
    return Mx, h, J


@njit(cache=True)
def _dynamics_into(model, x, xd, Mx, h, J):
    """M_x, h and J for one pose, into the caller's (3, 3), (3,), (3, 3) arrays, with
    M_x xdd + h = J^T tau: the Lagrangian model, or Eq. 3 as printed when
    ``model.paper_dynamics`` (``lt.robots.sps3``).

    M = R I_p R^T + sum_i c_i b_i*^T Pi_i b_i* with c_i = J_i / d_i^2 and
    Pi_i = I - s_i s_i^T, so that b*^T Pi b* = |b|^2 I - b b^T - t t^T, t = s x b. With
    w = E xd the Lagrangian bias is h = Mdot_x xd - grad(xd^T M_x xd) / 2 + grad V, where

        Mdot_x xd = Edot^T M w + E^T (M Edot xd + Mdot w),
        xd^T dM_x/dx_k xd = 2 (dE/dx_k xd).(M w) + w^T dM/dx_k w,

    Mdot w = w x (I_w w) + sum_i d/dt(c_i b_i*^T Pi_i b_i*) w and
    w^T dI_w/dx_k w = 2 a_k . ((I_w w) x w): vectors only, no derivative matrices.
    """
    A, Bp, P = model.base_joints, model.platform_joints, model.center
    Ib, Jl, me, g = model.platform_inertia, model.leg_inertia, model.mass_moment, model.gravity
    paper = model.paper_dynamics
    R = rot_rows_one(x)
    a0, a1, a2 = euler_axes_one(x)
    da1_0, da2_0, da2_1 = euler_axis_derivatives_one(x)
    v0, v1, v2 = xd[0], xd[1], xd[2]
    w = add3(add3(scale3(v0, a0), scale3(v1, a1)), scale3(v2, a2))
    # Columns of Edot (adot_0 = 0) and Edot xd.
    ad1 = scale3(v0, da1_0)
    ad2 = add3(scale3(v0, da2_0), scale3(v1, da2_1))
    wd = add3(scale3(v1, ad1), scale3(v2, ad2))
    # I_w = R I_p R^T, entry (i, j) = R_i . (I_p R_j), rows R_i; symmetric.
    t0, t1, t2 = rows_mv3(Ib, R[0]), rows_mv3(Ib, R[1]), rows_mv3(Ib, R[2])
    i00, i01, i02 = dot3(R[0], t0), dot3(R[0], t1), dot3(R[0], t2)
    i11, i12, i22 = dot3(R[1], t1), dot3(R[1], t2), dot3(R[2], t2)
    m00, m01, m02, m11, m12, m22 = i00, i01, i02, i11, i12, i22
    kdw = (0.0, 0.0, 0.0)  # sum_i d/dt(K_i) w
    g0 = g1 = g2 = 0.0  # sum_i w^T dK_i/dx_k w
    tip = (0.0, 0.0, 0.0)  # the printed model's leg-tip term
    for i in range(3):
        b = rows_mv3(R, (Bp[i, 0], Bp[i, 1], Bp[i, 2]))
        v = (P[0] + b[0] - A[i, 0], P[1] + b[1] - A[i, 1], P[2] + b[2] - A[i, 2])
        d = np.sqrt(dot3(v, v))
        s = scale3(1.0 / d, v)
        c = Jl[i] / (d * d)
        t = cross3(s, b)
        bb = dot3(b, b)
        m00 += c * (bb - b[0] * b[0] - t[0] * t[0])
        m01 -= c * (b[0] * b[1] + t[0] * t[1])
        m02 -= c * (b[0] * b[2] + t[0] * t[2])
        m11 += c * (bb - b[1] * b[1] - t[1] * t[1])
        m12 -= c * (b[1] * b[2] + t[1] * t[2])
        m22 += c * (bb - b[2] * b[2] - t[2] * t[2])
        beta0, beta1, beta2 = cross3(a0, b), cross3(a1, b), cross3(a2, b)
        J[i, 0] = dot3(s, beta0)
        J[i, 1] = dot3(s, beta1)
        J[i, 2] = dot3(s, beta2)
        if paper:
            y = cross3(w, cross3(w, b))
            tip = add3(tip, scale3(c, cross3(b, sub3(y, scale3(dot3(s, y), s)))))
            continue
        bd = cross3(w, b)
        dd = dot3(s, bd)
        sd = scale3(1.0 / d, sub3(bd, scale3(dd, s)))
        cd = -2.0 * c * dd / d
        u = cross3(b, w)
        su = dot3(s, u)
        p = sub3(u, scale3(su, s))  # Pi u
        ud = cross3(bd, w)
        pd = sub3(sub3(ud, scale3(dot3(sd, u) + dot3(s, ud), s)), scale3(su, sd))
        # d/dt (c b*^T Pi b*) w = d/dt (c p x b) at fixed w.
        kdw = add3(kdw, add3(scale3(cd, cross3(p, b)), scale3(c, add3(cross3(pd, b), cross3(p, bd)))))
        quad = dot3(u, u) - su * su
        g0 += _leg_energy_gradient(beta0, b, s, d, c, u, su, quad, w)
        g1 += _leg_energy_gradient(beta1, b, s, d, c, u, su, quad, w)
        g2 += _leg_energy_gradient(beta2, b, s, d, c, u, su, quad, w)
    M = ((m00, m01, m02), (m01, m11, m12), (m02, m12, m22))
    Ma0, Ma1, Ma2 = rows_mv3(M, a0), rows_mv3(M, a1), rows_mv3(M, a2)
    Mx[0, 0] = dot3(a0, Ma0)
    Mx[0, 1] = Mx[1, 0] = dot3(a0, Ma1)
    Mx[0, 2] = Mx[2, 0] = dot3(a0, Ma2)
    Mx[1, 1] = dot3(a1, Ma1)
    Mx[1, 2] = Mx[2, 1] = dot3(a1, Ma2)
    Mx[2, 2] = dot3(a2, Ma2)
    Iw = ((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))
    Iww = rows_mv3(Iw, w)
    Mwd = rows_mv3(M, wd)
    if paper:
        torque_g = cross3(rows_mv3(R, me), g)
        y = add3(sub3(add3(cross3(w, Iww), tip), torque_g), Mwd)
        h[0] = dot3(a0, y)
        h[1] = dot3(a1, y)
        h[2] = dot3(a2, y)
        return
    Mw = rows_mv3(M, w)
    y = add3(Mwd, add3(cross3(w, Iww), kdw))
    c_me = rows_mv3(R, me)
    Iww_w = cross3(Iww, w)
    # dE/dx_k xd: dE/domega xd = xd_1 da_1/domega + xd_2 da_2/domega, dE/dphi xd = xd_2 da_2/dphi.
    de0 = add3(scale3(v1, da1_0), scale3(v2, da2_0))
    de1 = scale3(v2, da2_1)
    h[0] = dot3(a0, y) - (dot3(de0, Mw) + dot3(a0, Iww_w) + 0.5 * g0) - dot3(g, cross3(a0, c_me))
    h[1] = dot3(ad1, Mw) + dot3(a1, y) - (dot3(de1, Mw) + dot3(a1, Iww_w) + 0.5 * g1) - dot3(g, cross3(a1, c_me))
    h[2] = dot3(ad2, Mw) + dot3(a2, y) - (dot3(a2, Iww_w) + 0.5 * g2) - dot3(g, cross3(a2, c_me))


@njit(cache=True)
def _potential(model, X):
    me, g = model.mass_moment, model.gravity
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        out[n] = -dot(g, mv(rot_one(X[n]), me))
    return out


@njit(cache=True)
def _base_force(model, t, x, J, a):
    """Q = -(d r_com / dx)^T m a for a base accelerating by a (m/s^2); r_com = P + R e."""
    Q = np.zeros(3)
    kernels.add_moment_base_force(Q, x, model.mass_moment, a)
    return Q


@njit(cache=True)
def _physical(limits, x):
    """Pass flags of (joint_cones, collisions, leg_lengths) at pose x (``SPS3``'s checks 4, 2, 1).

    Joint cones: each leg's angle from the base normal, its angle from the platform
    normal R e_z and that normal's angle from e_z within their cones. Collisions: the
    legs A_i B_i keep a leg diameter apart and clear the central leg O-P. Leg lengths:
    every d_i in [d_min, d_max].
    """
    model = limits.model
    A, Bp, P = model.base_joints, model.platform_joints, model.center
    R = rot_rows_one(x)
    normal = (R[0][2], R[1][2], R[2][2])
    cones = normal[2] >= limits.cos_center_cone
    lengths = True
    tips = np.empty((3, 3))
    for i in range(3):
        b = rows_mv3(R, (Bp[i, 0], Bp[i, 1], Bp[i, 2]))
        v = (P[0] + b[0] - A[i, 0], P[1] + b[1] - A[i, 1], P[2] + b[2] - A[i, 2])
        d = np.sqrt(dot3(v, v))
        lengths = lengths and limits.d_min <= d <= limits.d_max
        u = scale3(1.0 / d, v)
        cones = cones and u[2] >= limits.cos_base_cone and dot3(u, normal) >= limits.cos_platform_cone
        for r in range(3):
            tips[i, r] = P[r] + b[r]
    collisions = True
    origin = (0.0, 0.0, 0.0)
    post = (P[0], P[1], P[2])
    for i in range(3):
        a_i = (A[i, 0], A[i, 1], A[i, 2])
        b_i = (tips[i, 0], tips[i, 1], tips[i, 2])
        j = (i + 1) % 3
        a_j, b_j = (A[j, 0], A[j, 1], A[j, 2]), (tips[j, 0], tips[j, 1], tips[j, 2])
        collisions = (collisions and segments_farther_than(a_i, b_i, a_j, b_j, limits.leg_diameter)
                      and segments_farther_than(a_i, b_i, origin, post, limits.central_clearance))
    out = np.empty(3, dtype=np.bool_)
    out[0], out[1], out[2] = cones, collisions, lengths
    return out


kernels.register(SPS3Limits, physical=_physical)
kernels.register(SPS3Model, ik=_ik, system=_system, jacobian=_jacobian, dynamics=_dynamics,
                 dynamics_into=_dynamics_into, potential=_potential, base_force=_base_force)
