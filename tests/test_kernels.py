"""The compiled dynamics kernels against slow NumPy references written from the physics.

The kinetic energy T(x, xdot) is written out from its definition (platform, legs,
sliders), with every velocity a complex-step derivative of a position along xdot, so
it is exact to rounding and shares no code with the kernels. Then

    M_x[i, j] = T(x, e_i + e_j) - T(x, e_i) - T(x, e_j)   (T is quadratic in xdot),
    h = Mdot_x xdot - dT/dx + dV/dx,   Mdot_x = d/dt M_x(x + t xdot) at t = 0,

with the x-derivatives by central differences (Lagrange's equations). The printed
3-SPS-1S model (``dynamics: paper``) is not Lagrangian; its h is Eq. 3 written out.
"""

import zlib

import numpy as np
import pytest

import lt.robots
from lt.robots import kernels

STEP = 1e-200  # complex step: exact first derivatives
FD = 3e-5  # step of the fourth-order central differences in x (some poses are near the reach limit)


def _rot(x):
    """Rx(x0) Ry(x1) Rz(x2) for real or complex angles."""
    a, b, c = x
    one, zero = np.ones_like(a), np.zeros_like(a)
    rx = np.array([[one, zero, zero], [zero, np.cos(a), -np.sin(a)], [zero, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), zero, np.sin(b)], [zero, one, zero], [-np.sin(b), zero, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), zero], [np.sin(c), np.cos(c), zero], [zero, zero, one]])
    return rx @ ry @ rz


def _rate(f, x, xd):
    """d/dt f(x + t xd) at t = 0 by the complex step, and f(x)."""
    z = f(x + 1j * STEP * xd)
    return z.imag / STEP, z.real


def _angular_velocity(x, xd):
    """w with Rdot R^T = w*, base frame (rad/s), and R."""
    Rd, R = _rate(_rot, x, xd)
    W = Rd @ R.T
    return np.array([W[2, 1], W[0, 2], W[1, 0]]), R


def _kinetic_3sps(robot, x, xd):
    p = robot.params
    A, Bp, P = robot.base_joints, robot.platform_joints, robot.center
    w, R = _angular_velocity(x, xd)
    T = 0.5 * w @ R @ np.array(p.platform_inertia) @ R.T @ w
    for i in range(3):
        vB, B = _rate(lambda y, i=i: P + _rot(y) @ Bp[i], x, xd)
        leg = B - A[i]
        d = np.linalg.norm(leg)
        s = leg / d
        v_perp = vB - (s @ vB) * s
        T += 0.5 * p.leg_inertia[i] / d**2 * v_perp @ v_perp
    return T


def _potential_3sps(robot, x):
    p = robot.params
    return -p.platform_mass * np.array(p.gravity) @ _rot(x) @ np.array(p.com_offset)


def _slider_positions(robot, x):
    """Eq. 10 for general slider axes, for real or complex poses."""
    m = robot.model
    A, Bp, U, r, branch = m.slider_origins, m.platform_joints, m.slider_axes, m.rod_length, m.branches
    R = _rot(x[3:])
    q = []
    for i in range(6):
        v = x[:3] + R @ Bp[i] - A[i]
        uv = U[i] @ v
        q.append(uv + branch[i] * np.sqrt(uv * uv - v @ v + r * r))
    return np.array(q)


def _kinetic_6pus(robot, x, xd):
    p = robot.params
    e = np.array(p.com_offset)
    w, R = _angular_velocity(x[3:], xd[3:])
    v_c, _ = _rate(lambda y: y[:3] + _rot(y[3:]) @ e, x, xd)
    qd, _ = _rate(lambda y: _slider_positions(robot, y), x, xd)
    return (0.5 * p.platform_mass * v_c @ v_c + 0.5 * w @ R @ np.array(p.platform_inertia) @ R.T @ w
            + 0.5 * p.slider_mass * qd @ qd)


def _potential_6pus(robot, x):
    p = robot.params
    g = np.array(p.gravity)
    A, U = robot.model.slider_origins, robot.model.slider_axes
    q = _slider_positions(robot, x)
    sliders = sum(g @ (A[i] + q[i] * U[i]) for i in range(6))
    return -p.platform_mass * g @ (x[:3] + _rot(x[3:]) @ np.array(p.com_offset)) - p.slider_mass * sliders


MODELS = {"3sps": (_kinetic_3sps, _potential_3sps), "6pus": (_kinetic_6pus, _potential_6pus)}


