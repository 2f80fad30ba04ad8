"""Rotations in the paper's Euler convention and their derivatives.

The orientation x = (omega, phi, psi), in rad, gives R = Rx(omega) @ Ry(phi) @ Rz(psi)
(paper Eq. 2, with the printed (2, 2) typo corrected). Euler-angle rates are not the
angular velocity: in the base frame w = E(x) @ xdot with
E = [e_x, Rx(omega) e_y, Rx(omega) Ry(phi) e_z]; det E = cos(phi).

The single-pose functions are compiled with numba so that the robot kernels can call
them; the public batch functions accept any leading shape.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "add3",
    "all_finite",
    "cross3",
    "dot",
    "dot3",
    "euler_axes_one",
    "euler_axis_derivatives_one",
    "euler_rate_derivatives_one",
    "euler_rate_matrix",
    "euler_rate_one",
    "insertion_sort",
    "mm",
    "mtm",
    "mtv_sub",
    "mv",
    "put_row",
    "rot_derivatives_one",
    "rot_one",
    "rot_rows_one",
    "rotation_matrix",
    "rows_mv3",
    "scale3",
    "skew",
    "solve_in_place",
    "solve_small",
    "condition_number",
    "condition_number_into",
    "copy_into",
    "eigenvalues_in_place",
    "mv_into",
    "sub3",
    "symmetric_eigenvalues",
]


@njit(cache=True)
def put_row(A, k, v):
    """A[k] = v, element by element: a row assignment compiles numba's shape check with
    its string-formatting error path, seconds of compile time in every kernel that has one."""
    for i in range(v.shape[0]):
        A[k, i] = v[i]


@njit(cache=True)
def copy_into(A, out):
    """out[:, :] = A for small matrices of one shape, element by element."""
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i, j] = A[i, j]


@njit(cache=True)
def all_finite(a):
    """Whether every entry of the array a is finite, without the temporary of np.isfinite.

    Without a branch per entry: v * 0 is 0 for a finite v and NaN for an infinite or NaN
    one, so the sum is 0 exactly when every entry is finite.
    """
    s = 0.0
    for v in a.flat:
        s += v * 0.0
    return s == 0.0


@njit(cache=True)
def insertion_sort(values, n):
    """Sort values[:n] in place, ascending: for the few entries of a small kernel, where
    it is faster than ``ndarray.sort``."""
    for i in range(1, n):
        key = values[i]
        j = i - 1
        while j >= 0 and values[j] > key:
            values[j + 1] = values[j]
            j -= 1
        values[j + 1] = key


@njit(cache=True)
def mtv_sub(A, v, h, out):
    """out = A.T @ v - h for a small matrix A and vectors v, h; 3 x 3 and 6 x 6 compiled
    for their size (as in ``solve_in_place``)."""
    if A.shape[0] == 3 and A.shape[1] == 3:
        _mtv_sub(A, v, h, out, 3, 3)
    elif A.shape[0] == 6 and A.shape[1] == 6:
        _mtv_sub(A, v, h, out, 6, 6)
    else:
        _mtv_sub(A, v, h, out, A.shape[1], A.shape[0])


@njit(cache=True, inline="always")
def _mtv_sub(A, v, h, out, n, m):
    for i in range(n):
        acc = 0.0
        for l in range(m):
            acc += A[l, i] * v[l]
        out[i] = acc - h[i]


@njit(cache=True)
def dot(a, b):
    """a . b for small vectors, as a loop (see ``mm``)."""
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit(cache=True)
def mm(A, B):
    """A @ B for small matrices, as loops: numba's ``@`` goes through BLAS, whose call
    overhead dominates at 3x3 and 6x6."""
    n, k, m = A.shape[0], A.shape[1], B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for l in range(k):
                acc += A[i, l] * B[l, j]
            out[i, j] = acc
    return out


@njit(cache=True)
def mtm(A, B):
    """A.T @ B for small matrices."""
    out = np.zeros((A.shape[1], B.shape[1]))
    mtm_into(A, B, out)
    return out


@njit(cache=True)
def mtm_into(A, B, out):
    """out = A.T @ B (out (A.shape[1], B.shape[1])); 6 x 6 products compiled for their
    size (as in ``solve_in_place``)."""
    if A.shape[0] == 6 and A.shape[1] == 6 and B.shape[1] == 6:
        _mtm(A, B, out, 6, 6, 6)
    else:
        _mtm(A, B, out, A.shape[1], A.shape[0], B.shape[1])


@njit(cache=True, inline="always")
def _mtm(A, B, out, n, k, m):
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for l in range(k):
                acc += A[l, i] * B[l, j]
            out[i, j] = acc


@njit(cache=True)
def mv(A, v):
    """A @ v for a small matrix and vector."""
    out = np.zeros(A.shape[0])
    mv_into(A, v, out)
    return out


@njit(cache=True)
def mv_into(A, v, out):
    """out = A @ v (out (A.shape[0],), not v)."""
    for i in range(A.shape[0]):
        acc = 0.0
        for l in range(A.shape[1]):
            acc += A[i, l] * v[l]
        out[i] = acc


@njit(cache=True)
def rot_one(x):
    """R(x) for one Euler triple x of shape (3,); Eq. 2."""
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    cc, sc = np.cos(x[2]), np.sin(x[2])
    R = np.empty((3, 3))
    R[0, 0] = cb * cc
    R[0, 1] = -cb * sc
    R[0, 2] = sb
    R[1, 0] = ca * sc + sa * sb * cc
    R[1, 1] = ca * cc - sa * sb * sc
    R[1, 2] = -sa * cb
    R[2, 0] = sa * sc - ca * sb * cc
    R[2, 1] = sa * cc + ca * sb * sc
    R[2, 2] = ca * cb
    return R


@njit(cache=True)
def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@njit(cache=True)
def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@njit(cache=True)
def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@njit(cache=True)
def _drx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[0.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]])


@njit(cache=True)
def _dry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])


@njit(cache=True)
def _drz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


@njit(cache=True)
def rot_derivatives_one(x):
    """dR/dx_k for one Euler triple; shape (3, 3, 3), first axis k."""
    rx, ry, rz = _rx(x[0]), _ry(x[1]), _rz(x[2])
    out = np.empty((3, 3, 3))
    out[0] = mm(mm(_drx(x[0]), ry), rz)
    out[1] = mm(mm(rx, _dry(x[1])), rz)
    out[2] = mm(mm(rx, ry), _drz(x[2]))
    return out


@njit(cache=True)
def euler_rate_one(x):
    """E(x), shape (3, 3), with w = E @ xdot in the base frame."""
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    return np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])


@njit(cache=True)
def euler_rate_derivatives_one(x):
    """dE/dx_k, shape (3, 3, 3), first axis k (E does not depend on psi)."""
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    out = np.zeros((3, 3, 3))
    out[0, 1, 1] = -sa
    out[0, 1, 2] = -ca * cb
    out[0, 2, 1] = ca
    out[0, 2, 2] = -sa * cb
    out[1, 0, 2] = cb
    out[1, 1, 2] = sa * sb
    out[1, 2, 2] = -ca * sb
    return out


@njit(cache=True)
def skew_one(v):
    """The matrix v* with v* @ a = v x a (paper Eq. 13, signs corrected)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@njit(cache=True)
