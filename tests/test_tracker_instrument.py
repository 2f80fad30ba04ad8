"""The robot as the instrument, and the MPE fit (lt.tracker.instrument, lt.tracker.accuracy)."""

import numpy as np
import pytest

import lt.robots
from lt.tracker.accuracy import measure_mpe
from lt.tracker.instrument import CommercialInstrument, RobotInstrument
from lt.tracker.settings import (
    AccuracySettings,
    DetectorSpec,
    DistanceMeterSpec,
    GeometrySpec,
    SensorSpec,
    tracker_from_config,
)
from lt.tasks.measurement import DISTANCE_MPE, TRANSVERSE_MPE

BASE = (-1.7402, -0.5960, 0.7940)
ROBOTS = ["3sps", "6pus"]


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return lt.robots.make(request.param)


def ideal(robot):
    return RobotInstrument(robot, BASE, SensorSpec(0.0, 0.0), GeometrySpec(0.0, 0.0, 0.0), DetectorSpec(0.0),
                           DistanceMeterSpec(0.0, 0.0))


def poses(robot, n=50, seed=0):
    rng = np.random.default_rng(seed)
    ang = np.stack([np.full(n, 0.01), rng.uniform(-0.25, 0.25, n), rng.uniform(0.1, 0.28, n)], -1)
    return np.concatenate([np.broadcast_to(robot.home_pose[:3], (n, 3)), ang], 1) if robot.n_dof == 6 else ang


def test_built_actuators_of_the_nominal_geometry_are_the_robots_ik(robot):
    x = poses(robot)
    nominal = robot.draw_built_joints(np.random.default_rng(0), len(x), 0.0, 0.0)
    np.testing.assert_allclose(robot.built_actuators(x, nominal), robot.inverse_kinematics(x), atol=1e-13)


def test_ideal_instrument_measures_exactly(robot):
    inst = ideal(robot)
    x = poses(robot)
    rng = np.random.default_rng(1)
    b = inst.beam_origin(x)
    # SMRs 1-10 m along the beam and up to 0.8 mm off it (what the detector reads).
    from lt.rotations import rotation_matrix
    from lt.tracker.accuracy import transverse_offsets

    d = rotation_matrix(x[:, -3:]) @ np.array([1.0, 0.0, 0.0])
    smr = b + rng.uniform(1, 10, len(x))[:, None] * d + transverse_offsets(d, np.full(len(x), 8e-4), rng)
    np.testing.assert_allclose(inst.measure(x, smr, rng, None), smr, atol=1e-12)


def test_pointing_puts_the_beam_on_the_target(robot):
    inst = ideal(robot)
    target = np.array([[1.2, 0.05, 0.9], [1.0, -0.1, 0.4]])
    x = inst.pose_for(target)
    from lt.tracker.verdict import miss_at_smr

    assert np.all(miss_at_smr(inst, x, target) < 1e-12)


def test_geometric_errors_move_the_measurement(robot):
    inst = RobotInstrument(robot, BASE, SensorSpec(0.0, 0.0), GeometrySpec(10e-6, 0.0, 0.0), DetectorSpec(0.0),
                           DistanceMeterSpec(0.0, 0.0))
    x = poses(robot, 20)
    from lt.rotations import rotation_matrix

    smr = inst.beam_origin(x) + 3.0 * rotation_matrix(x[:, -3:]) @ np.array([1.0, 0.0, 0.0])
    g = inst.draw_geometry(np.random.default_rng(2), 1).take(np.zeros(20, dtype=int))
    err = np.linalg.norm(inst.measure(x, smr, np.random.default_rng(3), g) - smr, axis=-1)
    assert np.all(err > 1e-7)


def test_no_noise_no_geometry_gives_mpe_zero(robot):
    inst = ideal(robot)
    fit = measure_mpe(inst, inst, AccuracySettings(n_points=200, n_geometries=3), np.random.default_rng(0))
    for v in (fit.a_m, fit.b, fit.radial_a_m, fit.radial_b):
        assert abs(v) < 1e-11


def test_commercial_budget_comes_back_through_the_fit():
    # The budget's 1-sigma is half its MPE, and the 95th percentile of |e| is 1.96 sigma.
    inst = RobotInstrument(lt.robots.make("6pus"), BASE)
    com = CommercialInstrument(inst)
    fit = measure_mpe(com, inst, AccuracySettings(n_points=20000, n_geometries=5), np.random.default_rng(7))
    assert fit.a_m == pytest.approx(TRANSVERSE_MPE[0], rel=0.10)
    assert fit.b == pytest.approx(TRANSVERSE_MPE[1], rel=0.10)
    assert fit.radial_a_m == pytest.approx(DISTANCE_MPE[0], rel=0.10)
    assert fit.radial_b == pytest.approx(DISTANCE_MPE[1], rel=0.10)