def _mass_matrix(robot, x):
    kinetic = MODELS[robot.kind][0]
    n = x.shape[0]
    eye = np.eye(n)
    diag = np.array([kinetic(robot, x, eye[i]) for i in range(n)])
    M = np.diag(2.0 * diag)
    for i in range(n):
        for j in range(i + 1, n):
            M[i, j] = M[j, i] = kinetic(robot, x, eye[i] + eye[j]) - diag[i] - diag[j]
    return M


def _derivative(f, x, direction):
    """d/dt f(x + t direction) at t = 0, fourth-order central differences."""
    return (8 * (f(x + FD * direction) - f(x - FD * direction))
            - (f(x + 2 * FD * direction) - f(x - 2 * FD * direction))) / (12 * FD)


def _lagrange_bias(robot, x, xd):
    potential = MODELS[robot.kind][1]
    h = _derivative(lambda y: _mass_matrix(robot, y), x, xd) @ xd
    for j, e in enumerate(np.eye(x.shape[0])):
        dT = _derivative(lambda y: 0.5 * xd @ _mass_matrix(robot, y) @ xd, x, e)
        dV = _derivative(lambda y: potential(robot, y), x, e)
        h[j] += dV - dT
    return h


def _euler_rate(x):
    """E with columns e_x, Rx e_y, Rx Ry e_z (w = E xdot), for real or complex angles."""
    ex, ey, ez = np.eye(3)
    return np.stack([ex, _rot([x[0], 0 * x[0], 0 * x[0]]) @ ey, _rot([x[0], x[1], 0 * x[0]]) @ ez], -1)


def _printed_bias(robot, x, xd):
    """Eq. 3 as printed: E^T (w x I_w w + sum_i c_i b_i x Pi_i (w x (w x b_i)) - (R m e) x g + M Edot xd)."""
    p = robot.params
    Ed, E = _rate(_euler_rate, x, xd)
    w = E @ xd
    R = _rot(x)
    Iw = R @ np.array(p.platform_inertia) @ R.T
    M = Iw.copy()
    tip = np.zeros(3)
    for i in range(3):
        b = R @ robot.platform_joints[i]
        leg = robot.center + b - robot.base_joints[i]
        d = np.linalg.norm(leg)
        s = leg / d
        Pi = np.eye(3) - np.outer(s, s)
        S = np.array([[0, -b[2], b[1]], [b[2], 0, -b[0]], [-b[1], b[0], 0]])
        c = p.leg_inertia[i] / d**2
        M += c * S.T @ Pi @ S
        tip += c * np.cross(b, Pi @ np.cross(w, np.cross(w, b)))
    torque_g = np.cross(R @ (p.platform_mass * np.array(p.com_offset)), np.array(p.gravity))
    return E.T @ (np.cross(w, Iw @ w) + tip - torque_g + M @ Ed @ xd)


def _actuator_jacobian(robot, x):
    if robot.kind == "3sps":
        lengths = lambda y: np.sqrt(np.sum((robot.center + (_rot(y) @ robot.platform_joints.T).T
                                            - robot.base_joints) ** 2, axis=-1))
    else:
        lengths = lambda y: _slider_positions(robot, y)
    return np.stack([_rate(lengths, x, e)[0] for e in np.eye(x.shape[0])], -1)


COM = {"3sps": (0.01, -0.02, 0.03), "6pus": (0.01, -0.015, 0.02)}
CASES = {
    "3sps-lagrange-free": ("3sps", {"gravity": (0.0, 0.0, 0.0)}),
    "3sps-lagrange-gravity": ("3sps", {"com_offset": COM["3sps"]}),
    "3sps-paper-free": ("3sps", {"dynamics": "paper", "gravity": (0.0, 0.0, 0.0)}),
    "3sps-paper-gravity": ("3sps", {"dynamics": "paper", "com_offset": COM["3sps"]}),
    "6pus-free": ("6pus", {"gravity": (0.0, 0.0, 0.0), "com_offset": COM["6pus"],
                           "platform_inertia": [[2.4e-2, 1e-3, -2e-3], [1e-3, 1.4e-2, 5e-4], [-2e-3, 5e-4, 1.5e-2]]}),
    "6pus-gravity": ("6pus", {"com_offset": COM["6pus"]}),
    "6pus-sliders-free": ("6pus", {"gravity": (0.0, 0.0, 0.0), "slider_mass": 0.614, "com_offset": COM["6pus"]}),
    "6pus-sliders-gravity": ("6pus", {"slider_mass": 0.614}),
}
SEEDS = (1, 2, 3)


def _state(robot, seed):
    rng = np.random.default_rng(seed)
    x = robot.sample_workspace(1, seed=seed)[0]
    scale = 1.0 if robot.kind == "3sps" else np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    return x, scale * rng.normal(size=x.shape)


