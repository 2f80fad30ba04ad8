"""The 3-SPS-1S wrist: kinematics, workspace, singularities and dynamics against
closed forms, finite differences and conservation laws."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import lt.config
import lt.robots
from lt.integrate import simulate_free
from lt.robots import fk as fkmod
from lt.robots.workspace import BOUND_MARGIN, segment_distance, segment_distance3, segments_farther_than
from lt.rotations import euler_rate_matrix, rotation_matrix, skew


@pytest.fixture(scope="module")
def robot():
    return lt.robots.make("3sps")


@pytest.fixture(scope="module")
def robot60():
    return lt.robots.make("3sps_offset60")


POSES = {
    "general": [0.1, 0.3, 0.2],
    "tilted": [-0.4, 0.6, -1.1],
    "rolled": [0.7, -0.2, 0.5],
}


# -- rotations ---------------------------------------------------------------------------


def test_rotation_is_rx_ry_rz_product():
    a, b, c = 0.3, -0.7, 1.1
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    R = rotation_matrix([a, b, c])
    np.testing.assert_allclose(R, rx @ ry @ rz, atol=1e-15)
    # The corrected (2, 2) entry of Eq. 2 (PAPER_NOTES).
    assert R[1, 1] == pytest.approx(np.cos(a) * np.cos(c) - np.sin(a) * np.sin(b) * np.sin(c))


def test_euler_rate_matrix_gives_angular_velocity():
    x = np.array([0.3, -0.7, 1.1])
    xd = np.array([0.4, -0.2, 0.9])
    h = 1e-6
    Rd = (rotation_matrix(x + h * xd) - rotation_matrix(x - h * xd)) / (2 * h)
    W = Rd @ rotation_matrix(x).T
    w = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(euler_rate_matrix(x) @ xd, w, atol=1e-8)
    np.testing.assert_allclose(W, -W.T, atol=1e-8)


def test_skew_identity():
    rng = np.random.default_rng(0)
    e, a = rng.normal(size=(2, 3))
    np.testing.assert_allclose(skew(e) @ a, np.cross(e, a), atol=1e-15)


# -- inverse kinematics and Jacobian --------------------------------------------------


def test_ik_hand_worked(robot):
    # Home: every leg spans r_b - r_p radially and h vertically.
    np.testing.assert_allclose(robot.inverse_kinematics([0, 0, 0]), np.full(3, np.hypot(0.1, 0.25)))
    # psi = pi/2 turns B_1 from 90 deg to 180 deg: B_1 = (-0.1, 0, 0.25), A_1 = (0, 0.2, 0).
    np.testing.assert_allclose(robot.inverse_kinematics([0, 0, np.pi / 2]), np.full(3, np.sqrt(0.1125)))
    # omega alone: B_1 = (0, 0.1 cos w, 0.25 + 0.1 sin w), A_1 = (0, 0.2, 0).
    w = 0.4
    d1 = np.hypot(0.1 * np.cos(w) - 0.2, 0.25 + 0.1 * np.sin(w))
    assert robot.inverse_kinematics([w, 0, 0])[0] == pytest.approx(d1, rel=1e-14)


def test_ik_is_vectorised_over_leading_axes(robot):
    x = np.random.default_rng(1).uniform(-0.5, 0.5, size=(4, 5, 3))
    q = robot.inverse_kinematics(x)
    assert q.shape == (4, 5, 3)
    np.testing.assert_allclose(q[2, 3], robot.inverse_kinematics(x[2, 3]))


def test_angular_jacobian_times_e_is_the_pose_jacobian(robot):
    x = np.array(POSES["tilted"])
    np.testing.assert_allclose(robot.angular_jacobian(x) @ euler_rate_matrix(x), robot.jacobian(x), atol=1e-14)


# -- forward kinematics --------------------------------------------------------------------


workspace_pose = st.tuples(
    st.floats(-1.5, 1.5), st.floats(-1.4, 1.4), st.floats(-np.pi, np.pi)
).map(np.array)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(x=workspace_pose)
def test_fk_inverts_ik_over_the_workspace(robot, x):
    assume(not robot._failed_checks(x[None]).any())
    q = robot.inverse_kinematics(x)
    found = robot.forward_kinematics(q, branch=robot.branch_of(x))
    np.testing.assert_allclose(found, x, atol=1e-8)


def test_fk_from_the_previous_pose_tracks_a_path(robot):
    t = np.linspace(0, 1, 200)
    path = np.stack([0.01 + 0 * t, 0.5 * np.sin(2 * np.pi * 0.5 * t) + 0.3, 0.8 * t + 0.2], -1)
    guess = path[0]
    for x in path:
        guess = robot.forward_kinematics(robot.inverse_kinematics(x), guess=guess)
        np.testing.assert_allclose(guess, x, atol=1e-9)


def test_all_solutions_reproduce_the_lengths_and_contain_the_pose(robot):
    x = np.array(POSES["general"])
    q = robot.inverse_kinematics(x)
    sols = robot.forward_kinematics(q, all_solutions=True)
    assert sols.shape[0] >= 2, "the paper's geometric method found several solutions"
    np.testing.assert_allclose(robot.inverse_kinematics(sols), np.broadcast_to(q, sols.shape), atol=1e-9)
    assert np.min(np.abs(sols - x).max(axis=1)) < 1e-8
    R = rotation_matrix(sols).reshape(len(sols), 9)
    gaps = np.abs(R[:, None] - R[None]).max(-1) + np.eye(len(sols))
    assert gaps.min() > 1e-6, "solutions must be distinct rotations"


def test_fk_validation_set_of_100_poses(robot):
    """The paper's check: 100 workspace poses, warm start, negligible error."""
    x = robot.sample_workspace(100, seed=42)
    res = robot.solve_forward_kinematics(robot.inverse_kinematics(x), branch=robot.branch_of(x))
    assert res.converged.all()
    assert np.abs(res.x - x).max() < 1e-8
    assert np.median(res.iterations) <= 4


