"""Where the laser beam points, and the Euler angles that put it on the SMR (section 2).

The beam leaves the tracker centre ``origin`` (world frame, m) along a direction fixed in
the platform, ``beam_axis``; in the world it is R(x) @ beam_axis with
R = Rx(omega) Ry(phi) Rz(psi) (paper Eq. 2). Our reading (PAPER_NOTES, "Tasks and
disturbance") is the in-plane axis e_x: then R e_x = (cos phi cos psi, ...), phi tilts the
beam up and down, psi swings it sideways and omega is a free roll, held at 0.01 by the
tasks. Along the platform normal e_z the beam would not depend on psi at all.

For the 6-PUS the beam origin moves with the platform: origin = tracker base + platform
position (``beam_origin``).

Pointing with omega held has a closed form for any beam axis a (not parallel to the
platform normal). With v = Rx(omega)^T u, u the unit direction to the target,
Ry(phi) Rz(psi) a = v gives

    rho sin(psi + alpha) = v_y,        rho = |(a_x, a_y)|, alpha = atan2(a_y, a_x),
    phi = atan2(a_z, w_x) - atan2(v_z, v_x),   w_x = rho cos(psi + alpha),

with two branches psi + alpha = asin(v_y / rho) or pi - asin(v_y / rho), each defined up
to 2 pi. The branch is chosen by continuity with a previous solution when one is given.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lt.rotations import rot_rows_one, rotation_matrix

__all__ = [
    "E_X",
    "E_Z",
    "beam_direction",
    "beam_origin",
    "split_pose",
    "pointing_angles",
    "pointing_angles_path",
    "pointing_rates",
    "miss_distance",
    "miss_distance_pose",
]

E_X = (1.0, 0.0, 0.0)
E_Z = (0.0, 0.0, 1.0)
_TWO_PI = 2.0 * math.pi


def _axis(beam_axis) -> np.ndarray:
    a = np.asarray(beam_axis, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"beam_axis must be a finite 3-vector, got {beam_axis!r}")
    n = np.linalg.norm(a)
    if n == 0:
        raise ValueError("beam_axis must not be zero")
    return a / n


def _vec3(v, key: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.shape[-1:] != (3,):
        raise ValueError(f"{key} must have shape (..., 3), got {v.shape}")
    return v


def beam_direction(angles, beam_axis=E_X) -> np.ndarray:
    """Unit beam direction R(angles) @ beam_axis in the world frame.

    Parameters
    ----------
    angles : array-like of shape (..., 3)
        (omega, phi, psi) in rad (Eq. 2).
    beam_axis : array-like of shape (3,)
        Beam direction in the platform frame (normalised here); default e_x.

    Returns
    -------
    ndarray of shape (..., 3)
    """
    return rotation_matrix(angles) @ _axis(beam_axis)


def beam_origin(tracker_base, platform_position) -> np.ndarray:
    """6-PUS beam origin: tracker base (world, m) + platform position, shape (..., 3), m."""
    return _vec3(tracker_base, "tracker_base") + _vec3(platform_position, "platform_position")


def split_pose(pose):
    """Split a pose into (position (..., 3) m, angles (..., 3) rad).

    A 6-PUS pose is (x, y, z, omega, phi, psi); a 3-SPS-1S pose (omega, phi, psi) has
    zero position.
    """
    pose = np.asarray(pose, dtype=float)
    if pose.shape[-1] == 6:
        return pose[..., :3], pose[..., 3:]
    if pose.shape[-1] == 3:
        return np.zeros_like(pose), pose
    raise ValueError(f"pose must have shape (..., 3) or (..., 6), got {pose.shape}")


def _branches(target, origin, omega, a):
    """Both pointing solutions, each of shape (..., 2) holding (phi, psi)."""
    d = _vec3(target, "target") - _vec3(origin, "origin")
    r = np.linalg.norm(d, axis=-1)
    if np.any(r == 0):
        raise ValueError("target coincides with the beam origin: the direction is undefined")
    u = d / r[..., None]
    om = np.asarray(omega, dtype=float)
    co, so = np.cos(om), np.sin(om)
    # v = Rx(omega)^T u
    vx = u[..., 0]
    vy = co * u[..., 1] + so * u[..., 2]
    vz = -so * u[..., 1] + co * u[..., 2]
    rho = math.hypot(a[0], a[1])
    if rho < 1e-12:
        raise ValueError(
            "beam_axis is the platform normal: with omega held the beam cannot be steered"
        )
    ratio = vy / rho
    if np.any(np.abs(ratio) > 1.0 + 1e-12):
        raise ValueError("target is out of reach of the beam with this roll omega and beam_axis")
    s = np.arcsin(np.clip(ratio, -1.0, 1.0))
    alpha = math.atan2(a[1], a[0])
    out = []
    for psi in (s - alpha, math.pi - s - alpha):
        wx = rho * np.cos(psi + alpha)
        phi = np.arctan2(a[2], wx) - np.arctan2(vz, vx)
        out.append(np.stack([phi, psi], -1))
    return out


def _wrap(x):
    return (np.asarray(x) + math.pi) % _TWO_PI - math.pi


def _nearest(candidates, previous):
    """Shift each candidate by multiples of 2 pi towards ``previous``; pick the closest."""
    best, best_d = None, None
    for c in candidates:
        c = c + _TWO_PI * np.round((previous - c) / _TWO_PI)
        dist = np.sum((c - previous) ** 2, axis=-1)
        if best is None:
            best, best_d = c, dist
        else:
            take = dist < best_d
            best = np.where(take[..., None], c, best)
            best_d = np.where(take, dist, best_d)
    return best


def pointing_angles(target, origin, omega=0.0, beam_axis=E_X, previous=None) -> np.ndarray:
    """Euler angles (omega, phi, psi) that point the beam at ``target`` with roll held.

    Parameters
    ----------
    target : array-like of shape (..., 3)
        SMR position, world frame, m.
    origin : array-like of shape (..., 3)
        Beam origin, world frame, m (broadcast against ``target``).
    omega : float or array-like of shape (...,)
        Held roll in rad.
    beam_axis : array-like of shape (3,)
        Beam direction in the platform frame; default e_x. Must not be the platform normal.
    previous : array-like of shape (..., 3), optional
        A previous solution; the branch and the 2 pi shifts nearest to it are returned.
        Without it, the branch with psi + alpha in [-pi/2, pi/2], both angles wrapped to
        [-pi, pi).

    Returns
    -------
    ndarray of shape (..., 3)
        (omega, phi, psi) in rad, with R(omega, phi, psi) @ beam_axis along target - origin.

    Raises
    ------
    ValueError
        If the target coincides with the origin, or no (phi, psi) reaches it.
    """
    a = _axis(beam_axis)
    b1, b2 = _branches(target, origin, omega, a)
    if previous is None:
        sol = _wrap(b1)
    else:
        prev = _vec3(previous, "previous")
        sol = _nearest((b1, b2), np.broadcast_to(prev[..., 1:], b1.shape))
    om = np.broadcast_to(np.asarray(omega, dtype=float), sol.shape[:-1])
    return np.concatenate([om[..., None], sol], -1)


def pointing_angles_path(targets, origin, omega=0.0, beam_axis=E_X, initial=None) -> np.ndarray:
    """Pointing angles along a path, each sample continuous with the one before.

    Parameters
    ----------
    targets : array-like of shape (n, 3)
        SMR positions in time order, m.
    origin : array-like of shape (3,) or (n, 3)
        Beam origin(s), m.
    omega : float or array-like of shape (n,)
        Held roll, rad.
    beam_axis : array-like of shape (3,)
    initial : array-like of shape (3,), optional
        The solution the first sample must be nearest to (branch hint); default as in
        ``pointing_angles`` without ``previous``.

    Returns
    -------
    ndarray of shape (n, 3)
        (omega, phi, psi) in rad.
    """
    targets = _vec3(targets, "targets")
    if targets.ndim != 2:
        raise ValueError(f"targets must have shape (n, 3), got {targets.shape}")
    a = _axis(beam_axis)
    b1, b2 = _branches(targets, origin, omega, a)
    n = targets.shape[0]
    out = np.empty((n, 2))
    prev = _wrap(b1[0]) if initial is None else np.asarray(initial, dtype=float)[1:]
    p0, p1 = float(prev[0]), float(prev[1])
    c1, c2 = b1.tolist(), b2.tolist()
    for k in range(n):
        best = None
        for phi, psi in (c1[k], c2[k]):
            phi += _TWO_PI * round((p0 - phi) / _TWO_PI)
            psi += _TWO_PI * round((p1 - psi) / _TWO_PI)
            dist = (phi - p0) ** 2 + (psi - p1) ** 2
            if best is None or dist < best[0]:
                best = (dist, phi, psi)
        p0, p1 = best[1], best[2]
        out[k] = (p0, p1)
    om = np.broadcast_to(np.asarray(omega, dtype=float), (n,))
    return np.concatenate([om[:, None], out], -1)


def _elementary(angle, kind):
    """Rotation about one axis and its first two derivatives, each shape (..., 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)

    def m(rows):
        return np.stack([np.stack(r, -1) for r in rows], -2)

    if kind == "y":
        return (
            m([[c, z, s], [z, o, z], [-s, z, c]]),
            m([[-s, z, c], [z, z, z], [-c, z, -s]]),
            m([[-c, z, -s], [z, z, z], [s, z, -c]]),
        )
    if kind == "z":
        return (
            m([[c, -s, z], [s, c, z], [z, z, o]]),
            m([[-s, -c, z], [c, -s, z], [z, z, z]]),
            m([[-c, s, z], [-s, -c, z], [z, z, z]]),
        )
    return (m([[o, z, z], [z, c, -s], [z, s, c]]),)