def _rotation_batch(X):
    out = np.empty((X.shape[0], 3, 3))
    for n in range(X.shape[0]):
        r = rot_one(X[n])
        for i in range(3):
            for j in range(3):
                out[n, i, j] = r[i, j]
    return out


@njit(cache=True)
def _euler_rate_batch(X):
    out = np.empty((X.shape[0], 3, 3))
    for n in range(X.shape[0]):
        r = euler_rate_one(X[n])
        for i in range(3):
            for j in range(3):
                out[n, i, j] = r[i, j]
    return out


# -- allocation-free 3-vector algebra ------------------------------------------------------
# Vectors are 3-tuples and matrices 3-tuples of rows: numba keeps them in registers, where
# every small ndarray would be a heap allocation (tens of ns each, in kernels called at
# several kHz from the compiled closed loop).


@njit(cache=True)
def dot3(a, b):
    """a . b for 3-tuples (or any indexable of length 3)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def cross3(a, b):
    """a x b as a 3-tuple."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def add3(a, b):
    """a + b as a 3-tuple."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True)
def sub3(a, b):
    """a - b as a 3-tuple."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True)
def scale3(s, a):
    """s a for a scalar s and a 3-tuple a."""
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True)
def rows_mv3(M, v):
    """M v for M given as three rows (tuples or a (3, 3) array) and a 3-vector v."""
    return (dot3(M[0], v), dot3(M[1], v), dot3(M[2], v))


