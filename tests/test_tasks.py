"""Tests of lt.tasks: the welding arm, the pointing geometry, the tracker measurement,
the references and the disturbance (paper sections 2 and 6.4.1)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

from lt.rotations import rotation_matrix
from lt.tasks import arm_sim
from lt.tasks import measurement as meas
from lt.tasks import pointing as pt
from lt.tasks import references as ref
from lt.tasks import serial_arm as arm
from lt.tasks.disturbance import Disturbance, disturbance_from_config

CONF = Path(__file__).resolve().parents[1] / "conf"
#: The welding arm of conf/arm/welding.yaml.
WELDING = arm.arm_from_config(None)


def welding(**changes) -> arm.ArmConfig:
    """The welding arm with ``changes`` (validated like any ArmConfig)."""
    return dataclasses.replace(WELDING, **changes)


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path, monkeypatch):
    # Keep the SMR cache of every test away from the user's ~/.cache/lt.
    monkeypatch.setenv("LT_CACHE_DIR", str(tmp_path / "cache"))


def _random_states(seed, n=200):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (n, 2)),
        rng.uniform(-5, 5, (n, 2)),
        rng.uniform(-30, 30, (n, 2)),
    )


def _zero_ctrl(cfg):
    """A PID with every gain zero: tau = 0 exactly, the arm moves freely."""
    return arm_sim.arm_controller(cfg, {"scheme": "pid", "gains": {"arm": {"kp": 0.0, "ki": 0.0, "kd": 0.0}}})


# ------------------------------------------------------------------------------- arm


@pytest.mark.parametrize("g", [0.0, WELDING.gravity], ids=["no_gravity", "gravity"])
def test_inverse_and_forward_dynamics_agree(g):
    q, qd, tau = _random_states(1)
    qdd = arm.forward_dynamics(q, qd, tau, WELDING.p, g)
    back = arm.inverse_dynamics(q, qd, qdd, WELDING.p, g)
    np.testing.assert_allclose(back, tau, atol=1e-10)


def test_mass_matrix_positive_definite():
    q, _, _ = _random_states(2, 500)
    eig = np.linalg.eigvalsh(arm.mass_matrix(q, WELDING.p))
    assert eig.min() > 0.1


def test_mdot_minus_2c_is_skew():
    q, qd, _ = _random_states(3)
    h = 1e-6
    mdot = (arm.mass_matrix(q + h * qd, WELDING.p) - arm.mass_matrix(q - h * qd, WELDING.p)) / (2 * h)
    n = mdot - 2 * arm.coriolis(q, qd, WELDING.p)
    np.testing.assert_allclose(n + np.swapaxes(n, -1, -2), 0.0, atol=1e-7)
    assert np.abs(n).max() > 1.0  # the check is not vacuous


def test_gravity_is_gradient_of_potential():
    q, _, _ = _random_states(4)
    h = 1e-6
    grad = np.stack(
        [
            (arm.potential_energy(q + h * e, WELDING.p, WELDING.gravity) - arm.potential_energy(q - h * e, WELDING.p, WELDING.gravity)) / (2 * h)
            for e in np.eye(2)
        ],
        -1,
    )
    np.testing.assert_allclose(grad, arm.gravity_torque(q, WELDING.p, WELDING.gravity), atol=1e-6)


@pytest.mark.parametrize("g", [0.0, WELDING.gravity], ids=["no_gravity", "gravity"])
def test_energy_conserved_without_torque(g):
    cfg = welding(gravity=g)
    tr = arm_sim.simulate_arm(cfg, 2.0, controller=_zero_ctrl(cfg), q0=[0.3, -0.5], qd0=[1.5, -1.0])
    assert tr.status == "ok"
    e = arm.energy(tr.q, tr.qd, cfg.p, g)
    assert np.ptp(tr.q[:, 1]) > 0.5  # the arm really moves, so M(q) really changes
    assert np.abs(e - e[0]).max() / abs(e[0]) < 1e-6


@pytest.mark.parametrize("reading", ["height", "shoulder"])
def test_joint_reference_derivatives(reading):
    cfg = welding(reading=reading)
    t = np.linspace(0.1, 3.9, 200)
    h = 1e-5
    q, qd, qdd = arm.joint_reference(t, cfg)
    qp, qdp, _ = arm.joint_reference(t + h, cfg)
    qm, qdm, _ = arm.joint_reference(t - h, cfg)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, atol=1e-6)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, atol=1e-5)


def test_height_reading_moves_the_wrist_by_r():
    cfg = welding()
    t = np.linspace(0, 4, 101)
    q, _, _ = arm.joint_reference(t, cfg)
    rz = arm.planar_position(q, cfg.link_lengths)
    np.testing.assert_allclose(rz[:, 0], cfg.reach, atol=1e-12)
    np.testing.assert_allclose(rz[:, 1], 0.5 * np.sin(2 * np.pi * 0.5 * t), atol=1e-12)


def test_end_effector_motion_matches_finite_differences():
    def path(t):
        q = np.stack([0.4 + 0.3 * np.sin(1.3 * t), -0.8 + 0.5 * np.cos(0.7 * t)], -1)
        return 0.2 * np.sin(0.9 * t), q

    t = np.linspace(0, 5, 50)
    h = 1e-4
    yaw, q = path(t)
    yaw_p, qp = path(t + h)
    yaw_m, qm = path(t - h)
    pos, vel, acc = arm.end_effector_motion(
        yaw, (yaw_p - yaw_m) / (2 * h), (yaw_p - 2 * yaw + yaw_m) / h**2,
        q, (qp - qm) / (2 * h), (qp - 2 * q + qm) / h**2,
    )
    pp = arm.end_effector_position(yaw_p, qp)
    pm = arm.end_effector_position(yaw_m, qm)
    np.testing.assert_allclose(pos, arm.end_effector_position(yaw, q), atol=1e-12)
    np.testing.assert_allclose(vel, (pp - pm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(acc, (pp - 2 * pos + pm) / h**2, atol=1e-4)


def test_demo_controller_makes_the_smr_follow_r():
    cfg = welding(yaw_amplitude=0.0)
    tr = arm_sim.simulate_arm(
        cfg, 4.0, controller=arm_sim.demo_computed_torque_controller(cfg), disturbance=Disturbance(kind="sinusoid")
    )
    assert tr.status == "ok"
    assert np.abs(tr.q - tr.q_d).max() < 1e-3
    z = tr.position[:, 2] - cfg.shoulder_height
    np.testing.assert_allclose(z, 0.5 * np.sin(np.pi * tr.t), atol=2e-3)
    np.testing.assert_allclose(tr.position[:, 1], 0.0, atol=1e-12)


# The F-SMC's joint error RMS after 2 s, measured: 5e-6 rad undisturbed (the 1 ms hold
# of tau), 1.7e-5 rad under the floor sinusoid and 1.3e-5 rad under the base motion. In
# the boundary layer s obeys sdot = -(k / Phi + fuzzy slope) s - M^-1 p, so the floor's
# 0.18 rad/s^2 at 31 rad/s gives |s| ~ 1.2e-3 rad/s and |e| = |s| / |j 31 + lam| ~ 4e-5 rad
# at most: 1e-4 rad is a bound with margin that a wrong sign or a lost model term breaks.
FSMC_RMS_BOUND = 1e-4


@pytest.mark.parametrize(
    "disturbance",
    [Disturbance(), Disturbance(kind="sinusoid"), Disturbance(kind="base_motion")],
    ids=["none", "floor_sinusoid", "base_motion"],
)
def test_fsmc_arm_tracks_r(disturbance):
    cfg = arm.arm_from_config(OmegaConf.load(CONF / "arm" / "welding.yaml"))
    cfg = dataclasses.replace(cfg, initial_joint_error=(0.05, -0.05))
    tr = arm_sim.simulate_arm(cfg, 4.0, disturbance=disturbance)
    assert tr.status == "ok"
    late = tr.t >= 2.0
    rms = np.sqrt(np.mean(np.sum((tr.q - tr.q_d)[late] ** 2, axis=1)))
    assert rms < FSMC_RMS_BOUND
    # The SMR really makes the up-down sine r(t) = 0.5 sin(2 pi 0.5 t) (reach fixed).
    rz = arm.planar_position(tr.q, cfg.link_lengths)
    np.testing.assert_allclose(rz[late, 1], 0.5 * np.sin(np.pi * tr.t[late]), atol=2e-4)
    assert np.abs(tr.tau).max() <= cfg.force_limit


def test_fsmc_arm_uses_lt_control_and_clips():
    cfg = welding(force_limit=20.0)
    ctrl = arm_sim.arm_controller(cfg)
    assert ctrl.scheme == "fsmc" and ctrl.robot.kind == "arm"
    tr = arm_sim.simulate_arm(cfg, 0.5, controller=ctrl)
    # 20 N m is below the gravity torque: the drive saturates, the controller records it.
    assert np.abs(tr.tau).max() == pytest.approx(20.0)
    assert ctrl.clipped_samples > 0


def test_arm_plant_matches_the_arm_model():
    cfg = welding()
    plant = arm_sim.ArmPlant(cfg)
    q, qd, qdd = _random_states(7, 20)
    tau = np.einsum("nij,nj->ni", plant.mass_matrix(q), qdd) + plant.bias_force(q, qd)
    np.testing.assert_allclose(tau, arm.inverse_dynamics(q, qd, qdd, cfg.p, cfg.gravity), atol=1e-10)
    np.testing.assert_array_equal(plant.jacobian(q[0]), np.eye(2))
    assert (plant.n_dof, plant.n_act) == (2, 2)
    np.testing.assert_array_equal(plant.force_limit, [cfg.force_limit] * 2)


def test_the_default_arm_is_welding_yaml_and_unset_keys_come_from_it():
    yaml = OmegaConf.to_container(OmegaConf.load(CONF / "arm" / "welding.yaml"))
    assert arm.arm_from_config(yaml) == arm.arm_from_config(None)
    partial = arm.arm_from_config({"reach": 1.1})
    assert partial == dataclasses.replace(arm.arm_from_config(yaml), reach=1.1)
    assert partial.p == tuple(yaml["p"]) and partial.controller == yaml["controller"]


def test_arm_base_acceleration_is_an_extra_gravity():
    cfg = welding()
    plant = arm_sim.ArmPlant(cfg)
    q, _, _ = _random_states(8, 50)
    # The base accelerating upwards by g weighs like gravity: Q = -g(q).
    up = plant.base_acceleration_force(0.0, q, [0.0, 0.0, cfg.gravity])
    np.testing.assert_allclose(up, -arm.gravity_torque(q, cfg.p, cfg.gravity), atol=1e-12)
    # A horizontal one along the reach direction (yaw(0) = 0): Q = -grad(a . S(q)).
    a, h = 0.7, 1e-6
    side = plant.base_acceleration_force(0.0, q, [a, 0.0, 0.0])
    V = lambda qq: a * (cfg.p[3] * np.cos(qq[:, 0]) + cfg.p[4] * np.cos(qq[:, 0] + qq[:, 1]))
    grad = np.stack([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(2)], -1)
    np.testing.assert_allclose(side, -grad, atol=1e-7)


def test_smr_cache_key_holds_the_controller(tmp_path):
    cfg = welding()
    other = cfg.controller | {"gains": {**cfg.controller["gains"], "arm": {**cfg.controller["gains"]["arm"], "lam": 5.0}}}
    stiff = welding(controller=other)
    k1 = arm_sim.trajectory_key(cfg, 0.5, None, arm_sim.controller_identity(cfg.controller))
    k2 = arm_sim.trajectory_key(stiff, 0.5, None, arm_sim.controller_identity(stiff.controller))
    assert k1 != k2
    a = arm_sim.smr_trajectory(cfg, 0.3, root=tmp_path)
    b = arm_sim.smr_trajectory(stiff, 0.3, root=tmp_path)
    assert len(list((tmp_path / "arm").glob("smr_*.parquet"))) == 2
    assert not np.array_equal(a.tau, b.tau)


def test_smr_cache_key_holds_the_compiled_code(monkeypatch):
    # A trajectory computed by other kernels (an edited fuzzy engine, say) is not reused.
    cfg = welding()
    key = arm_sim.trajectory_key(cfg, 0.5, None, "x")
    monkeypatch.setattr("lt.jit_cache.sources_hash", lambda: "another version of the kernels")
    assert arm_sim.trajectory_key(cfg, 0.5, None, "x") != key


def test_floor_disturbance_changes_the_arm_motion():
    cfg = welding()
    clean = arm_sim.simulate_arm(cfg, 1.0, controller=_zero_ctrl(cfg))
    shaken = arm_sim.simulate_arm(cfg, 1.0, controller=_zero_ctrl(cfg), disturbance=Disturbance(kind="sinusoid"))
    assert np.abs(clean.q - shaken.q).max() > 1e-5


def test_drift_moves_the_true_smr_only():
    nominal = welding()
    drifted = welding(drift=arm.ArmDrift((0.0, 0.01, 0.0), (0.005, 0.0)))
    a = arm_sim.simulate_arm(nominal, 1.0)
    b = arm_sim.simulate_arm(drifted, 1.0)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)  # the controller sees no difference
    np.testing.assert_allclose(a.position, a.nominal_position, atol=1e-12)
    np.testing.assert_allclose(b.nominal_position, a.nominal_position, atol=1e-12)
    err = np.linalg.norm(b.position - b.nominal_position, axis=-1)
    assert 0.005 < err.min() and err.max() < 0.03


def test_divergence_is_data():
    # Unpowered, the arm falls from rest under gravity and passes 1 rad/s within 0.5 s.
    cfg = welding()
    tr = arm_sim.simulate_arm(cfg, 0.5, controller=_zero_ctrl(cfg), q0=[0.3, -0.5], qd0=[0.0, 0.0],
                              max_joint_rate=1.0)
    assert tr.status == "diverged" and tr.message
    assert tr.q.shape == (501, 2) and np.isnan(tr.q[-1]).all()
    last = np.flatnonzero(np.isfinite(tr.q[:, 0]))[-1]
    assert 0 < last < 500 and np.abs(tr.qd[last]).max() <= 1.0


def test_smr_cache_round_trip_and_truncation(tmp_path):
    cfg = welding()
    first = arm_sim.smr_trajectory(cfg, 0.5, root=tmp_path)
    files = list((tmp_path / "arm").glob("smr_*.parquet"))
    assert len(files) == 1
    again = arm_sim.smr_trajectory(cfg, 0.5, root=tmp_path)
    np.testing.assert_array_equal(again.position, first.position)
    np.testing.assert_array_equal(again.qdd, first.qdd)
    data = files[0].read_bytes()
    files[0].write_bytes(data[: len(data) // 2])
    assert arm_sim._read_cached(files[0], files[0].stem[4:]) is None
    healed = arm_sim.smr_trajectory(cfg, 0.5, root=tmp_path)
    np.testing.assert_array_equal(healed.position, first.position)
    assert files[0].read_bytes() == data
    other = arm_sim.trajectory_key(welding(amplitude=0.4), 0.5, None, "x")
    assert other != arm_sim.trajectory_key(cfg, 0.5, None, "x")


def test_cache_dir_from_env(monkeypatch, tmp_path):
    monkeypatch.setenv("LT_CACHE_DIR", str(tmp_path))
    assert arm_sim.cache_dir() == tmp_path
    monkeypatch.delenv("LT_CACHE_DIR")
    assert arm_sim.cache_dir() == Path.home() / ".cache" / "lt"


# -------------------------------------------------------------------------- pointing

coord = st.floats(-3.0, 3.0, allow_nan=False)
ORIGIN = np.array([0.2, -0.1, 0.3])


@settings(max_examples=200, deadline=None)
@given(st.tuples(coord, coord, coord), st.floats(-0.5, 0.5), st.booleans())
def test_pointing_round_trip(target, omega, hint):
    target = np.array(target)
    if np.linalg.norm(target - ORIGIN) < 1e-3:
        return
    previous = np.array([omega, 0.0, 3.0]) if hint else None
    x = pt.pointing_angles(target, ORIGIN, omega, previous=previous)
    assert x[0] == omega
    assert pt.miss_distance(x, ORIGIN, target) < 1e-9 * max(1.0, np.linalg.norm(target))
    u = (target - ORIGIN) / np.linalg.norm(target - ORIGIN)
    np.testing.assert_allclose(rotation_matrix(x) @ np.array(pt.E_X), u, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.tuples(coord, coord, coord), st.tuples(coord, coord, coord))
def test_pointing_round_trip_6pus(target, platform_position):
    base = np.array([1.0, 0.5, 0.2])
    origin = pt.beam_origin(base, np.array(platform_position) * 0.1)
    target = np.array(target)
    if np.linalg.norm(target - origin) < 1e-3:
        return
    angles = pt.pointing_angles(target, origin, 0.01)
    pose = np.concatenate([np.array(platform_position) * 0.1, angles])
    assert pt.miss_distance_pose(pose, base, target) < 1e-9


@pytest.mark.parametrize("offset", [0.001, 0.05, 0.3], ids=["1mm", "5cm", "30cm"])
def test_known_offset_gives_expected_miss(offset):
    target = np.array([1.5, 0.4, -0.2])
    x = pt.pointing_angles(target, ORIGIN, 0.01)
    b = pt.beam_direction(x)
    perp = np.cross(b, [0.0, 0.0, 1.0])
    perp /= np.linalg.norm(perp)
    moved = target + offset * perp + 0.7 * b  # sliding along the beam does not count
    assert pt.miss_distance(x, ORIGIN, moved) == pytest.approx(offset, rel=1e-9)


def test_target_behind_the_beam_gives_distance_to_origin():
    x = np.array([0.0, 0.0, 0.0])  # beam along +x
    target = ORIGIN + np.array([-2.0, 0.5, 0.0])
    assert pt.miss_distance(x, ORIGIN, target) == pytest.approx(np.hypot(2.0, 0.5))


def test_miss_distance_is_vectorised():
    rng = np.random.default_rng(5)
    targets = rng.normal(size=(7, 3))
    angles = rng.normal(size=(7, 3))
    d = pt.miss_distance(angles, ORIGIN, targets)
    assert d.shape == (7,)
    assert d[3] == pytest.approx(pt.miss_distance(angles[3], ORIGIN, targets[3]))


@pytest.mark.parametrize("axis", [pt.E_X, (0.3, -0.2, 0.9)], ids=["e_x", "oblique"])
def test_miss_distance_equals_the_matrix_formula_on_broadcast_batches(axis):
    rng = np.random.default_rng(11)
    angles = rng.normal(0.0, 0.8, (50, 4, 3))
    origin = rng.normal(0.0, 0.1, (4, 3))
    targets = rng.normal(0.0, 2.0, (50, 4, 3))
    angles[2, 1] = np.nan
    a = np.asarray(axis) / np.linalg.norm(axis)
    b = rotation_matrix(angles) @ a
    d = targets - origin
    s = np.sum(d * b, -1)
    expected = np.where(s >= 0, np.linalg.norm(d - s[..., None] * b, axis=-1), np.linalg.norm(d, axis=-1))
    got = pt.miss_distance(angles, origin, targets, axis)
    assert got.shape == (50, 4)
    assert np.mean(s < 0) > 0.2, "the batch must include targets behind the beam"
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=1e-15)
    # A NaN pose projects nowhere: its miss is the distance to the origin, as for a target behind the beam.
    assert got[2, 1] == np.linalg.norm(d[2, 1])


@pytest.mark.parametrize(
    "axis, moves",
    [((1.0, 0.0, 0.0), True), ((0.0, 0.0, 1.0), False)],
    ids=["beam_e_x_moves_with_psi", "beam_e_z_ignores_psi"],
)
def test_beam_reading_psi(axis, moves):
    psi = np.linspace(-3.0, 3.0, 13)
    angles = np.stack([np.full_like(psi, 0.01), np.full_like(psi, 0.3), psi], -1)
    b = pt.beam_direction(angles, axis)
    spread = np.abs(b - b[0]).max()
    assert (spread > 0.5) if moves else (spread < 1e-12)


def test_beam_e_x_phi_tilts_and_psi_swings():
    b = pt.beam_direction(np.array([[0.0, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.2]]))
    assert abs(b[1, 2]) > 0.19 and abs(b[1, 1]) < 1e-12  # phi: up/down only
    assert abs(b[2, 1]) > 0.19 and abs(b[2, 2]) < 1e-12  # psi: sideways only


def test_pointing_rejects_target_at_origin():
    with pytest.raises(ValueError, match="coincides"):
        pt.pointing_angles(ORIGIN, ORIGIN)


def test_pointing_path_is_continuous_through_the_branch_hint():
    t = np.linspace(0, 4, 4001)
    smr = np.stack([1.2 * np.cos(0.1 * np.sin(0.2 * np.pi * t)), 0.12 * np.sin(0.2 * np.pi * t),
                    0.8 + 0.5 * np.sin(np.pi * t)], -1)
    origin = np.array([2.19, -0.141, 0.8])
    x = pt.pointing_angles_path(smr, origin, 0.01, initial=(0.01, 0.0, 3.0))
    assert np.abs(np.diff(x, axis=0)).max() < 0.01
    assert abs(x[0, 2] - 3.0) < 0.01
    assert pt.miss_distance(x, origin, smr).max() < 1e-12


@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.8, 0.5, 0.3)], ids=["e_x", "oblique"])
def test_pointing_rates_match_finite_differences(axis):
    def path(t):
        return np.stack([-2.2 + 1.2 * np.cos(0.1 * t), 0.3 * np.sin(t), 0.5 * np.sin(np.pi * t)], -1)

    t = np.linspace(0.0, 2.0, 2001)
    dt = t[1] - t[0]
    h = 1e-4
    p = path(t)
    v = (path(t + h) - path(t - h)) / (2 * h)
    a = (path(t + h) - 2 * p + path(t - h)) / h**2
    x = pt.pointing_angles_path(p, np.zeros(3), 0.01, axis, initial=(0.01, 0.0, 3.0))
    xd, xdd = pt.pointing_rates(x, p, v, a, np.zeros(3), axis)
    np.testing.assert_allclose((x[2:] - x[:-2]) / (2 * dt), xd[1:-1], atol=2e-5)
    np.testing.assert_allclose((x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2, xdd[1:-1], atol=5e-5)
    assert np.abs(xdd[:, 1]).max() > 1.0


def test_pointing_rates_with_moving_origin():
    target, vel, acc = np.array([1.0, 0.2, 0.4]), np.array([0.1, 0.0, -0.2]), np.zeros(3)
    origin_v = np.array([0.05, 0.02, 0.0])
    x = pt.pointing_angles(target, np.zeros(3), 0.0)
    a1 = pt.pointing_rates(x, target, vel, acc, np.zeros(3), origin_velocity=origin_v)
    a2 = pt.pointing_rates(x, target, vel - origin_v, acc, np.zeros(3))
    np.testing.assert_allclose(a1[0], a2[0])


# ----------------------------------------------------------------------- measurement


def test_spherical_round_trip():
    rng = np.random.default_rng(6)
    pts = rng.normal(size=(100, 3)) * 3
    origin = np.array([0.5, -1.0, 0.2])
    back = meas.cartesian_from_spherical(meas.spherical_from_cartesian(pts, origin), origin)
    np.testing.assert_allclose(back, pts, atol=1e-12)


def test_measurement_noise_is_seeded_and_sized():
    pts = np.tile([[5.0, 0.0, 0.0]], (20000, 1))
    noise = meas.TrackerNoise()
    a = meas.measure(pts, np.zeros(3), noise, np.random.default_rng(7))
    b = meas.measure(pts, np.zeros(3), noise, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    s_r, s_t = meas.noise_sigmas(5.0, noise)
    assert s_r == pytest.approx(5e-6 + 0.15e-6 * 5) and s_t == pytest.approx(7.5e-6 + 3e-6 * 5)
    assert np.std(a[:, 2]) == pytest.approx(s_r, rel=0.05)
    assert np.std(a[:, 1]) * 5.0 == pytest.approx(s_t, rel=0.05)
    assert np.std(a[:, 0]) * 5.0 == pytest.approx(s_t, rel=0.05)


def test_measurement_without_noise_is_exact():
    pts = np.array([[1.0, 2.0, 3.0]])
    out = meas.measure(pts, np.zeros(3), meas.TrackerNoise(enabled=False), np.random.default_rng(0))
    np.testing.assert_array_equal(out, meas.spherical_from_cartesian(pts))


# ------------------------------------------------------------------------ references

EULER_TASKS = ["regulation", "tracking", "paper_literal"]
POSITION_TASKS = ["circle", "swing3d", "letter_m"]


def _load_task(name, **over):
    cfg = OmegaConf.load(CONF / "task" / f"{name}.yaml")
    cfg.duration = 4.0
    for k, v in over.items():
        cfg[k] = v
    return cfg


def _reference(name, **over):
    names = ref.EULER_NAMES if name in EULER_TASKS else ref.POSE6_NAMES
    return ref.make_reference(_load_task(name, **over), names)


def _assert_derivatives(r, acc_atol=None):
    dt = r.t[1] - r.t[0]
    # Away from the step at t = 0 and the ramp's kink at t = 1 s.
    tc = r.t[1:-1]
    keep = (tc > 3 * dt) & (np.abs(tc - 1.0) > 3 * dt)
    for val, der, atol in ((r.x_d, r.xdot_d, None), (r.xdot_d, r.xddot_d, acc_atol)):
        fd = (val[2:] - val[:-2]) / (2 * dt)
        atol = atol if atol is not None else 2e-4 * max(1.0, np.abs(der).max())
        np.testing.assert_allclose(fd[keep], der[1:-1][keep], atol=atol)
    assert np.abs(r.xdot_d).max() > 0.0


@pytest.mark.parametrize("name", EULER_TASKS + POSITION_TASKS)
def test_reference_derivatives_match_finite_differences(name):
    if name == "tracking":
        # A perfectly tracking arm: a smooth SMR path, so the pointing chain is tested exactly.
        tr = arm_sim.ideal_trajectory(welding(), 4.0)
        _assert_derivatives(ref.make_reference(_load_task(name), arm_trajectory=tr))
        tr_pt = ref.make_reference(_load_task(name, psi_source="pointing"), arm_trajectory=tr)
        _assert_derivatives(tr_pt)
        return
    _assert_derivatives(_reference(name))


@pytest.mark.parametrize("name", ["tracking", "circle"])
def test_evaluating_a_grid_again_gives_the_same_samples_and_a_copy(name):
    r = _reference(name)
    t = np.arange(0.0, 2.0, 1e-3)
    expected = _reference(name).evaluate(t)  # another instance, which shares nothing with r
    first = r.evaluate(t)
    first[0][:] = np.nan  # a caller's edit must not reach the next evaluation
    for again, want in zip(r.evaluate(t.copy()), expected):
        np.testing.assert_array_equal(again, want)
    assert not np.array_equal(r.evaluate(t + 5e-4)[0], expected[0])


def test_tracking_derivatives_with_the_simulated_arm():
    # The arm's torque is held over each step, so its acceleration jumps by about
    # dt * jerk (15 rad/s^3 here) at every sample: the second derivative agrees to O(dt).
    _assert_derivatives(_reference("tracking", psi_source="pointing"), acc_atol=0.02)


@pytest.mark.parametrize("name", EULER_TASKS + POSITION_TASKS)
def test_evaluate_matches_the_grid(name):
    r = _reference(name)
    idx = np.array([5, 777, 2500, 3999])
    x, xd, xdd = r.evaluate(r.t[idx])
    np.testing.assert_allclose(x, r.x_d[idx], atol=1e-12)
    np.testing.assert_allclose(xd, r.xdot_d[idx], atol=1e-9)
    x1, _, _ = r.evaluate(float(r.t[idx[1]]))
    assert x1.shape == (r.n_dof,)
    # Between samples the evaluation lies between its neighbours' values (smooth signals).
    xm, _, _ = r.evaluate(r.t[idx] + 0.5 * (r.t[1] - r.t[0]))
    lo = np.minimum(r.x_d[idx], r.x_d[idx + 1]) - 1e-6
    hi = np.maximum(r.x_d[idx], r.x_d[idx + 1]) + 1e-6
    assert np.all((xm >= lo) & (xm <= hi))


def test_regulation_step_and_ramp():
    r = _reference("regulation")
    i_phi, i_psi, i_om = r.index("phi"), r.index("psi"), r.index("omega")
    assert np.all(r.x_d[:, i_phi] == 1.0) and np.all(r.xdot_d[:, i_phi] == 0.0)
    assert np.all(r.x_d[:, i_om] == 0.01)
    k1 = int(round(1.0 / (r.t[1] - r.t[0])))
    assert r.x_d[k1, i_psi] == pytest.approx(3.0) and r.x_d[-1, i_psi] == pytest.approx(3.0)
    assert r.xdot_d[k1 - 1, i_psi] == pytest.approx(3.0) and r.xdot_d[k1, i_psi] == 0.0
    assert np.all(r.xddot_d == 0.0)


@pytest.mark.parametrize("name", EULER_TASKS)
def test_scaled_option_shrinks_psi(name):
    r = _reference(name, scaled=True)
    assert r.x_d[:, r.index("psi")].max() == pytest.approx(_load_task(name).scaled_psi_amplitude)
    assert r.x_d[:, r.index("psi")].max() < 0.3


@pytest.mark.parametrize("name", ["regulation", "tracking"])
def test_scaled_task_files_are_the_scaled_option(name):
    from lt.config import load_group_yaml

    scaled = load_group_yaml("task", f"{name}_scaled")
    task = ref.task_from_config(scaled)
    assert task.name == f"{name}_scaled" and task.scaled and task.allow_singular_start
    plain = dict(load_group_yaml("task", name), scaled=True, duration=4.0)
    a = ref.make_reference(dict(scaled, duration=4.0))
    b = ref.make_reference(plain)
    np.testing.assert_allclose(a.x_d, b.x_d)
    assert a.task == f"{name}_scaled" and a.allow_singular_start


def test_tracking_phi_is_about_half_a_sine():
    r = _reference("tracking")
    phi = r.x_d[:, r.index("phi")]
    assert 0.4 < phi.max() < 0.55 and -0.55 < phi.min() < -0.4
    assert np.corrcoef(phi, np.sin(np.pi * r.t))[0, 1] > 0.99


def test_tracking_psi_pointing_puts_the_beam_on_the_smr():
    task = _load_task("tracking", psi_source="pointing")
    tr = arm_sim.smr_trajectory(welding(), 4.0)
    r = ref.make_reference(task, arm_trajectory=tr)
    miss = pt.miss_distance(r.x_d, np.array(task.tracker_origin), tr.position)
    assert miss.max() < 1e-9


@pytest.mark.parametrize("name", EULER_TASKS)
def test_euler_tasks_hold_position_for_6dof(name):
    r3 = _reference(name)
    r6 = ref.make_reference(_load_task(name), ref.POSE6_NAMES)
    for k in ("x", "y", "z"):
        assert np.all(r6.x_d[:, r6.index(k)] == 0.0) and np.all(r6.xdot_d[:, r6.index(k)] == 0.0)
    for k in ref.EULER_NAMES:
        np.testing.assert_allclose(r6.x_d[:, r6.index(k)], r3.x_d[:, r3.index(k)])


def test_circle_geometry():
    r = _reference("circle")
    xy = r.x_d[:, :2]
    np.testing.assert_allclose(np.linalg.norm(xy, axis=-1), 0.02, atol=1e-12)
    np.testing.assert_allclose(r.x_d[:, 2], 0.05)
    np.testing.assert_allclose(r.x_d[:, 3:], 0.0)


def test_letter_m_visits_waypoints_with_continuous_motion():
    task = _load_task("letter_m", duration=20.0)
    r = ref.make_reference(task, ref.POSE6_NAMES)
    wps = np.array(OmegaConf.to_container(task.waypoints))
    for i, w in enumerate(wps):
        k = int(round(i * 2.0 / task.dt))
        np.testing.assert_allclose(r.x_d[k, :3], w, atol=1e-12)
        np.testing.assert_allclose(r.xdot_d[k, :3], 0.0, atol=1e-12)
    assert np.abs(np.diff(r.xdot_d, axis=0)).max() < 1e-4
    assert np.abs(np.diff(r.xddot_d, axis=0)).max() < 1e-3


def test_position_task_needs_a_6dof_robot():
    with pytest.raises(ValueError, match="6-dof"):
        ref.make_reference(_load_task("circle"), ref.EULER_NAMES)


# ----------------------------------------------------------------------- disturbance


def test_floor_disturbance_values_and_weights():
    d = disturbance_from_config(OmegaConf.load(CONF / "disturbance" / "floor_5hz.yaml"))
    assert d.injection == "generalised_force"
    t = np.array([0.0, 0.05, 0.1])
    p = d.evaluate(t, ref.EULER_NAMES)
    np.testing.assert_allclose(p[:, 0], 0.1 * np.sin(2 * np.pi * 5 * t))
    np.testing.assert_allclose(p, p[:, :1].repeat(3, axis=1))
    w = Disturbance(kind="sinusoid", weights={"phi": 2.0, "omega": 0.0})
    pw = w.evaluate(0.05, ref.EULER_NAMES)
    np.testing.assert_allclose(pw, [0.0, 0.2, 0.1])
    none = disturbance_from_config(OmegaConf.load(CONF / "disturbance" / "none.yaml"))
    assert np.all(none.evaluate(t, ref.EULER_NAMES) == 0.0)


def _com(robot, x):
    """Platform centre of mass in the base frame, m, written out independently."""
    x = np.atleast_2d(x)
    Re = rotation_matrix(x[:, -3:]) @ np.asarray(robot.params.com_offset)
    origin = np.array([0.0, 0.0, robot.params.h]) if robot.kind == "3sps" else x[:, :3]
    return origin + Re


def _base_motion_potential(robot, x, a):
    """V = m a . r_com (+ sliders m_s a . (a_i + d_i u_i)): the fictitious-force potential, J."""
    V = robot.params.platform_mass * _com(robot, x) @ a
    m_s = getattr(robot.params, "slider_mass", 0.0)
    if m_s:
        d = robot.inverse_kinematics(np.atleast_2d(x))
        V = V + m_s * (d * (robot.slider_axes @ a)).sum(axis=1)
    return V


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("3sps", {"com_offset": (0.01, -0.02, 0.03)}),
        ("6pus", {}),
        ("6pus", {"slider_mass": 0.614}),
    ],
    ids=["3sps_com_offset", "6pus", "6pus_sliders"],
)
def test_base_motion_force_is_minus_the_potential_gradient(name, overrides):
    import lt.robots

    robot = lt.robots.make(name, **overrides)
    d = Disturbance(kind="base_motion", amplitude=0.3, direction=(0.3, -0.5, 0.8))
    t = 0.04
    a = d.acceleration(t)
    rng = np.random.default_rng(3)
    x = robot.home_pose + rng.uniform(-1, 1, (5, robot.n_dof)) * np.r_[[0.01] * (robot.n_dof - 3), [0.1] * 3]
    Q = robot.base_acceleration_force(t, x, a)
    h = 1e-6
    grad = np.stack(
        [(_base_motion_potential(robot, x + h * e, a) - _base_motion_potential(robot, x - h * e, a)) / (2 * h)
         for e in np.eye(robot.n_dof)], -1,
    )
    np.testing.assert_allclose(Q, -grad, atol=1e-8)
    assert np.abs(Q).max() > 1e-4  # not vacuous
    if name == "6pus" and not overrides:
        np.testing.assert_allclose(Q[:, :3], -robot.params.platform_mass * np.broadcast_to(a, (5, 3)), atol=1e-14)


def test_balanced_wrist_does_not_feel_base_motion():
    import lt.robots

    robot = lt.robots.make("3sps")  # com_offset = 0: the centre of mass sits at P
    d = disturbance_from_config(OmegaConf.load(CONF / "disturbance" / "base_motion.yaml"))
    x = np.array([[0.01, 0.3, 0.2], [0.2, -0.4, 1.0]])
    assert np.all(robot.base_acceleration_force(0.05, x, d.acceleration(0.05)) == 0.0)
    np.testing.assert_allclose(d.acceleration(0.05), [0.0, 0.0, 0.1 * np.sin(np.pi / 2)])
    with pytest.raises(ValueError, match="base_acceleration_force"):
        d.evaluate(0.05, robot.pose_names)


# -------------------------------------------------------------------- bad parameters


def _with(name, **over):
    cfg = OmegaConf.to_container(OmegaConf.load(CONF / "task" / f"{name}.yaml"))
    cfg.update(over)
    return cfg


BAD = [
    ("negative_duration", lambda: ref.task_from_config(_with("regulation", duration=-1.0)), "task.duration"),
    ("zero_dt", lambda: ref.task_from_config(_with("circle", dt=0.0)), "task.dt"),
    ("unknown_task", lambda: ref.task_from_config({"name": "zigzag"}), "task.name"),
    ("unknown_key", lambda: ref.task_from_config(_with("regulation", psi_amplitud=1.0)), "task.psi_amplitud"),
    ("ramp_time", lambda: ref.task_from_config(_with("tracking", ramp_time=0.0)), "task.ramp_time"),
    ("psi_source", lambda: ref.task_from_config(_with("tracking", psi_source="magic")), "task.psi_source"),
    ("circle_period", lambda: ref.task_from_config(_with("circle", period=-4.0)), "task.period"),
    (
        "waypoint_outside_box",
        lambda: ref.task_from_config(
            _with("letter_m", waypoints=[[0.0, 0.0, 0.05], [0.2, 0.0, 0.05]])
        ),
        r"task.waypoints\[1\]",
    ),
    ("noise_sigma", lambda: meas.noise_from_config({"distance_sigma": -1e-6}), "measurement.distance_sigma"),
    (
        "noise_sigma_per_m",
        lambda: meas.TrackerNoise(transverse_sigma_per_m=-1.0),
        "measurement.transverse_sigma_per_m",
    ),
    ("arm_p", lambda: welding(p=(0.1, 0.76, 0.87, 3.04, 0.87)), "arm.p"),
    ("arm_dt", lambda: arm.arm_from_config({"dt": -0.001}), "arm.dt"),
    ("arm_reach", lambda: welding(reach=2.0), "arm.reach"),
    ("arm_unknown", lambda: arm.arm_from_config({"lenghts": 1}), "arm.lenghts"),
    ("drift", lambda: arm.ArmDrift(joint_offsets=(0.0, 0.1)), "drift.joint_offsets"),
    ("disturbance_freq", lambda: Disturbance(kind="sinusoid", frequency=-5.0), "disturbance.frequency"),
    ("injection", lambda: disturbance_from_config({"injection": "reference"}), "disturbance.injection"),
    ("sim_duration", lambda: arm_sim.simulate_arm(welding(), -1.0), "duration"),
    ("arm_force_limit", lambda: welding(force_limit=0.0), "arm.force_limit"),
    ("arm_controller_gains", lambda: welding(controller={"scheme": "fsmc", "gains": {}}), "arm.controller.gains"),
    ("arm_controller_scheme", lambda: arm.arm_from_config({"controller": {"gains": {"arm": {}}}}), "arm.controller.scheme"),
    (
        "arm_controller_lam",
        lambda: arm_sim.arm_controller(welding(controller={**welding().controller, "gains": {"arm": {"lam": -1.0}}})),
        "lam",
    ),
    ("base_motion_direction", lambda: Disturbance(kind="base_motion", direction=(0.0, 0.0, 0.0)), "disturbance.direction"),
    (
        "base_motion_injection",
        lambda: Disturbance(kind="base_motion", injection="actuator_force"),
        "disturbance.injection",
    ),
    ("disturbance_kind", lambda: disturbance_from_config({"kind": "earthquake"}), "disturbance.kind"),
    (
        "allow_singular_start",
        lambda: ref.task_from_config(_with("tracking", allow_singular_start="yes")),
        "task.allow_singular_start",
    ),
]


@pytest.mark.parametrize("build, key", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_parameters_raise_naming_the_key(build, key):
    with pytest.raises(ValueError, match=key):
        build()