def test_unreachable_lengths_raise(robot):
    with pytest.raises(ValueError, match="no pose reaches"):
        robot.forward_kinematics([0.9, 0.9, 0.9])


def test_all_solutions_takes_one_q(robot):
    with pytest.raises(ValueError, match="one q"):
        robot.forward_kinematics(np.full((2, 3), 0.3), all_solutions=True)


def test_warm_start_is_stored_as_npz_without_pickles(robot):
    robot.warm_start  # trained or loaded
    files = list((fkmod.cache_dir() / "fk").glob(f"3sps-{robot.warm_start.key}.npz"))
    assert len(files) == 1
    with np.load(files[0], allow_pickle=False) as z:
        assert "w0" in z and "meta" in z
    loaded = fkmod.WarmStart.load(files[0])
    q = robot.inverse_kinematics(POSES["general"])[None]
    np.testing.assert_array_equal(loaded.predict(q, 1.0), robot.warm_start.predict(q, 1.0))


def test_warm_start_key_follows_the_geometry(robot):
    other = robot.replace(h=0.26)
    heavier = robot.replace(platform_mass=4.0)
    key = fkmod.config_hash
    payload = lambda r: {f: getattr(r.params, f) for f in r.kinematic_fields}  # noqa: E731
    assert key(payload(other)) != key(payload(robot))
    assert key(payload(heavier)) == key(payload(robot)), "mass does not change kinematics"