def pointing_rates(
    angles,
    target,
    target_velocity,
    target_acceleration,
    origin,
    beam_axis=E_X,
    origin_velocity=None,
    origin_acceleration=None,
):
    """Time derivatives of the pointing angles for a moving target, omega held constant.

    The beam direction b(phi, psi) = R a must equal u = d / |d|, d = target - origin, at
    all times, so J [phidot, psidot] = udot and J [phiddot, psiddot] = uddot - H(xdot, xdot),
    with J = [dR/dphi a, dR/dpsi a] (3 x 2) and H the second derivatives of R a. The
    3 x 2 systems are consistent and solved through their normal equations (exact).

    Parameters
    ----------
    angles : array-like of shape (..., 3)
        A pointing solution (omega, phi, psi), rad, e.g. from ``pointing_angles``.
    target, target_velocity, target_acceleration : array-like of shape (..., 3)
        SMR position (m), velocity (m/s) and acceleration (m/s^2).
    origin : array-like of shape (..., 3)
        Beam origin, m.
    beam_axis : array-like of shape (3,)
    origin_velocity, origin_acceleration : array-like of shape (..., 3), optional
        For a moving origin (6-PUS); default zero.

    Returns
    -------
    xdot, xddot : ndarray of shape (..., 3)
        (0, phidot, psidot) in rad/s and (0, phiddot, psiddot) in rad/s^2. NaN where J
        loses rank (the beam along Rx(omega) e_y for a = e_x).
    """
    a = _axis(beam_axis)
    x = _vec3(angles, "angles")
    d = _vec3(target, "target") - _vec3(origin, "origin")
    dd = _vec3(target_velocity, "target_velocity")
    ddd = _vec3(target_acceleration, "target_acceleration")
    if origin_velocity is not None:
        dd = dd - _vec3(origin_velocity, "origin_velocity")
    if origin_acceleration is not None:
        ddd = ddd - _vec3(origin_acceleration, "origin_acceleration")
    shape = np.broadcast_shapes(x.shape, d.shape, dd.shape, ddd.shape)
    x, d, dd, ddd = (np.broadcast_to(v, shape) for v in (x, d, dd, ddd))
    r = np.linalg.norm(d, axis=-1, keepdims=True)
    if np.any(r == 0):
        raise ValueError("target coincides with the beam origin: the direction is undefined")
    u = d / r
    rd = np.sum(u * dd, -1, keepdims=True)
    ud = (dd - u * rd) / r
    rdd = np.sum(ud * dd, -1, keepdims=True) + np.sum(u * ddd, -1, keepdims=True)
    udd = (ddd - 2.0 * ud * rd - u * rdd) / r

    (rx,) = _elementary(x[..., 0], "x")
    ry, ry1, ry2 = _elementary(x[..., 1], "y")
    rz, rz1, rz2 = _elementary(x[..., 2], "z")

    def col(A, B, C):
        return A @ B @ C @ a

    j_phi, j_psi = col(rx, ry1, rz), col(rx, ry, rz1)
    h_pp, h_ps, h_ss = col(rx, ry2, rz), col(rx, ry1, rz1), col(rx, ry, rz2)
    g11 = np.sum(j_phi * j_phi, -1)
    g12 = np.sum(j_phi * j_psi, -1)
    g22 = np.sum(j_psi * j_psi, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = g11 * g22 - g12**2
        det = np.where(det > 1e-14 * np.maximum(g11 * g22, 1e-300), det, np.nan)

        def solve(rhs):
            b1, b2 = np.sum(j_phi * rhs, -1), np.sum(j_psi * rhs, -1)
            return (g22 * b1 - g12 * b2) / det, (g11 * b2 - g12 * b1) / det

        phid, psid = solve(ud)
        hv = (
            h_pp * (phid**2)[..., None]
            + 2.0 * h_ps * (phid * psid)[..., None]
            + h_ss * (psid**2)[..., None]
        )
        phidd, psidd = solve(udd - hv)
    z = np.zeros_like(phid)
    return np.stack([z, phid, psid], -1), np.stack([z, phidd, psidd], -1)


def miss_distance(angles, origin, target, beam_axis=E_X) -> np.ndarray:
    """Distance from the SMR to the beam ray, in m.

    Parameters
    ----------
    angles : array-like of shape (..., 3)
        (omega, phi, psi), rad.
    origin, target : array-like of shape (..., 3)
        Beam origin and SMR position, world frame, m (broadcast).
    beam_axis : array-like of shape (3,)

    Returns
    -------
    ndarray of shape (...,)
        Perpendicular distance to the ray; when the target is behind the beam (negative
        projection), the distance to the origin, since a ray has no backward half.
    """
    parts = (_vec3(angles, "angles"), _vec3(origin, "origin"), _vec3(target, "target"))
    shape = np.broadcast_shapes(*(v.shape for v in parts))
    # Own, writeable copies: the kernel is typed for plain arrays, not broadcast views.
    flat = [np.array(np.broadcast_to(v, shape).reshape(-1, 3)) for v in parts]
    return _miss_batch(*flat, _axis(beam_axis)).reshape(shape[:-1])


@njit(cache=True)
def _miss_batch(angles, origin, target, a):
    """``miss_distance`` of (n, 3) rows: the beam R(angles) a, its projection and the
    perpendicular, each sum in the order numpy's row sums take it."""
    out = np.empty(angles.shape[0])
    for n in range(angles.shape[0]):
        R = rot_rows_one(angles[n])
        b0 = R[0][0] * a[0] + R[0][1] * a[1] + R[0][2] * a[2]
        b1 = R[1][0] * a[0] + R[1][1] * a[1] + R[1][2] * a[2]
        b2 = R[2][0] * a[0] + R[2][1] * a[1] + R[2][2] * a[2]
        d0 = target[n, 0] - origin[n, 0]
        d1 = target[n, 1] - origin[n, 1]
        d2 = target[n, 2] - origin[n, 2]
        s = d0 * b0 + d1 * b1 + d2 * b2
        if s >= 0:
            p0, p1, p2 = d0 - s * b0, d1 - s * b1, d2 - s * b2
            out[n] = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        else:
            out[n] = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    return out


def miss_distance_pose(pose, tracker_base, target, beam_axis=E_X) -> np.ndarray:
    """``miss_distance`` for a robot pose: (..., 3) Euler angles or (..., 6) 6-PUS pose.

    The beam origin is ``tracker_base`` (world, m) plus the pose's position part.
    """
    position, angles = split_pose(pose)
    return miss_distance(angles, beam_origin(tracker_base, position), target, beam_axis)