@njit(cache=True)
def rot_rows_one(x):
    """R(x) of Eq. 2 as three row tuples (the entries of ``rot_one``)."""
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    cc, sc = np.cos(x[2]), np.sin(x[2])
    return (
        (cb * cc, -cb * sc, sb),
        (ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb),
        (sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb),
    )


@njit(cache=True)
def euler_axes_one(x):
    """The columns a_0, a_1, a_2 of E(x) as 3-tuples: w = sum_k a_k xdot_k.

    They are also the rotation's derivatives, dR/dx_k = a_k* R, so that
    d(R b)/dx_k = a_k x (R b).
    """
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    return (1.0, 0.0, 0.0), (0.0, ca, sa), (sb, -sa * cb, ca * cb)


@njit(cache=True)
def euler_axis_derivatives_one(x):
    """The nonzero partial derivatives of E's columns: (da_1/domega, da_2/domega, da_2/dphi).

    a_0 is constant and no column depends on psi (``euler_rate_derivatives_one`` as vectors).
    """
    ca, sa = np.cos(x[0]), np.sin(x[0])
    cb, sb = np.cos(x[1]), np.sin(x[1])
    return (0.0, -sa, ca), (0.0, -ca * cb, -sa * cb), (cb, sa * sb, -ca * sb)


def _batch(kernel, angles):
    a = np.asarray(angles, dtype=float)
    if a.shape[-1:] != (3,):
        raise ValueError(f"Euler angles must have shape (..., 3), got {a.shape}")
    flat = np.ascontiguousarray(a.reshape(-1, 3))
    return kernel(flat).reshape(a.shape[:-1] + (3, 3))


def rotation_matrix(angles):
    """R = Rx(omega) Ry(phi) Rz(psi) (Eq. 2) for angles of shape (..., 3) in rad."""
    return _batch(_rotation_batch, angles)


def euler_rate_matrix(angles):
    """E(x) of shape (..., 3, 3) with w = E @ xdot (rad/s) for angles (..., 3)."""
    return _batch(_euler_rate_batch, angles)


def skew(v):
    """Skew matrices of shape (..., 3, 3) with skew(v) @ a = cross(v, a)."""
    v = np.asarray(v, dtype=float)
    if v.shape[-1:] != (3,):
        raise ValueError(f"vectors must have shape (..., 3), got {v.shape}")
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


@njit(cache=True)
def solve_small(A, b):
    """Solve A x = b for a small square A by Gaussian elimination with partial pivoting.

    Returns (x, pivot_ratio): the smallest over the largest absolute pivot, 0 for an
    exactly singular A (x is then NaN). LAPACK's call overhead dominates at 3x3 and 6x6,
    and numba's ``np.linalg.solve`` raises on a singular matrix inside compiled code.
    """
    x = b.copy()
    return x, solve_in_place(A.copy(), x)


@njit(cache=True)
def solve_in_place(a, x):
    """``solve_small`` on arrays the caller gives up: a (n, n) is overwritten by its
    elimination (its entries below the diagonal are left as they are) and x (n,) by the
    solution (NaN for an exactly singular a); returns the pivot ratio. For a matrix and
    a vector just computed, it saves their copies.

    The 3 x 3 and 6 x 6 systems of the robots get the elimination compiled for their
    size, whose loops the compiler unrolls: the same operations in the same order, so
    the same bits, in two thirds of the time.
    """
    n = a.shape[0]
    if n == 3:
        return _eliminate(a, x, 3)
    if n == 6:
        return _eliminate(a, x, 6)
    return _eliminate(a, x, n)


@njit(cache=True, inline="always")
def _eliminate(a, x, n):
    """Gaussian elimination with partial pivoting of ``solve_in_place``; inlined where it
    is called, so that a literal n is a constant of the compiled loops."""
    p_min, p_max = np.inf, 0.0
    for k in range(n):
        piv = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best, piv = abs(a[i, k]), i
        if piv != k:
            # Columns before k are no longer read: only the rest of the rows is swapped.
            for j in range(k, n):
                a[k, j], a[piv, j] = a[piv, j], a[k, j]
            x[k], x[piv] = x[piv], x[k]
        p_min = min(p_min, best)
        p_max = max(p_max, best)
        if best == 0.0:
            x[:] = np.nan
            return 0.0
        for i in range(k + 1, n):
            f = a[i, k] / a[k, k]
            if f != 0.0:
                # Column k below the pivot is not read again, so it is not updated.
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        acc = x[k]
        for j in range(k + 1, n):
            acc -= a[k, j] * x[j]
        x[k] = acc / a[k, k]
    return p_min / p_max if p_max > 0 else 0.0