def test_sensor_noise_grows_the_transverse_error_with_range(robot):
    inst = RobotInstrument(robot, BASE, SensorSpec(0.0, 1e-6), GeometrySpec(0.0, 0.0, 0.0), DetectorSpec(0.0),
                           DistanceMeterSpec(0.0, 0.0))
    fit = measure_mpe(inst, inst, AccuracySettings(n_points=300, n_geometries=2), np.random.default_rng(0))
    assert fit.b > 0 and fit.transverse_m[-1] > 3 * fit.transverse_m[0]


@pytest.mark.parametrize(
    "cfg, key",
    [({"lock_radius_mm": -1}, "tracker.lock_radius_mm"),
     ({"sensors": {"noise": 1}}, "tracker.sensors.noise"),
     ({"accuracy": {"range_m": [5, 1]}}, "tracker.accuracy.range_m"),
     ({"calibration": {"parameters": ["joint_offset_q9"]}}, "tracker.calibration.parameters"),
     ({"commercial": {"bogus": 1}}, "measurement.bogus"),
     ({"lock_radiu_mm": 1}, "tracker.lock_radiu_mm")],
    ids=["radius", "unknown-sensor-key", "range", "parameter", "commercial-key", "typo"],
)
def test_bad_config_names_the_key(cfg, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        tracker_from_config(cfg)


def test_default_yaml_matches_the_dataclass_defaults():
    from lt.config import load_group_yaml
    from lt.tracker.settings import TrackerSettings

    assert tracker_from_config(load_group_yaml("tracker", "default")) == TrackerSettings(
        adm=DistanceMeterSpec(source=load_group_yaml("tracker", "default")["adm"]["source"]))


@pytest.mark.parametrize("kind", ["robot", "commercial"])
def test_instrument_contract(robot, kind):
    inst = RobotInstrument(robot, BASE)
    meas = inst if kind == "robot" else CommercialInstrument(inst)
    x = poses(robot, 40)
    from lt.rotations import rotation_matrix

    smr = inst.beam_origin(x) + 4.0 * rotation_matrix(x[:, -3:]) @ np.array([1.0, 0.0, 0.0])

    def run(seed):
        rng = np.random.default_rng(seed)
        g = meas.draw_geometry(rng, 2)
        g = None if g is None else g.take(np.arange(40) % 2)
        return meas.measure(x, smr, rng, g)

    a, b, c = run(0), run(0), run(1)
    assert a.shape == (40, 3) and np.all(np.isfinite(a))
    np.testing.assert_array_equal(a, b)          # seeded: reproducible
    assert not np.array_equal(a, c)              # and the seed matters
    assert np.all(np.linalg.norm(a - smr, axis=-1) < 0.05)   # errors are small next to 4 m


def test_mpe_fit_on_errors_with_a_known_percentile():
    from lt.tracker.accuracy import PointErrors, fit_mpe

    s = AccuracySettings(n_bins=9)
    centres = np.linspace(1.5, 9.5, 9)
    u = np.linspace(-1.0, 1.0, 201)   # |u| has its 95th percentile at 0.95
    L = np.repeat(centres, u.size)
    scale = np.repeat(20e-6 + 4e-6 * centres, u.size)
    e = scale * np.tile(u, centres.size)
    fit = fit_mpe(PointErrors(L, np.stack([e, e], -1), 0.5 * e), s)
    q95 = np.percentile(np.abs(u), 95.0)
    assert fit.a_m == pytest.approx(q95 * 20e-6, rel=1e-9)
    assert fit.b == pytest.approx(q95 * 4e-6, rel=1e-9)
    assert fit.radial_a_m == pytest.approx(0.5 * q95 * 20e-6, rel=1e-9)


def test_miss_at_smr_agrees_with_the_pointing_module(robot):
    from lt.tasks.pointing import miss_distance_pose
    from lt.tracker.verdict import miss_at_smr

    inst = RobotInstrument(robot, BASE)
    x = poses(robot, 30)
    smr = np.random.default_rng(3).normal([1.2, 0.0, 0.8], 0.3, (30, 3))
    rel = x.copy()
    if robot.n_dof == 6:
        rel[:, :3] -= robot.home_pose[:3]   # pointing takes positions relative to home
    np.testing.assert_allclose(miss_at_smr(inst, x, smr), miss_distance_pose(rel, BASE, smr), atol=1e-12)