def test_corrupt_warm_start_is_retrained(tmp_path, monkeypatch):
    monkeypatch.setenv("LT_CACHE_DIR", str(tmp_path))
    calls = []

    def sample():
        calls.append(1)
        rng = np.random.default_rng(0)
        q = rng.uniform(0.2, 0.4, size=(200, 3))
        return q, np.sign(q[:, 0] - 0.3), q[:, ::-1]

    first = fkmod.load_or_train({"toy": 1}, sample, name="toy", hidden=(4,))
    path = tmp_path / "fk" / f"toy-{first.key}.npz"
    path.write_bytes(path.read_bytes()[:50])
    second = fkmod.load_or_train({"toy": 1}, sample, name="toy", hidden=(4,))
    assert len(calls) == 2 and second.key == first.key
    assert fkmod.WarmStart.load(path).key == first.key


# -- workspace and singularities ---------------------------------------------------------


def test_workspace_has_five_named_checks_and_a_volume(robot):
    ws = robot.workspace(n=21)
    assert ws.check_names == ("leg_lengths", "collisions", "euler_limits", "joint_cones", "singularity_distance")
    assert 0 < ws.volume < np.prod(np.subtract(robot.params.euler_upper, robot.params.euler_lower))
    assert ws.volume_unit == "rad^3"
    assert set(ws.rejected_by[~ws.inside]) <= set(ws.check_names)
    assert np.all(ws.rejected_by[ws.inside] == "")


def test_workspace_volume_converges_with_the_grid(robot):
    coarse, fine = robot.workspace(n=31).volume, robot.workspace(n=61).volume
    assert fine == pytest.approx(coarse, rel=0.1)


def test_leg_length_check_rejects_a_short_stroke(robot):
    x = np.array([POSES["general"]])
    q = robot.inverse_kinematics(x)[0]
    assert robot.check_leg_lengths(x)[0]
    assert not robot.replace(d_max=q.max() - 1e-3).check_leg_lengths(x)[0]


def test_collision_check_sees_crossing_legs(robot):
    # A half turn about the platform normal swings each leg across the central leg.
    assert robot.check_collisions(np.array([[0.0, 0.3, 0.2]]))[0]
    assert not robot.check_collisions(np.array([[0.0, 0.0, np.pi]]))[0]


def test_cone_check_limits_the_tilt(robot):
    x = np.array([[0.0, 1.3, 0.0]])
    assert not robot.check_joint_cones(x)[0]
    assert robot.replace(base_cone_deg=90, platform_cone_deg=120, center_cone_deg=90).check_joint_cones(x)[0]


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12))
def test_segment_distance_against_brute_force(c):
    p0, p1, q0, q1 = np.array(c).reshape(4, 3)
    u = np.linspace(0, 1, 401)
    a = p0 + u[:, None] * (p1 - p0)
    b = q0 + u[:, None] * (q1 - q0)
    brute = np.min(np.linalg.norm(a[:, None] - b[None], axis=-1))
    d = segment_distance(p0, p1, q0, q1)
    assert d <= brute + 1e-12
    assert d >= brute - 2.5e-3 * (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12), st.floats(0.0, 2.0), st.floats(-1e-6, 1e-6))
def test_segments_farther_than_answers_as_the_closed_form(c, gap, offset):
    """The collision checks' test: the bound decides only where the closed form agrees,
    also for a gap within rounding of the distance and for degenerate segments."""
    p0, p1, q0, q1 = (tuple(map(float, v)) for v in np.array(c).reshape(4, 3))
    d = segment_distance3(p0, p1, q0, q1)
    for g in (gap, d + offset, d - 0.5 * BOUND_MARGIN, d, d + 0.5 * BOUND_MARGIN):
        assert segments_farther_than(p0, p1, q0, q1, g) == (d > g)
    assert segments_farther_than(p0, p0, q0, q0, gap) == (segment_distance3(p0, p0, q0, q0) > gap)