@njit(cache=True)
def symmetric_eigenvalues(A):
    """Eigenvalues of a small symmetric matrix, ascending: Householder reduction to
    tridiagonal form, then the implicit QL iteration (Golub and Van Loan, Sec. 8.3).

    The eigenvalues of LAPACK's ``syev`` family to rounding, without its call and
    workspace overhead, which dominate at 3x3 and 6x6. Only the lower triangle is read.
    Returns NaN everywhere if the iteration does not converge.
    """
    n = A.shape[0]
    d = np.empty(n)
    eigenvalues_in_place(A.copy(), d, np.empty(n))
    insertion_sort(d, n)
    return d


@njit(cache=True)
def eigenvalues_in_place(a, d, e):
    """``symmetric_eigenvalues`` of a (n, n) into d (n,), unsorted, with a overwritten and
    e (n,) as scratch: for a caller that keeps the arrays."""
    n = a.shape[0]
    e[0] = 0.0
    for i in range(n - 1, 0, -1):
        l = i - 1
        h = 0.0
        if l > 0:
            scale = 0.0
            for k in range(l + 1):
                scale += abs(a[i, k])
            if scale == 0.0:
                e[i] = a[i, l]
            else:
                for k in range(l + 1):
                    a[i, k] /= scale
                    h += a[i, k] * a[i, k]
                f = a[i, l]
                g = -np.sqrt(h) if f >= 0.0 else np.sqrt(h)
                e[i] = scale * g
                h -= f * g
                a[i, l] = f - g
                f = 0.0
                for j in range(l + 1):
                    g = 0.0
                    for k in range(j + 1):
                        g += a[j, k] * a[i, k]
                    for k in range(j + 1, l + 1):
                        g += a[k, j] * a[i, k]
                    e[j] = g / h
                    f += e[j] * a[i, j]
                hh = f / (h + h)
                for j in range(l + 1):
                    f = a[i, j]
                    g = e[j] - hh * f
                    e[j] = g
                    for k in range(j + 1):
                        a[j, k] -= f * e[k] + g * a[i, k]
        else:
            e[i] = a[i, l]
        d[i] = h
    for i in range(n):
        d[i] = a[i, i]
    # Implicit QL on the tridiagonal (diagonal d, subdiagonal e[1:]).
    for i in range(1, n):
        e[i - 1] = e[i]
    e[n - 1] = 0.0
    eps = np.finfo(np.float64).eps
    for l in range(n):
        iterations = 0
        while True:
            m = l
            while m < n - 1:
                if abs(e[m]) <= eps * (abs(d[m]) + abs(d[m + 1])):
                    break
                m += 1
            if m == l:
                break
            iterations += 1
            if iterations > 60:
                d[:] = np.nan
                return
            g = (d[l + 1] - d[l]) / (2.0 * e[l])
            # sqrt(a^2 + b^2) where LAPACK would call a hypot: libm's hypot, which guards
            # against overflow at |a| ~ 1e154 that J^T J of a mechanism cannot reach, was a
            # third of this function's time.
            r = abs(g) if abs(g) > 1e150 else np.sqrt(g * g + 1.0)
            g = d[m] - d[l] + e[l] / (g + (r if g >= 0.0 else -r))
            s = 1.0
            c = 1.0
            p = 0.0
            i = m - 1
            underflow = False
            while i >= l:
                f = s * e[i]
                b = c * e[i]
                r = np.sqrt(f * f + g * g)
                e[i + 1] = r
                if r == 0.0:
                    d[i + 1] -= p
                    e[m] = 0.0
                    underflow = True
                    break
                s = f / r
                c = g / r
                g = d[i + 1] - p
                r = (d[i] - g) * s + 2.0 * c * b
                p = s * r
                d[i + 1] = g + p
                g = c * r - b
                i -= 1
            if underflow:
                continue
            d[l] -= p
            e[l] = g
            e[m] = 0.0


