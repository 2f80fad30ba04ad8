"""Calibrating the welding arm with a tracker (lt.tracker.calibration, lt.tracker.arm_job)."""

import numpy as np
import pytest

import lt.robots
from lt.tasks.serial_arm import ArmDrift, arm_from_config, end_effector_position
from lt.tracker.arm_job import calibrate_arm, detection_limits, measure_arm, noise_model
from lt.tracker.calibration import (
    ARM_PARAMETERS,
    NoiseModel,
    UnobservableParameter,
    arm_jacobian,
    arm_points,
    calibration_poses,
    identify,
)
from lt.tracker.instrument import CommercialInstrument, RobotInstrument
from lt.tracker.settings import CalibrationSettings, DetectorSpec, DistanceMeterSpec, GeometrySpec, SensorSpec

BASE = (-1.7402, -0.5960, 0.7940)
CFG = arm_from_config(None)
THETA = np.array([9e-4, -7e-4, 1.2e-3, 3e-4, -2e-4])


@pytest.fixture(scope="module")
def robot():
    return lt.robots.make("6pus")


def poses(n=30, seed=0):
    return calibration_poses(CFG, (0.9, 1.5), (-0.5, 0.5), (-0.1, 0.1), n, np.random.default_rng(seed))


def test_points_are_the_drifted_arms():
    # The model is serial_arm's kinematics with the drift added where ArmDrift adds it.
    yaw, q = poses()
    d = ArmDrift(joint_offsets=tuple(THETA[:3]), link_length_errors=tuple(THETA[3:]))
    ref = end_effector_position(yaw + d.joint_offsets[0], q + np.array(d.joint_offsets[1:]),
                                np.add(CFG.link_lengths, d.link_length_errors), CFG.shoulder_height)
    np.testing.assert_allclose(arm_points(yaw, q, THETA, CFG), ref, atol=1e-15)


def test_jacobian_matches_finite_differences():
    yaw, q = poses()
    h = 1e-6
    fd = np.stack([(arm_points(yaw, q, THETA + h * e, CFG) - arm_points(yaw, q, THETA - h * e, CFG)) / (2 * h)
                   for e in np.eye(5)], -1)
    np.testing.assert_allclose(arm_jacobian(yaw, q, THETA, CFG), fd, atol=1e-8)


def test_no_noise_no_geometry_recovers_the_drift_exactly(robot):
    inst = RobotInstrument(robot, BASE, SensorSpec(0.0, 0.0), GeometrySpec(0.0, 0.0, 0.0), DetectorSpec(0.0),
                           DistanceMeterSpec(0.0, 0.0))
    check = calibrate_arm(inst, inst, CFG, CalibrationSettings(), np.random.default_rng(0),
                          mpe=_flat_mpe(1e-6), theta_true=THETA, offset_pool=np.array([5e-4]))
    np.testing.assert_allclose(check.result.estimate, THETA, atol=1e-11)
    assert check.error_after_m.max() < 1e-10 < 1e-4 < check.error_before_m.min()


def _flat_mpe(sigma):
    from lt.tracker.accuracy import MpeFit

    z = np.zeros(2)
    return MpeFit(1.96 * sigma, 0.0, 1.96 * sigma, 0.0, z, z, z)


def test_drift_lies_in_its_95_interval_in_at_least_90_percent_of_seeds(robot):
    inst = RobotInstrument(robot, BASE)
    com = CommercialInstrument(inst)
    settings = CalibrationSettings()
    inside = []
    for seed in range(100):
        check = calibrate_arm(com, inst, CFG, settings, np.random.default_rng(seed), theta_true=THETA)
        z = (check.result.estimate - THETA) / check.result.standard_errors
        inside.append(np.abs(z) <= 1.959964)
    coverage = np.mean(inside, axis=0)
    assert np.all(coverage >= 0.90), dict(zip(ARM_PARAMETERS, coverage))


def test_a_path_that_cannot_observe_parameters_names_them():
    # Only the base yaw moves: the planar parameters are confounded, the yaw offset is not.
    yaw = np.linspace(-0.1, 0.1, 20)
    q = np.tile([[0.2, -0.7]], (20, 1))
    noise = NoiseModel(np.tile([1.0, 0.0, 0.0], (20, 1)), np.full(20, 1e-5), np.full(20, 1e-5))
    with pytest.raises(UnobservableParameter) as info:
        identify(arm_points(yaw, q, THETA, CFG), yaw, q, CFG, ARM_PARAMETERS, noise)
    msg = str(info.value)
    for name in ARM_PARAMETERS[1:]:
        assert name in msg
    assert "joint_offset_yaw" not in msg