def _relative(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.fixture(scope="module", params=list(CASES.values()), ids=list(CASES))
def robot(request):
    name, overrides = request.param
    return lt.robots.make(name, **overrides)


@pytest.mark.parametrize("seed", SEEDS)
def test_dynamics_match_the_reference_formulas(robot, seed):
    x, xd = _state(robot, seed)
    M, h, J = kernels.dynamics_one(robot.model, x, xd)
    assert _relative(M, _mass_matrix(robot, x)) < 1e-10
    assert _relative(J, _actuator_jacobian(robot, x)) < 1e-10
    if robot.kind == "3sps" and robot.params.dynamics == "paper":
        reference = _printed_bias(robot, x, xd)
    else:
        reference = _lagrange_bias(robot, x, xd)
    assert _relative(h, reference) < 1e-6, (h, reference)


@pytest.mark.parametrize("seed", SEEDS)
def test_system_is_the_ik_residual_and_its_jacobian(robot, seed):
    x, _ = _state(robot, seed)
    q = robot.inverse_kinematics(x) + 1e-3
    r, J = kernels.system_one(robot.model, x, q)
    np.testing.assert_allclose(r, np.full(robot.n_act, -1e-3), rtol=1e-9)
    assert _relative(J, _actuator_jacobian(robot, x)) < 1e-10


def test_system_and_dynamics_return_arrays_the_caller_may_overwrite(robot):
    """The RK4 stage solves in M and Newton-Raphson steps in the residual: neither may
    be an array of the record, and a second call must not hand out the first one's."""
    x, xd = _state(robot, 1)
    q = robot.inverse_kinematics(x)
    record = [a for a in robot.model if isinstance(a, np.ndarray)]
    first = (*kernels.system_one(robot.model, x, q), *kernels.dynamics_one(robot.model, x, xd))
    again = (*kernels.system_one(robot.model, x, q), *kernels.dynamics_one(robot.model, x, xd))
    for out, other in zip(first, again):
        assert not any(np.shares_memory(out, a) for a in record)
        assert not np.shares_memory(out, other)
        np.testing.assert_array_equal(out, other)


@pytest.mark.parametrize("seed", SEEDS)
def test_newton_from_the_last_solution_repeats_newton_one_to_the_bit(robot, seed):
    """The loop starts each sample's forward kinematics from the last measured pose with
    the IK and Jacobian the last solve returned; that must change no iterate."""
    x, xd = _state(robot, seed)
    m = robot.n_act
    rng = np.random.default_rng(seed)
    tol, max_iter = 1e-10, 20
    xm = x.copy()
    qm, Jm = kernels.system_one(robot.model, xm, np.zeros(m))
    for k in range(20):
        pose = x + 1e-3 * k * xd
        q = robot.inverse_kinematics(pose) + 1e-7 * rng.normal(size=m)
        one = kernels.newton_one(robot.model, q, xm, tol, max_iter)
        xm, it, res, status, Jm, qm = kernels.newton_from(robot.model, q, xm, qm, Jm, tol, max_iter)
        assert status == kernels.CONVERGED and it >= 1
        for a, b in zip(one, (xm, it, res, status, Jm)):
            np.testing.assert_array_equal(a, b)
        # The IK it hands on is the model's IK at the pose it returns, not IK - q plus q.
        np.testing.assert_array_equal(qm, kernels.system_one(robot.model, xm, np.zeros(m))[0])
        np.testing.assert_array_equal(Jm, kernels.system_one(robot.model, xm, q)[1])


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_symmetric_eigenvalues_match_lapack(n):
    from lt.rotations import symmetric_eigenvalues

    rng = np.random.default_rng(10 + n)
    for trial in range(300):
        A = rng.normal(size=(n, n))
        if trial % 3 == 1:
            # Ill-conditioned: singular values spread over up to 3.5 decades.
            U, _, Vt = np.linalg.svd(A)
            A = U @ np.diag(np.logspace(0, -rng.uniform(0, 3.5), n)) @ Vt
        if trial % 3 == 2:
            A = np.diag(rng.normal(size=n)) * rng.uniform(1e-3, 1e3)  # already diagonal
        S = A.T @ A if trial % 2 else A + A.T  # positive definite, or indefinite
        expected = np.linalg.eigvalsh(S)
        got = symmetric_eigenvalues(S)
        assert np.all(np.diff(got) >= 0)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-13 * np.abs(expected).max())


def _with_singular_values(rng, values):
    U = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    V = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return U @ np.diag(values) @ V.T