def test_segments_farther_than_on_known_layouts():
    # Parallel rods 0.05 m apart: cleared at 0.016 m, not at 0.06 m.
    a, b = (0.0, 0.0, 0.0), (0.0, 0.0, 0.26)
    c, d = (0.05, 0.0, 0.0), (0.05, 0.0, 0.26)
    assert segments_farther_than(a, b, c, d, 0.016)
    assert not segments_farther_than(a, b, c, d, 0.06)
    # Collinear segments 1 m apart end to end, and crossing segments (distance 0).
    assert segments_farther_than((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), (3.0, 0.0, 0.0), 0.999)
    assert not segments_farther_than((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), (3.0, 0.0, 0.0), 1.0)
    assert not segments_farther_than((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 1.0, 0.0), 0.0)
    nan = (np.nan, 0.0, 0.0)
    assert not segments_farther_than(nan, b, c, d, 0.016)


def test_default_singular_locus_is_phi_psi_zero_for_every_omega(robot):
    sing = robot.singularities(n=41)
    on_locus = (np.abs(sing.poses[:, 1]) < 1e-12) & (np.abs(sing.poses[:, 2]) < 1e-12)
    assert on_locus.sum() == 41
    assert np.all(sing.singular[on_locus])
    assert sing.measure[~sing.singular].min() >= sing.tolerance


def test_offset_preset_has_no_singularity_at_phi_psi_zero(robot60):
    sing = robot60.singularities(n=41)
    on_locus = (np.abs(sing.poses[:, 1]) < 1e-12) & (np.abs(sing.poses[:, 2]) < 1e-12)
    assert on_locus.sum() == 41
    assert not np.any(sing.singular[on_locus])


# -- dynamics ----------------------------------------------------------------------------


def _independent_mass_matrix(robot, x):
    """M_x = E^T (R I_p R^T + sum J_i/d_i^2 b*^T (I - s s^T) b*) E, written out in NumPy."""
    R = rotation_matrix(x)
    B, legs = robot.leg_vectors(x)
    M = R @ np.array(robot.params.platform_inertia) @ R.T
    for i in range(3):
        d = np.linalg.norm(legs[i])
        s = legs[i] / d
        S = skew(B[i] - robot.center)
        M += robot.params.leg_inertia[i] / d**2 * S.T @ (np.eye(3) - np.outer(s, s)) @ S
    E = euler_rate_matrix(x)
    return E.T @ M @ E


@pytest.mark.parametrize("dynamics", ["lagrange", "paper"])
@pytest.mark.parametrize("pose", POSES.values(), ids=POSES.keys())
def test_mass_matrix_is_the_kinetic_energy_metric(robot, dynamics, pose):
    r = robot.replace(dynamics=dynamics)
    M = r.mass_matrix(pose)
    np.testing.assert_allclose(M, _independent_mass_matrix(r, np.array(pose)), rtol=1e-12, atol=1e-15)
    assert np.linalg.eigvalsh(M).min() > 0


def test_without_leg_inertia_both_models_are_euler_rigid_body(robot):
    """With J_i = 0 the wrist is a rigid body on a spherical joint: I w' + w x I w = J_w^T tau."""
    rigid = robot.replace(leg_inertia=0.0)
    x, xd, tau = np.array(POSES["tilted"]), np.array([0.5, -0.3, 0.8]), np.array([1.0, -2.0, 0.5])
    xdd = rigid.forward_dynamics(x, xd, tau)
    np.testing.assert_allclose(rigid.replace(dynamics="paper").forward_dynamics(x, xd, tau), xdd, rtol=1e-12)
    h = 1e-6
    E = euler_rate_matrix(x)
    Edot = (euler_rate_matrix(x + h * xd) - euler_rate_matrix(x - h * xd)) / (2 * h)
    w, wdot = E @ xd, E @ xdd + Edot @ xd
    R = rotation_matrix(x)
    Iw = R @ np.array(robot.params.platform_inertia) @ R.T
    np.testing.assert_allclose(Iw @ wdot + np.cross(w, Iw @ w), robot.angular_jacobian(x).T @ tau, rtol=1e-7)