def test_the_same_path_observes_the_yaw_offset_alone():
    yaw = np.linspace(-0.1, 0.1, 20)
    q = np.tile([[0.2, -0.7]], (20, 1))
    noise = NoiseModel(np.tile([1.0, 0.0, 0.0], (20, 1)), np.full(20, 1e-5), np.full(20, 1e-5))
    theta = np.array([9e-4, 0, 0, 0, 0])
    r = identify(arm_points(yaw, q, theta, CFG), yaw, q, CFG, ("joint_offset_yaw",), noise)
    assert r.estimate[0] == pytest.approx(9e-4, abs=1e-12)


def test_linearised_detection_shift_matches_the_lm_fit(robot):
    # The detection limit moves the no-drift estimate by the drift's exact effect; the LM
    # fit of a drifted measurement must give the same estimate to within a small part of sigma.
    inst = RobotInstrument(robot, BASE)
    com = CommercialInstrument(inst)
    yaw, q = poses()
    theta = np.array([0.0, 3e-5, 0.0, 0.0, 0.0])
    rng0, rng1 = np.random.default_rng(5), np.random.default_rng(5)
    m0, _, origin = measure_arm(com, inst, yaw, q, np.zeros(5), CFG, rng0)
    m1, _, _ = measure_arm(com, inst, yaw, q, theta, CFG, rng1)
    noise = noise_model(com, origin, m0, None)
    r0 = identify(m0, yaw, q, CFG, ARM_PARAMETERS, noise)
    r1 = identify(m1, yaw, q, CFG, ARM_PARAMETERS, noise)
    np.testing.assert_allclose(r1.estimate - r0.estimate, theta, atol=0.02 * r0.standard_errors.min())


def test_detection_limit_scales_with_the_noise(robot):
    from lt.tasks.measurement import TrackerNoise

    inst = RobotInstrument(robot, BASE)
    settings = CalibrationSettings(n_detection_draws=400)
    lim1 = detection_limits(CommercialInstrument(inst), inst, CFG, settings, np.random.default_rng(0))
    quiet = TrackerNoise(2.5e-6, 0.075e-6, 3.75e-6, 1.5e-6)
    lim2 = detection_limits(CommercialInstrument(inst, quiet), inst, CFG, settings, np.random.default_rng(0))
    for name in ARM_PARAMETERS:
        # Half the noise everywhere: half the limit (the same draws, so nearly exactly).
        assert lim2[name] == pytest.approx(0.5 * lim1[name], rel=0.03)
        # For Gaussian noise the limit is about (1.96 + 1.645) sigma.
    r = calibrate_arm(CommercialInstrument(inst), inst, CFG, settings, np.random.default_rng(0))
    for name, se in zip(ARM_PARAMETERS, r.result.standard_errors):
        assert lim1[name] == pytest.approx(3.6 * se, rel=0.25)


@pytest.mark.slow
def test_detection_limit_against_a_full_monte_carlo(robot):
    # At the detection limit of joint_offset_q1, fitting every draw by LM must detect the
    # drift about 95 % of the time, and raise a false alarm about 5 % of the time without it.
    inst = RobotInstrument(robot, BASE)
    com = CommercialInstrument(inst)
    settings = CalibrationSettings(n_detection_draws=400)
    limit = detection_limits(com, inst, CFG, settings, np.random.default_rng(11))["joint_offset_q1"]
    yaw, q = calibration_poses(CFG, settings.reach_m, settings.height_m, settings.yaw_rad, settings.n_poses,
                               np.random.default_rng(11))   # the same path: the first draw of that seed
    k = ARM_PARAMETERS.index("joint_offset_q1")

    def z_scores(theta, seed, n=400):
        rng = np.random.default_rng(seed)
        out = []
        for _ in range(n):
            m, _, origin = measure_arm(com, inst, yaw, q, theta, CFG, rng)
            r = identify(m, yaw, q, CFG, ARM_PARAMETERS, noise_model(com, origin, m, None))
            out.append(r.estimate[k] / r.standard_errors[k])
        return np.abs(out)

    c = np.quantile(z_scores(np.zeros(5), 100), 0.95)
    theta = np.zeros(5)
    theta[k] = limit
    detected = np.mean(z_scores(theta, 200) > c)
    assert detected == pytest.approx(0.95, abs=0.04)
    assert np.mean(z_scores(np.zeros(5), 300) > c) == pytest.approx(0.05, abs=0.04)
