"""The 6-PUS platform: kinematics, Jacobians, workspace, singularities and dynamics
against hand-worked values, finite differences, the printed Eq. 12 and conservation laws."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lt.robots
from lt.rotations import euler_rate_matrix, rotation_matrix, skew


@pytest.fixture(scope="module")
def robot():
    return lt.robots.make("6pus")


@pytest.fixture(scope="module")
def circular():
    return lt.robots.make("6pus_circular")


POSES = {
    "home": [0.0, 0.0, 0.32, 0.0, 0.0, 0.0],
    "shifted": [0.02, -0.03, 0.30, 0.0, 0.0, 0.0],
    "general": [0.015, 0.02, 0.34, 0.1, -0.15, 0.2],
    "tilted": [-0.02, 0.01, 0.29, -0.25, 0.2, -0.1],
}


# -- geometry and inverse kinematics ------------------------------------------------------


def test_presets_share_the_base_and_differ_in_the_platform(robot, circular):
    np.testing.assert_allclose(robot.base_joints, circular.base_joints)
    ang = np.degrees(np.arctan2(circular.platform_joints[:, 1], circular.platform_joints[:, 0])) % 360
    np.testing.assert_allclose(np.diff(np.sort(ang)), 60.0, atol=1e-9)  # evenly spaced
    np.testing.assert_allclose(np.linalg.norm(robot.platform_joints, axis=1), 0.0821)
    np.testing.assert_allclose(robot.slider_axes, np.tile([0.0, 0.0, 1.0], (6, 1)))
    assert robot.rod_length == 0.260


def test_ik_hand_worked_for_limb_one(robot):
    # Limb 1: pair centre 90 deg. Base joint a_1 at 90 - 26.99/2 = 76.505 deg, radius
    # 0.240; platform joint b_1 at 90 - 86.02/2 = 46.99 deg, radius 0.0821. At a level
    # pose p = (0.01, 0, 0.30) the horizontal span is
    #   h^2 = (0.01 + 0.0821 cos 46.99 - 0.240 cos 76.505)^2 + (0.0821 sin 46.99 - 0.240 sin 76.505)^2
    #       = (0.01 + 0.056003 - 0.056007)^2 + (0.060034 - 0.233374)^2 = 0.009996^2 + 0.173339^2
    #       = 0.030146 m^2,
    # so the rod rises sqrt(0.26^2 - h^2) = sqrt(0.0676 - 0.030146) = 0.193529 m and
    # the slider sits below the joint: d_1 = 0.30 - 0.193529 = 0.106471 m.
    a, b = np.radians(76.505), np.radians(46.99)
    h2 = (0.01 + 0.0821 * np.cos(b) - 0.240 * np.cos(a)) ** 2 + (0.0821 * np.sin(b) - 0.240 * np.sin(a)) ** 2
    d1 = 0.30 - np.sqrt(0.26**2 - h2)
    q = robot.inverse_kinematics([0.01, 0.0, 0.30, 0.0, 0.0, 0.0])
    assert q[0] == pytest.approx(d1, abs=1e-14)
    assert q[0] == pytest.approx(0.106471, abs=1e-6)


def test_ik_closes_every_rod_and_is_vectorised(robot):
    x = np.array(list(POSES.values()))[:, None].repeat(3, axis=1)  # (4, 3, 6)
    q = robot.inverse_kinematics(x)
    assert q.shape == (4, 3, 6)
    U, S = robot.rod_points(x)
    np.testing.assert_allclose(np.linalg.norm(S - U, axis=-1), robot.rod_length, atol=1e-14)
    assert np.all(S[..., 2] > U[..., 2]), "slider_branch -1 puts every slider below its joint"


def test_slider_branch_picks_the_other_root(robot):
    x = np.array(POSES["general"])
    # Slider 1 above its joint needs d = z + 0.194 m: a longer stroke than the design's.
    flipped = robot.replace(slider_branch=[1, -1, -1, -1, -1, -1], d_min=-0.3, d_max=0.6)
    U, S = flipped.rod_points(x)
    assert U[0, 2] > S[0, 2] and U[1, 2] < S[1, 2]
    np.testing.assert_allclose(np.linalg.norm(S - U, axis=-1), 0.26, atol=1e-14)


def test_horizontal_slider_by_name(robot):
    # Slider 1 along x at a_1 = (0.056, 0.233, 0): at z = 0.15 its joint S_1 is
    # sqrt(0.173^2 + 0.15^2) = 0.229 m from the slider line, within the rod's reach.
    side = robot.replace(slider_axes=["x", "z", "z", "z", "z", "z"], d_min=-0.3, d_max=0.6,
                         home_pose=[0, 0, 0.15, 0, 0, 0])
    assert np.allclose(side.slider_axes[0], [1, 0, 0])
    x = np.array([0.01, 0.0, 0.16, 0.05, -0.05, 0.1])
    U, S = side.rod_points(x)
    np.testing.assert_allclose(np.linalg.norm(S - U, axis=-1), 0.26, atol=1e-14)
    assert U[0, 1] == pytest.approx(side.base_joints[0, 1]) and U[0, 2] == 0.0
    h = 1e-6
    fd = np.stack([(side.inverse_kinematics(x + h * e) - side.inverse_kinematics(x - h * e)) / (2 * h)
                   for e in np.eye(6)], axis=1)
    np.testing.assert_allclose(side.jacobian(x), fd, atol=1e-8)


# -- Jacobians ----------------------------------------------------------------------------


@pytest.mark.parametrize("pose", POSES.values(), ids=POSES.keys())
def test_screw_jacobians_compose_to_the_pose_jacobian(robot, pose):
    x = np.array(pose)
    T = np.eye(6)
    T[3:, 3:] = euler_rate_matrix(x[3:])
    J = np.linalg.solve(robot.jacobian_q(x), robot.jacobian_x(x) @ T)
    np.testing.assert_allclose(J, robot.jacobian(x), atol=1e-13)


# -- forward kinematics ------------------------------------------------------------------


@pytest.fixture(scope="module")
def pool(robot):
    return robot.sample_workspace(400, seed=7)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(k=st.integers(0, 399), nudge=st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_fk_inverts_ik_over_the_workspace(robot, pool, k, nudge):
    x = pool[k] + 1e-3 * np.array(nudge)
    if robot._failed_checks(x[None]).any():
        x = pool[k]
    q = robot.inverse_kinematics(x)
    found = robot.forward_kinematics(q, branch=robot.branch_of(x))
    np.testing.assert_allclose(found, x, atol=1e-8)


def test_fk_validation_set_of_100_poses(robot, pool):
    x = pool[:100]
    res = robot.solve_forward_kinematics(robot.inverse_kinematics(x), branch=robot.branch_of(x))
    assert res.converged.all()
    assert np.abs(res.x - x).max() < 1e-8
    assert np.median(res.iterations) <= 4


def test_all_solutions_contain_the_pose(robot):
    x = np.array(POSES["general"])
    q = robot.inverse_kinematics(x)
    sols = robot.forward_kinematics(q, all_solutions=True)
    np.testing.assert_allclose(robot.inverse_kinematics(sols), np.broadcast_to(q, sols.shape), atol=1e-9)
    assert np.min(np.abs(sols - x).max(axis=1)) < 1e-8


def test_unreachable_slider_positions_raise(robot):
    with pytest.raises(ValueError, match="no pose reaches"):
        robot.forward_kinematics([0.0, 0.25, 0.0, 0.25, 0.0, 0.25], guess=robot.home_pose)


# -- workspace and singularities ---------------------------------------------------------


def test_home_is_inside_the_workspace_and_well_conditioned(robot, circular):
    for r in (robot, circular):
        assert not r._failed_checks(r.home_pose[None]).any()
        assert r.condition_number(r.home_pose[None])[0] < r.params.max_condition / 3
    # The triangular platform resists rotation about z better (section 4.3).
    assert robot.condition_number(robot.home_pose[None])[0] < circular.condition_number(circular.home_pose[None])[0]


def test_workspace_volume_and_named_checks(robot):
    ws = robot.workspace(n=40)
    assert ws.check_names == ("stroke", "rod_clearance", "joint_cones", "euler_limits", "singularity_distance")
    assert ws.volume_unit == "m^3"
    lo, hi = robot.position_box()
    assert 0 < ws.volume < np.prod(hi - lo)
    counts = ws.rejection_counts()
    assert counts["stroke"] > 0 and counts["euler_limits"] == 0  # orientation fixed at home


def test_workspace_volume_converges_with_the_grid(robot):
    assert robot.workspace(n=41).volume == pytest.approx(robot.workspace(n=25).volume, rel=0.1)


def test_sampled_poses_are_six_dimensional_and_inside(robot, pool):
    assert pool.shape == (400, 6)
    assert not robot._failed_checks(pool).any()
    assert np.abs(pool[:, 3:]).max() > 0.2, "orientations span the +-0.3 rad box"


def test_rod_clearance_sees_a_collision(robot):
    x = np.array([POSES["general"]])
    assert robot.check_rod_clearance(x)[0]
    assert not robot.replace(rod_diameter=0.2).check_rod_clearance(x)[0]


def test_jq_locus_is_the_reach_boundary(robot):
    sing = robot.singularities(n=31)
    assert sing.jq_singular.sum() > 0
    assert not sing.reachable.all() and sing.reachable.any()
    # On the locus a rod is close to normal to its slider.
    Jq = robot.jacobian_q(sing.jq_points)
    assert np.median(np.abs(np.diagonal(Jq, axis1=1, axis2=2)).min(axis=1)) < 0.3
    assert sing.jx_singular.sum() == 0, "no det J_x = 0 at the home orientation"


@pytest.mark.parametrize("axis", [3, 4], ids=["omega", "phi"])
def test_jx_locus_crossed_by_a_tilt_sweep(robot, axis):
    lo, hi = robot.home_pose.copy(), robot.home_pose.copy()
    lo[axis], hi[axis] = -1.2, 1.2
    sing = robot.singularities(n=481, lower=lo, upper=hi)
    assert sing.reachable.all()
    pts = sing.jx_points
    assert len(pts) >= 1
    # det J_x changes sign there; the measure is small next to it.
    assert sing.jx_measure[sing.jx_singular].max() < 0.05
    assert np.abs(pts[:, axis]).min() > robot.params.euler_upper[axis - 3], "outside the Euler limits"


# -- dynamics ----------------------------------------------------------------------------


def test_skew_identity():
    rng = np.random.default_rng(0)
    e, a = rng.normal(size=(2, 3))
    np.testing.assert_allclose(skew(e) @ a, np.cross(e, a), atol=1e-15)
    printed = np.array([[0, -e[2], -e[1]], [e[2], 0, -e[0]], [-e[1], e[0], 0]])  # Eq. 13 as printed
    assert not np.allclose(printed @ a, np.cross(e, a)), "the printed e* has a sign typo"


def _states(robot, n, seed):
    rng = np.random.default_rng(seed)
    x = robot.sample_workspace(n, seed=seed)
    return x, rng.normal(scale=0.3, size=(n, 6)), rng.normal(scale=20.0, size=(n, 6))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_printed_newton_euler_with_typos_fixed_matches_the_model(robot, seed):
    """Eq. 11-12 in W = (v, w), with e* the standard skew matrix, G(1,2) = m e*, and
    the second row of H as w x I w - m e* ((w x e) x w - g). The paper's e points from
    the centre of mass to the reference point, so e = -R com_offset here."""
    r = robot.replace(com_offset=(0.01, -0.015, 0.02))
    x, xd, tau = (a[0] for a in _states(r, 1, seed))
    xdd = r.forward_dynamics(x, xd, tau)
    p = r.params
    R = rotation_matrix(x[3:])
    m, g = p.platform_mass, np.array(p.gravity)
    e = -R @ np.array(p.com_offset)
    Es = skew(e)
    Iw = R @ np.array(p.platform_inertia) @ R.T
    G = np.block([[m * np.eye(3), m * Es], [-m * Es, Iw - m * Es @ Es]])
    E = euler_rate_matrix(x[3:])
    h = 1e-6
    Edot = (euler_rate_matrix(x[3:] + h * xd[3:]) - euler_rate_matrix(x[3:] - h * xd[3:])) / (2 * h)
    w = E @ xd[3:]
    H = np.concatenate([m * (np.cross(np.cross(w, e), w) - g),
                        np.cross(w, Iw @ w) - m * Es @ (np.cross(np.cross(w, e), w) - g)])
    Wdot = np.concatenate([xdd[:3], E @ xdd[3:] + Edot @ xd[3:]])
    # Eq. 11 with J^-T tau = J_w^T tau, J_w = J_q^-1 J_x (the paper's J = J_x^-1 J_q).
    np.testing.assert_allclose(G @ Wdot + H, r.twist_jacobian(x).T @ tau, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(G, G.T, atol=1e-15)


def test_static_slider_forces_hold_the_platform(robot):
    x = robot.home_pose
    tau = robot.inverse_dynamics(x, np.zeros(6), np.zeros(6))
    # Each rod pushes the platform along its unit vector n_i with t_i = tau_i / (n_i . u_i);
    # the six rod forces must carry the weight: sum_i t_i n_iz = m g.
    Jq = np.diagonal(robot.jacobian_q(x))
    n = robot.jacobian_x(x)[:, :3]
    rod_forces = (tau / Jq)[:, None] * n
    m = robot.params.platform_mass
    assert rod_forces[:, 2].sum() == pytest.approx(m * 9.81, rel=1e-12)
    np.testing.assert_allclose(rod_forces[:, :2].sum(axis=0), 0.0, atol=1e-12)
    # Symmetric layout, centre of mass on the axis: every slider carries m g / 6.
    np.testing.assert_allclose(tau, m * 9.81 / 6, rtol=1e-12)
    # The same forces from the static balance J_x^T t = (-m g, -(R e) x m g), solved directly.
    g = np.array(robot.params.gravity)
    wrench = np.concatenate([-m * g, -np.cross(np.array(robot.params.com_offset), m * g)])
    t = np.linalg.solve(robot.jacobian_x(x).T, wrench)
    np.testing.assert_allclose(t * Jq, tau, rtol=1e-10)


def test_positive_force_pushes_the_slider_up(robot):
    x = robot.home_pose
    hold = robot.inverse_dynamics(x, np.zeros(6), np.zeros(6))
    xdd = robot.forward_dynamics(x, np.zeros(6), hold + np.array([5.0, 0, 0, 0, 0, 0]))
    assert (robot.jacobian(x) @ xdd)[0] > 0
    assert xdd[2] > 0


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"rod_length": 0.15}, "rod_length = 0.15 m is shorter than"),
        ({"platform_mass": -1.0}, "platform_mass must be positive"),
        ({"slider_mass": -0.1}, "slider_mass must be >= 0"),
        ({"platform_inertia": [1.0, -1.0, 1.0]}, "platform_inertia must be positive definite"),
        ({"slider_axes": "w"}, r"slider_axes\[0\] must be"),
        ({"slider_axes": [0.0, 0.0, 0.0]}, "nonzero"),
        ({"slider_branch": [1, 0, 1, 1, 1, 1]}, "slider_branch must hold"),
        ({"home_pose": [0, 0, 0.6, 0, 0, 0]}, "outside the stroke"),
        ({"d_max": -0.01}, "d_min must be below d_max"),
        ({"rod": 0.2}, "unknown 6pus parameter"),
    ],
    ids=["short-rod", "negative-mass", "slider-mass", "inertia", "axis-name", "axis-zero", "branch",
         "home-stroke", "stroke", "unknown"],
)
def test_bad_parameters_name_the_field(overrides, message):
    with pytest.raises(ValueError, match=message):
        lt.robots.make("6pus", **overrides)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.inverse_kinematics([r.home_pose, [0.5, 0.0, 0.32, 0.0, 0.0, 0.0]]),
         r"pose x = \[0\.5, .* is unreachable: .* 1 of 2 pose\(s\) unreachable"),
        (lambda r: r.inverse_kinematics([0.0, -0.1, 0.3, 0.0, 0.0, 0.0]), r"is unreachable: limb 1's IK root is complex"),
        (lambda r: r.inverse_kinematics([0.0, 0.0, 0.32, 0.0, np.nan, 0.0]), "NaN or inf"),
        (lambda r: r.inverse_kinematics([0.0, 0.0, 0.32]), r"shape \(\.\.\., 6\)"),
        (lambda r: r.inverse_kinematics([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], check_stroke=True), "slider 1 at d = 0.30"),
        (lambda r: r.jacobian([0.5, 0.0, 0.32, 0.0, 0.0, 0.0]), "unreachable"),
        (lambda r: r.forward_dynamics([0.5, 0.0, 0.32, 0, 0, 0], np.zeros(6), np.zeros(6)), "unreachable"),
        (lambda r: r.inverse_dynamics(r.home_pose, np.zeros(6), np.zeros(5)), r"xddot must have shape"),
        (lambda r: r.forward_kinematics([0.1] * 5), "q must have shape"),
    ],
    ids=["unreachable", "complex-root", "nan", "shape", "stroke", "jacobian", "fd-unreachable", "id-shape",
         "fk-shape"],
)
def test_bad_input_raises_a_clear_error(robot, call, message):
    with pytest.raises(ValueError, match=message):
        call(robot)