@pytest.mark.parametrize("case", ["random", "cond 1e2", "cond 1e4", "top pair", "low pair", "all three"])
def test_condition_number_of_a_3x3_matches_lapack_in_closed_form_and_where_it_hands_over(case):
    """The closed form of a 3x3 cond(J) against numpy's SVD: in general position, near
    singular (the small eigenvalue from det(J)), and where two singular values meet
    (handed to the iteration within ``CLUSTER``, kept by the closed form just outside)."""
    from lt.rotations import _condition_number3, condition_number

    rng = np.random.default_rng(zlib.crc32(case.encode()))
    handed = 0
    for trial in range(400):
        if case == "random":
            J = rng.normal(size=(3, 3)) * rng.uniform(1e-3, 1e3)
        elif case.startswith("cond"):
            c = float(case.split()[1])
            J = _with_singular_values(rng, [1.0, rng.uniform(1 / c, 1.0), 1 / c]) * rng.uniform(1e-2, 1e2)
        else:
            gap = 10.0 ** rng.uniform(-16, -2)
            values = {"top pair": [1.0, 1.0 - gap, 0.1], "low pair": [1.0, 1e-2 * (1 + gap), 1e-2],
                      "all three": [1.0, 1.0 + gap, 1.0 - gap]}[case]
            J = _with_singular_values(rng, values)
        handed += _condition_number3(J) < 0
        expected = np.linalg.cond(J)
        np.testing.assert_allclose(condition_number(J), expected, rtol=1e-9 if expected < 1e3 else 1e-8)
    if case in ("random", "cond 1e2", "cond 1e4"):
        assert handed <= 4  # general position is the closed form's
    else:
        assert 0 < handed < 400  # gaps from 1e-16 to 1e-2: both sides of CLUSTER
    assert condition_number(np.eye(3)) == 1.0
    assert condition_number(np.diag([1.0, 1.0, 0.0])) == np.inf
    assert condition_number(np.zeros((3, 3))) == np.inf
    assert condition_number(np.full((3, 3), np.nan)) == np.inf


def test_all_finite_finds_every_non_finite_entry():
    """The branch-free test (v * 0 summed) against numpy, for an entry of each kind at
    every place of a small matrix, and for the largest and smallest floats."""
    from lt.rotations import all_finite

    base = np.array([[1e308, -1e308, 5e-324], [-0.0, 0.0, -5e-324], [1.0, -2.0, 3.0]])
    assert all_finite(base) and all_finite(base[0]) and all_finite(np.zeros(0))
    for bad in (np.nan, np.inf, -np.inf):
        for i in range(3):
            for j in range(3):
                A = base.copy()
                A[i, j] = bad
                assert not all_finite(A)
                assert all_finite(A[(i + 1) % 3]) == bool(np.isfinite(A[(i + 1) % 3]).all())


def _python_elimination(A, b):
    """Gaussian elimination with partial pivoting in plain Python floats, in the order of
    ``lt.rotations.solve_in_place``'s docstring: the same bits, or a different order."""
    a, x = [list(map(float, row)) for row in A], list(map(float, b))
    n = len(x)
    for k in range(n):
        piv = max(range(k, n), key=lambda i: (abs(a[i][k]), -i))
        a[k], a[piv] = a[piv], a[k]
        x[k], x[piv] = x[piv], x[k]
        for i in range(k + 1, n):
            f = a[i][k] / a[k][k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i][j] -= f * a[k][j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        acc = x[k]
        for j in range(k + 1, n):
            acc -= a[k][j] * x[j]
        x[k] = acc / a[k][k]
    return np.array(x)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_small_solver_is_the_elimination_to_the_bit_at_every_size(n):
    """The 3 x 3 and 6 x 6 systems take an elimination compiled for their size, other
    sizes the general one: each gives the bits of the same elimination in Python."""
    from lt.rotations import solve_in_place

    rng = np.random.default_rng(10 + n)
    for _ in range(200):
        A = rng.normal(size=(n, n)) * rng.uniform(0.1, 10.0, size=(n, 1))
        b = rng.normal(size=n)
        x = b.copy()
        solve_in_place(A.copy(), x)
        np.testing.assert_array_equal(x, _python_elimination(A, b))


@pytest.mark.parametrize("n", [3, 4, 6])
def test_small_solver_matches_lapack_and_flags_singular_matrices(n):
    from lt.rotations import condition_number, solve_small

    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n))
    b = rng.normal(size=n)
    x, ratio = solve_small(A, b)
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-10)
    assert 0 < ratio <= 1
    np.testing.assert_allclose(condition_number(A), np.linalg.cond(A), rtol=1e-6)
    A[-1] = A[0]
    x, ratio = solve_small(A, b)
    assert ratio < 1e-12
    assert condition_number(A) > 1e7