def _energy_drift(robot, duration=2.0):
    x0, xd0 = np.array([0.1, 0.3, 0.2]), np.array([0.6, -0.4, 0.9])
    xs, xds = simulate_free(robot, x0, xd0, duration, dt=1e-3)
    energy = robot.kinetic_energy(xs, xds) + robot.potential_energy(xs)
    return np.max(np.abs(energy - energy[0])) / robot.kinetic_energy(x0, xd0)


def test_lagrangian_model_conserves_energy_with_gravity(robot):
    drift = _energy_drift(robot.replace(com_offset=(0.0, 0.0, 0.03)))
    assert drift < 1e-6, drift


def test_printed_model_does_not_conserve_energy(robot):
    """Eq. 3 as printed drops the leg terms from d_i, s_i and R changing (PAPER_NOTES).

    Measured: a relative drift of about 10 % over 2 s here, against 1e-13 for the
    Lagrangian model. This is why ``dynamics: lagrange`` is the default.
    """
    drift = _energy_drift(robot.replace(dynamics="paper", gravity=(0.0, 0.0, 0.0)))
    assert drift > 1e-2, drift


def test_positive_force_pushes_the_leg_longer(robot):
    x = np.array(POSES["general"])
    xdd = robot.forward_dynamics(x, np.zeros(3), [10.0, 0.0, 0.0])
    qdd = robot.jacobian(x) @ xdd  # at rest, qdd = J xdd
    assert qdd[0] > 0


# -- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"radius": 0.1}, "unknown 3sps parameter"),
        ({"r_b": -0.2}, "r_b must be positive"),
        ({"r_p": float("nan")}, "r_p must be positive"),
        ({"d_min": 0.5}, "d_min must be below d_max"),
        ({"platform_inertia": [[1, 0, 0], [0, -1, 0], [0, 0, 1]]}, "platform_inertia must be positive definite"),
        ({"platform_inertia": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}, "platform_inertia must be symmetric"),
        ({"leg_inertia": -0.01}, "leg_inertia must be >= 0"),
        ({"dynamics": "newton"}, "dynamics must be"),
        ({"euler_lower": [0, 0]}, "euler_lower must have 3 entries"),
    ],
    ids=["unknown", "negative-radius", "nan-radius", "stroke", "inertia-pd", "inertia-sym", "leg-inertia",
         "dynamics", "shape"],
)
def test_bad_parameters_name_the_field(overrides, message):
    with pytest.raises(ValueError, match=message):
        lt.robots.make("3sps", **overrides)


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(ValueError, match="known: .*3sps"):
        lt.robots.make("hexapod")


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda r: r.inverse_kinematics([0.1, 0.2]), r"shape \(\.\.\., 3\)"),
        (lambda r: r.inverse_kinematics([0.1, np.nan, 0.0]), "NaN or inf"),
        (lambda r: r.jacobian([[np.inf, 0, 0]]), "NaN or inf"),
        (lambda r: r.forward_kinematics([0.3, 0.3]), r"q must have shape"),
        (lambda r: r.forward_dynamics([0, 0, 0], [0, 0, 0], [np.nan, 0, 0]), "tau contains NaN"),
        (lambda r: r.forward_dynamics(np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3))), "leading shape"),
        (lambda r: r.inverse_dynamics([0, 0, 0], [0, 0, 0], "fast"), "xddot must be numeric"),
        # On the singular locus no leg forces produce a yaw torque: no silent NaN.
        (lambda r: r.inverse_dynamics([0.3, 0, 0], [0, 0, 0], [0, 0, 1.0]), "inverse dynamics is singular"),
    ],
    ids=["ik-shape", "ik-nan", "jac-inf", "fk-shape", "fd-nan", "fd-mismatch", "id-type", "id-singular"],
)
def test_bad_input_raises_a_clear_error(robot, call, message):
    with pytest.raises(ValueError, match=message):
        call(robot)


def test_config_file_is_the_source_of_defaults(robot):
    text = (Path(lt.config.conf_dir()) / "robot" / "3sps.yaml").read_text()
    assert "r_b: 0.20" in text and robot.params.r_b == 0.20