@njit(cache=True)
def condition_number(J):
    """cond_2(J) = sqrt(lambda_max / lambda_min) of J^T J; inf when singular.

    Accurate to about 1e7; beyond that J^T J loses the small eigenvalue in rounding,
    which is far past any condition a controller should act at. A 3x3 J takes a closed
    form (``_condition_number3``) unless two eigenvalues of J^T J nearly coincide; the
    rest, the eigenvalues of J^T J by ``eigenvalues_in_place``.
    """
    n = J.shape[1]
    return condition_number_into(J, np.empty((n, n)), np.empty(n), np.empty(n))


@njit(cache=True)
def condition_number_into(J, G, d, e):
    """``condition_number`` with the caller's scratch: G (n, n), d and e (n,), n = J.shape[1]."""
    if J.shape[0] == 3 and J.shape[1] == 3:
        cond = _condition_number3(J)
        if cond >= 0.0:
            return cond
    mtm_into(J, J, G)
    eigenvalues_in_place(G, d, e)
    lo, hi = d[0], d[0]
    for i in range(1, d.shape[0]):
        lo = min(lo, d[i])
        hi = max(hi, d[i])
    if not lo > 0.0:  # NaN too: an iteration that did not converge
        return np.inf
    return np.sqrt(hi / lo)


#: Where ``_condition_number3`` leaves a 3x3 J to the iterative eigenvalues: two
#: eigenvalues of J^T J closer than this (relative to the largest, in the measure of each
#: formula below), where the closed form would lose digits.
CLUSTER = 1e-6


@njit(cache=True)
def _condition_number3(J):
    """cond_2 of a 3x3 J in closed form, from the eigenvalues of G = J^T J; -1 where two
    of them nearly coincide (``CLUSTER``), which the caller hands to the iteration.

    The largest eigenvalue is the trigonometric root of G's characteristic cubic
    (Smith 1961): lambda_max = q + 2 p cos(phi), q = tr(G) / 3, p^2 = |G - q I|_F^2 / 6,
    cos(3 phi) = det(G - q I) / (2 p^3). The other two are the roots of
    mu^2 - s mu + P with s = tr(G) - lambda_max and P = det(G) / lambda_max =
    det(J)^2 / lambda_max, the smaller taken as P / mu_larger: the small eigenvalue of a
    nearly singular J comes from det(J), not from a difference of large numbers. Near a
    double root either formula loses half its digits (arccos near cos(3 phi) = -1, the
    square root of a small discriminant), hence the hand-over.
    """
    g00 = J[0, 0] * J[0, 0] + J[1, 0] * J[1, 0] + J[2, 0] * J[2, 0]
    g11 = J[0, 1] * J[0, 1] + J[1, 1] * J[1, 1] + J[2, 1] * J[2, 1]
    g22 = J[0, 2] * J[0, 2] + J[1, 2] * J[1, 2] + J[2, 2] * J[2, 2]
    g01 = J[0, 0] * J[0, 1] + J[1, 0] * J[1, 1] + J[2, 0] * J[2, 1]
    g02 = J[0, 0] * J[0, 2] + J[1, 0] * J[1, 2] + J[2, 0] * J[2, 2]
    g12 = J[0, 1] * J[0, 2] + J[1, 1] * J[1, 2] + J[2, 1] * J[2, 2]
    trace = g00 + g11 + g22
    q = trace / 3.0
    b00, b11, b22 = g00 - q, g11 - q, g22 - q
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (g01 * g01 + g02 * g02 + g12 * g12)) / 6.0
    if not p2 > 0.0:
        # G = q I: cond 1, or J = 0, or a NaN in J.
        return 1.0 if q > 0.0 else np.inf
    p = np.sqrt(p2)
    det_b = b00 * (b11 * b22 - g12 * g12) - g01 * (g01 * b22 - g12 * g02) + g02 * (g01 * g12 - b11 * g02)
    r = det_b / (2.0 * p2 * p)
    if not r + 1.0 > CLUSTER:  # the two largest eigenvalues meet at cos(3 phi) = -1
        return -1.0
    top = q + 2.0 * p * np.cos(np.arccos(min(r, 1.0)) / 3.0)
    det_j = (J[0, 0] * (J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1])
             - J[0, 1] * (J[1, 0] * J[2, 2] - J[1, 2] * J[2, 0])
             + J[0, 2] * (J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]))
    s = trace - top
    product = det_j * det_j / top
    root = np.sqrt(max(s * s - 4.0 * product, 0.0))
    if not root > CLUSTER * top:  # the two smallest meet
        return -1.0
    low = product / (0.5 * (s + root))
    if not low > 0.0:
        return np.inf
    return np.sqrt(top / low)
