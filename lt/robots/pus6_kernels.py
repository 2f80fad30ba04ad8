"""Compiled kernels of the 6-PUS platform (see ``lt.robots.pus6`` for the model).

The robot's data is one ``PUS6Model`` record; ``lt.robots.kernels`` dispatches on its
type. An unreachable limb gives NaN here; the Python wrappers raise.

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


class PUS6Model(NamedTuple):
    """The 6-PUS as the compiled kernels see it (SI units, base frame unless noted).

    slider_origins : (6, 3) A_i, the sliders' zero points, m; platform_joints : (6, 3)
    B_i in the platform frame, m; slider_axes : (6, 3) unit u_i; rod_length : r, m;
    branches : (6,) the +-1 root of each limb's Eq. 10; platform_inertia : (3, 3) I about
    the centre of mass in the platform frame, kg m^2; platform_mass : m, kg; com_offset :
    (3,) e in the platform frame, m; gravity : (3,) m/s^2; slider_mass : m_s, kg.
    """

    slider_origins: np.ndarray
    platform_joints: np.ndarray
    slider_axes: np.ndarray
    rod_length: float
    branches: np.ndarray
    platform_inertia: np.ndarray
    platform_mass: float
    com_offset: np.ndarray
    gravity: np.ndarray
    slider_mass: float


class PUS6RodClosure(NamedTuple):
    """The 6-PUS closure written as rod-length errors (``_rod_system``), for forward
    kinematics only: it registers ``system`` and nothing else."""

    model: PUS6Model


class PUS6Limits(NamedTuple):
    """The platform's physical limits (``PUS6.physical_checks``) for the compiled checks.

    d_min, d_max : slider stroke, m; rod_diameter : m; home_rods_base (6, 3) and
    home_rods_platform (6, 3) : each rod's unit direction at home, in the base frame (the
    U joints' neutral axes) and in the platform frame (the S joints'); cos_u_cone,
    cos_s_cone : cosines of the U and S joints' cone half-angles.
    """

    model: PUS6Model
    d_min: float
    d_max: float
    rod_diameter: float
    home_rods_base: np.ndarray
    home_rods_platform: np.ndarray
    cos_u_cone: float
    cos_s_cone: float


@njit(cache=True)
def _angles(x):
    return (x[3], x[4], x[5])


@njit(cache=True)
def _limb_table(model):
    """Each limb's constants as tuples, (a_i, b_i, u_i, branch_i) with a_i the slider
    origin, b_i the platform joint (platform frame) and u_i the slider axis: the limb
    kernel then takes no array, as a call takes a reference to every array it is given."""
    A, B, U, s = model.slider_origins, model.platform_joints, model.slider_axes, model.branches
    return (
        ((A[0, 0], A[0, 1], A[0, 2]), (B[0, 0], B[0, 1], B[0, 2]), (U[0, 0], U[0, 1], U[0, 2]), s[0]),
        ((A[1, 0], A[1, 1], A[1, 2]), (B[1, 0], B[1, 1], B[1, 2]), (U[1, 0], U[1, 1], U[1, 2]), s[1]),
        ((A[2, 0], A[2, 1], A[2, 2]), (B[2, 0], B[2, 1], B[2, 2]), (U[2, 0], U[2, 1], U[2, 2]), s[2]),
        ((A[3, 0], A[3, 1], A[3, 2]), (B[3, 0], B[3, 1], B[3, 2]), (U[3, 0], U[3, 1], U[3, 2]), s[3]),
        ((A[4, 0], A[4, 1], A[4, 2]), (B[4, 0], B[4, 1], B[4, 2]), (U[4, 0], U[4, 1], U[4, 2]), s[4]),
        ((A[5, 0], A[5, 1], A[5, 2]), (B[5, 0], B[5, 1], B[5, 2]), (U[5, 0], U[5, 1], U[5, 2]), s[5]),
    )


@njit(cache=True)
def _limb(limb, r, p, R):
    """The limb ``limb`` (an entry of ``_limb_table``) with rod length r, at platform
    position p (3-tuple) and rotation rows R: (q_i, rho_i, R b_i), 3-tuples; q_i is the
    root of Eq. 10 on the limb's branch.

    q_i is NaN (and so is rho_i) when the rod cannot reach the platform point.
    """
    a, bp, u, branch = limb
    b = rows_mv3(R, bp)
    v = (p[0] + b[0] - a[0], p[1] + b[1] - a[1], p[2] + b[2] - a[2])
    uv = dot3(u, v)
    disc = uv * uv - dot3(v, v) + r * r
    q = uv + branch * np.sqrt(disc) if disc >= 0.0 else np.nan
    return q, sub3(v, scale3(q, u)), b


@njit(cache=True)
def _jacobian_row(J, i, rho, b, u, a0, a1, a2):
    """Row i of dq/dx by implicit differentiation of |rho|^2 = r^2: dq = rho.dv / rho.u."""
    ru = dot3(rho, u)
    J[i, 0] = rho[0] / ru
    J[i, 1] = rho[1] / ru
    J[i, 2] = rho[2] / ru
    br = cross3(b, rho)  # rho . (a_k x b) = a_k . (b x rho)
    J[i, 3] = dot3(a0, br) / ru
    J[i, 4] = dot3(a1, br) / ru
    J[i, 5] = dot3(a2, br) / ru
    return ru


@njit(cache=True)
def _limbs(model, x):
    """Slider positions q (6,), rods rho (6, 3), R b_i (6, 3) and dq/dx (6, 6) for one pose."""
    limbs, r, p = _limb_table(model), model.rod_length, (x[0], x[1], x[2])
    ang = _angles(x)
    R = rot_rows_one(ang)
    a0, a1, a2 = euler_axes_one(ang)
    q = np.empty(6)
    rho = np.empty((6, 3))
    Rb = np.empty((6, 3))
    J = np.empty((6, 6))
    for i in range(6):
        qi, rh, b = _limb(limbs[i], r, p, R)
        q[i] = qi
        for k in range(3):
            rho[i, k] = rh[k]
            Rb[i, k] = b[k]
        if np.isnan(qi):
            J[i] = np.nan
            continue
        _jacobian_row(J, i, rh, b, limbs[i][2], a0, a1, a2)
    return q, rho, Rb, J


@njit(cache=True)
def _ik(model, X):
    Q = np.empty((X.shape[0], 6))
    limbs, r = _limb_table(model), model.rod_length
    for n in range(X.shape[0]):
        x = X[n]
        p = (x[0], x[1], x[2])
        R = rot_rows_one(_angles(x))
        for i in range(6):
            Q[n, i] = _limb(limbs[i], r, p, R)[0]
    return Q


@njit(cache=True)
def _system(model, x, q):
    """(IK(x) - q, dIK/dx) at one pose."""
    limbs, r, p = _limb_table(model), model.rod_length, (x[0], x[1], x[2])
    ang = _angles(x)
    R = rot_rows_one(ang)
    a0, a1, a2 = euler_axes_one(ang)
    f = np.empty(6)
    J = np.empty((6, 6))
    for i in range(6):
        qi, rh, b = _limb(limbs[i], r, p, R)
        f[i] = qi - q[i]
        if np.isnan(qi):
            J[i] = np.nan
            continue
        _jacobian_row(J, i, rh, b, limbs[i][2], a0, a1, a2)
    return f, J


@njit(cache=True)
def _rod_system(closure, x, q):
    """The closure written as rod-length errors, (|rho_i|^2 - r^2) / 2r in m, and its
    Jacobian. Unlike IK(x) - q it is defined at every pose, so Newton steps that leave
    the reachable set can come back; it does not know the slider branch."""
    model = closure.model
    A, Bp, U = model.slider_origins, model.platform_joints, model.slider_axes
    r = model.rod_length
    ang = _angles(x)
    R = rot_rows_one(ang)
    a0, a1, a2 = euler_axes_one(ang)
    f = np.empty(6)
    jac = np.empty((6, 6))
    for i in range(6):
        b = rows_mv3(R, (Bp[i, 0], Bp[i, 1], Bp[i, 2]))
        rho = (x[0] + b[0] - A[i, 0] - q[i] * U[i, 0], x[1] + b[1] - A[i, 1] - q[i] * U[i, 1],
               x[2] + b[2] - A[i, 2] - q[i] * U[i, 2])
        f[i] = (dot3(rho, rho) - r * r) / (2.0 * r)
        jac[i, 0] = rho[0] / r
        jac[i, 1] = rho[1] / r
        jac[i, 2] = rho[2] / r
        br = cross3(b, rho)
        jac[i, 3] = dot3(a0, br) / r
        jac[i, 4] = dot3(a1, br) / r
        jac[i, 5] = dot3(a2, br) / r
    return f, jac


@njit(cache=True)
def _jacobian(model, X):
    out = np.empty((X.shape[0], 6, 6))
    for n in range(X.shape[0]):
        out[n] = _limbs(model, X[n])[3]
    return out


@njit(cache=True)
def _screw_jacobians(model, X):
    """J_x (n, 6, 6), rows (n_i, R b_i x n_i), and the diagonal of J_q (n, 6), n_i . u_i."""
    U, r = model.slider_axes, model.rod_length
    Jx = np.empty((X.shape[0], 6, 6))
    jq = np.empty((X.shape[0], 6))
    for n in range(X.shape[0]):
        _, rho, Rb, _ = _limbs(model, X[n])
        for i in range(6):
            s = rho[i] / r
            Jx[n, i, :3] = s
            Jx[n, i, 3:] = np.cross(Rb[i], s)
            jq[n, i] = dot(s, U[i])
    return Jx, jq


@njit(cache=True)
def _dynamics(model, x, xd):
    """(M_x, h, J) of ``_dynamics_into`` in new arrays."""
    M, h, J = np.empty((6, 6)), np.empty(6), np.empty((6, 6))
    _dynamics_into(model, x, xd, M, h, J)
    return M, h, J


@njit(cache=True)
def _dynamics_into(model, x, xd, M, h, J):
    """M_x, h and J for one pose, into the caller's (6, 6), (6,), (6, 6) arrays, with
    M_x xdd + h = J^T tau: the model of Eq. 11, Eq. 12 and Eq. 13 with their sign typos
    corrected (``lt.robots.pus6``).

    Lagrange's equations of the platform in pose coordinates are T^T times its
    Newton-Euler equations in the twist W = (p', w) = T xd, T = blockdiag(I, E), about
    the reference point p: with c = R e, I_w = R I R^T and G = [[m I, -m c*],
    [m c*, I_w - m c* c*]] (the kinetic energy W^T G W / 2),

        M_x = T^T G T,   h = T^T (G Tdot xd + H - (m g, m c x g)),
        H = (m w x (w x c), w x I_w w + m c x (w x (w x c))),

    which needs no derivative of M_x. The sliders add m_s (J^T J xdd + J^T Jdot xd) and
    their weight.
    """
    Ib, e, g = model.platform_inertia, model.com_offset, model.gravity
    m, ms = model.platform_mass, model.slider_mass
    ang = _angles(x)
    R = rot_rows_one(ang)
    a0, a1, a2 = euler_axes_one(ang)
    da1_0, da2_0, da2_1 = euler_axis_derivatives_one(ang)
    v0, v1, v2 = xd[3], xd[4], xd[5]
    w = add3(add3(scale3(v0, a0), scale3(v1, a1)), scale3(v2, a2))
    # alpha = Edot thd, the part of w' that is not E thd''.
    alpha = add3(scale3(v1, scale3(v0, da1_0)), scale3(v2, add3(scale3(v0, da2_0), scale3(v1, da2_1))))
    c = rows_mv3(R, e)
    t0, t1, t2 = rows_mv3(Ib, R[0]), rows_mv3(Ib, R[1]), rows_mv3(Ib, R[2])
    i00, i01, i02 = dot3(R[0], t0), dot3(R[0], t1), dot3(R[0], t2)
    i11, i12, i22 = dot3(R[1], t1), dot3(R[1], t2), dot3(R[2], t2)
    Iw = ((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))
    for r in range(6):
        for k in range(6):
            M[r, k] = 0.0
    # Velocity of the centre of mass p' - c* E thd: the coupling block -m c* a_k = m a_k x c.
    ca0, ca1, ca2 = cross3(c, a0), cross3(c, a1), cross3(c, a2)
    for r in range(3):
        M[r, r] = m
        M[r, 3] = M[3, r] = -m * ca0[r]
        M[r, 4] = M[4, r] = -m * ca1[r]
        M[r, 5] = M[5, r] = -m * ca2[r]
    Ia0, Ia1, Ia2 = rows_mv3(Iw, a0), rows_mv3(Iw, a1), rows_mv3(Iw, a2)
    M[3, 3] = m * dot3(ca0, ca0) + dot3(a0, Ia0)
    M[3, 4] = M[4, 3] = m * dot3(ca0, ca1) + dot3(a0, Ia1)
    M[3, 5] = M[5, 3] = m * dot3(ca0, ca2) + dot3(a0, Ia2)
    M[4, 4] = m * dot3(ca1, ca1) + dot3(a1, Ia1)
    M[4, 5] = M[5, 4] = m * dot3(ca1, ca2) + dot3(a1, Ia2)
    M[5, 5] = m * dot3(ca2, ca2) + dot3(a2, Ia2)
    # Acceleration of the centre of mass minus p'' and minus g; force and moment about p.
    acc = sub3(add3(cross3(alpha, c), cross3(w, cross3(w, c))), (g[0], g[1], g[2]))
    moment = add3(add3(rows_mv3(Iw, alpha), cross3(w, rows_mv3(Iw, w))), scale3(m, cross3(c, acc)))
    h[0], h[1], h[2] = m * acc[0], m * acc[1], m * acc[2]
    h[3], h[4], h[5] = dot3(a0, moment), dot3(a1, moment), dot3(a2, moment)
    pd = (xd[0], xd[1], xd[2])
    limbs, rod, p = _limb_table(model), model.rod_length, (x[0], x[1], x[2])
    for i in range(6):
        qi, rho, b = _limb(limbs[i], rod, p, R)
        u = limbs[i][2]
        if np.isnan(qi):
            J[i] = np.nan
            if ms > 0.0:
                h[:] = np.nan
            continue
        ru = _jacobian_row(J, i, rho, b, u, a0, a1, a2)
        if ms > 0.0:
            # T_s = m_s |J xd|^2 / 2 gives m_s J^T (J xdd + Jdot xd); Jdot xd from
            # differentiating rho.(v' - qdot u) = 0 once more.
            qd = 0.0
            for k in range(6):
                qd += J[i, k] * xd[k]
            wb = cross3(w, b)
            rhod = sub3(add3(pd, wb), scale3(qd, u))
            quad = add3(cross3(alpha, b), cross3(w, wb))
            bias = (dot3(rho, quad) + dot3(rhod, rhod)) / ru - dot3(g, u)
            for k in range(6):
                h[k] += ms * J[i, k] * bias
    if ms > 0.0:
        for k in range(6):
            for j in range(k, 6):
                acc_kj = 0.0
                for i in range(6):
                    acc_kj += J[i, k] * J[i, j]
                M[k, j] += ms * acc_kj
                if j != k:
                    M[j, k] += ms * acc_kj


@njit(cache=True)
def _potential(model, X):
    e, g = model.com_offset, model.gravity
    m, ms = model.platform_mass, model.slider_mass
    A, U = model.slider_origins, model.slider_axes
    out = np.empty(X.shape[0])
    for n in range(X.shape[0]):
        out[n] = -m * dot(g, X[n, :3] + mv(rot_one(X[n, 3:]), e))
        if ms > 0.0:
            q = _limbs(model, X[n])[0]
            for i in range(6):
                out[n] -= ms * dot(g, A[i] + q[i] * U[i])
    return out


@njit(cache=True)
def _base_force(model, t, x, J, a):
    """Q = -(d r_com / dx)^T m a for a base accelerating by a (m/s^2), r_com = p + R e,
    plus -J^T (m_s u_i . a) for the sliders."""
    Q = np.zeros(6)
    m = model.platform_mass
    me = m * model.com_offset
    for i in range(3):
        Q[i] = -m * a[i]
    ms = model.slider_mass
    if ms > 0.0:
        U = model.slider_axes
        f = np.empty(U.shape[0])
        for i in range(U.shape[0]):
            f[i] = -ms * (U[i, 0] * a[0] + U[i, 1] * a[1] + U[i, 2] * a[2])
        Q += mv(J.T, f)
    kernels.add_moment_base_force(Q, x, me, a)
    return Q


@njit(cache=True)
def _measure(model, q, x0, q0, jac0, tol, max_iter):
    """Newton-Raphson on IK(x) - q; if that fails, on the rod-length closure from the same
    start and then polished on IK(x) - q: the forward kinematics of ``PUS6`` and of the
    loop's sensor (``lt.robots.kernels.measure``)."""
    x, it, res, status, jac, qx = kernels.newton_from(model, q, x0, q0, jac0, tol, max_iter)
    if status == kernels.CONVERGED:
        return x, it, res, status, jac, qx
    x1, it1, _, _, _ = kernels.newton_one(PUS6RodClosure(model), q, x0, tol, max_iter)
    q1, jac1 = _system(model, x1, np.zeros(q.shape[0]))
    x2, it2, res2, status2, jac2, qx2 = kernels.newton_from(model, q, x1, q1, jac1, tol, max_iter)
    if status2 != kernels.CONVERGED:
        return x, it, res, status, jac, qx
    return x2, it + it1 + it2, res2, status2, jac2, qx2


@njit(cache=True)
def _physical(limits, x):
    """Pass flags of (joint_cones, rod_clearance, stroke) at pose x (``PUS6``'s checks 3, 2, 1).

    All three fail where a rod cannot reach its platform joint. Joint cones: each rod
    within its cones about its home direction at the U joint (base frame) and at the S
    joint (platform frame). Rod clearance: every pair of rod axes U_i S_i more than a rod
    diameter apart. Stroke: every slider in [d_min, d_max].
    """
    model = limits.model
    A, U = model.slider_origins, model.slider_axes
    limbs, r, p = _limb_table(model), model.rod_length, (x[0], x[1], x[2])
    R = rot_rows_one(_angles(x))
    out = np.zeros(3, dtype=np.bool_)
    joints = np.empty((6, 3))
    tips = np.empty((6, 3))
    stroke = True
    cones = True
    nu, ns = limits.home_rods_base, limits.home_rods_platform
    for i in range(6):
        q, rho, b = _limb(limbs[i], r, p, R)
        if np.isnan(q):
            return out
        stroke = stroke and limits.d_min <= q <= limits.d_max
        for k in range(3):
            joints[i, k] = A[i, k] + q * U[i, k]
            tips[i, k] = x[k] + b[k]
        n = scale3(1.0 / model.rod_length, rho)
        ns_base = rows_mv3(R, (ns[i, 0], ns[i, 1], ns[i, 2]))
        cones = (cones and dot3(n, (nu[i, 0], nu[i, 1], nu[i, 2])) >= limits.cos_u_cone
                 and dot3(n, ns_base) >= limits.cos_s_cone)
    clear = True
    for i in range(6):
        for j in range(i + 1, 6):
            clear = clear and segments_farther_than(
                (joints[i, 0], joints[i, 1], joints[i, 2]), (tips[i, 0], tips[i, 1], tips[i, 2]),
                (joints[j, 0], joints[j, 1], joints[j, 2]), (tips[j, 0], tips[j, 1], tips[j, 2]), limits.rod_diameter)
    out[0], out[1], out[2] = cones, clear, stroke
    return out


kernels.register(PUS6Limits, physical=_physical)
kernels.register(PUS6Model, ik=_ik, system=_system, jacobian=_jacobian, dynamics=_dynamics,
                 dynamics_into=_dynamics_into, potential=_potential, base_force=_base_force, measure=_measure)
kernels.register(PUS6RodClosure, system=_rod_system)
