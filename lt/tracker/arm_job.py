"""The job: an instrument calibrates the welding arm, and how small a drift it detects.

``calibrate_arm`` measures the drifted arm's SMR at the calibration poses (the tracker
pointing at each, off by a servo miss the detector reads), identifies the drift
(``lt.tracker.calibration.identify``) and compares the arm's position error on held-out
poses before and after, ISO 9283 style: the distance between where the arm's model puts
the SMR and where it is, mean and max over the poses.

``detection_limits`` is the smallest drift of one parameter that the test
|theta_k / sigma_k| > c detects with probability ``detection``, where c is set from a
seeded Monte Carlo without drift so that the false-alarm rate is ``false_alarm``. Each
draw is a new built instrument with new noise. The estimator is the linearised
(Gauss-Newton) solution at the nominal arm, which the LM fit reaches for drifts this
small; a drift moves the estimate by its exact effect through the arm's kinematics, while
the instrument's error is taken as unchanged by the micro-radian change of pointing this
causes (``tests/test_tracker_calibration.py`` checks this against full simulation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lt.tasks.measurement import noise_sigmas
from lt.tasks.serial_arm import ArmConfig
from lt.tracker.accuracy import MpeFit, transverse_offsets
from lt.tracker.calibration import (
    ARM_PARAMETERS,
    CalibrationResult,
    NoiseModel,
    arm_jacobian,
    arm_points,
    calibration_poses,
    identifiability,
    identify,
)
from lt.tracker.instrument import CommercialInstrument, RobotInstrument
from lt.tracker.settings import CalibrationSettings

__all__ = ["ArmCheck", "noise_model", "measure_arm", "calibrate_arm", "detection_limits", "true_drift"]

#: |e| at the 95th percentile of a Gaussian, in sigmas: turns an MPE into a 1-sigma.
Z95 = 1.959963984540054


def true_drift(settings: CalibrationSettings) -> np.ndarray:
    """The five drift parameters (``ARM_PARAMETERS`` order) of the settings."""
    return np.array([*settings.joint_offsets_rad, *settings.link_length_errors_m])


def noise_model(instrument, origin, points, mpe: MpeFit | None) -> NoiseModel:
    """The instrument's 1-sigma noise at each point: the commercial budget exactly, the
    robot's from its MPE fit (MPE / 1.96, floored at 1 nm)."""
    d = np.asarray(points) - np.asarray(origin)
    L = np.linalg.norm(d, axis=-1)
    los = d / L[:, None]
    if isinstance(instrument, CommercialInstrument):
        s_r, s_t = noise_sigmas(L, instrument.noise)
    else:
        if mpe is None:
            raise ValueError("the robot instrument's noise model needs its MPE fit")
        s_t = (mpe.a_m + mpe.b * L) / Z95
        s_r = (mpe.radial_a_m + mpe.radial_b * L) / Z95
    return NoiseModel(los, np.maximum(s_r, 1e-9), np.maximum(s_t, 1e-9))


def measure_arm(instrument, robot_instrument: RobotInstrument, yaw, q, theta, cfg: ArmConfig,
                rng: np.random.Generator, offset_pool=None, geometry=None):
    """Tracker readings (n, 3) m of the arm's SMR with error parameters ``theta`` (5,).

    Returns (measured, true points, beam origins), each (n, 3) m.
    """
    truth = arm_points(yaw, q, theta, cfg)
    n = len(truth)
    base = np.asarray(robot_instrument.tracker_base, dtype=float)
    los = truth - base
    los /= np.linalg.norm(los, axis=-1, keepdims=True)
    pool = np.zeros(1) if offset_pool is None or len(offset_pool) == 0 else np.asarray(offset_pool, dtype=float)
    aim = truth - transverse_offsets(los, rng.choice(pool, n), rng)
    poses = robot_instrument.pose_for(aim)
    return instrument.measure(poses, truth, rng, geometry), truth, instrument.beam_origin(poses)


@dataclass(frozen=True, eq=False)
class ArmCheck:
    """One instrument's calibration of the arm: the fit and the held-out errors (m)."""

    result: CalibrationResult
    truth: np.ndarray
    error_before_m: np.ndarray
    error_after_m: np.ndarray


def _poses(cfg, settings, rng, n):
    return calibration_poses(cfg, settings.reach_m, settings.height_m, settings.yaw_rad, n, rng)


def calibrate_arm(instrument, robot_instrument, cfg: ArmConfig, settings: CalibrationSettings,
                  rng: np.random.Generator, mpe: MpeFit | None = None, offset_pool=None,
                  theta_true=None) -> ArmCheck:
    """Measure the drifted arm with one built instrument, identify the drift, check it.

    ``theta_true`` (5,) defaults to the settings' drift. Raises ``UnobservableParameter``
    when the poses cannot observe a parameter.
    """
    theta = true_drift(settings) if theta_true is None else np.asarray(theta_true, dtype=float)
    yaw, q = _poses(cfg, settings, rng, settings.n_poses)
    yaw_h, q_h = _poses(cfg, settings, rng, settings.n_holdout)
    geometry = instrument.draw_geometry(rng, 1)
    if geometry is not None:
        geometry = geometry.take(np.zeros(len(yaw), dtype=int))
    measured, _, origin = measure_arm(instrument, robot_instrument, yaw, q, theta, cfg, rng, offset_pool, geometry)
    noise = noise_model(instrument, origin, measured, mpe)
    result = identify(measured, yaw, q, cfg, settings.parameters, noise, settings.rank_tolerance)
    truth_h = arm_points(yaw_h, q_h, theta, cfg)
    before = np.linalg.norm(truth_h - arm_points(yaw_h, q_h, np.zeros(5), cfg), axis=-1)
    after = np.linalg.norm(truth_h - arm_points(yaw_h, q_h, result.full(), cfg), axis=-1)
    return ArmCheck(result, theta, before, after)


def detection_limits(instrument, robot_instrument, cfg: ArmConfig, settings: CalibrationSettings,
                     rng: np.random.Generator, mpe: MpeFit | None = None, offset_pool=None) -> dict[str, float]:
    """Smallest detectable drift of each identified parameter (its unit: rad or m).

    NaN where no drift up to 2 (c + 3) sigma reaches the detection probability.
    """
    names = settings.parameters
    cols = [ARM_PARAMETERS.index(n) for n in names]
    D = settings.n_detection_draws
    yaw, q = _poses(cfg, settings, rng, settings.n_poses)
    n = len(yaw)
    nominal = arm_points(yaw, q, np.zeros(5), cfg)
    geometry = instrument.draw_geometry(rng, D)
    if geometry is not None:
        geometry = geometry.take(np.repeat(np.arange(D), n))
    yaw_d, q_d = np.tile(yaw, D), np.tile(q, (D, 1))
    measured, _, origin = measure_arm(instrument, robot_instrument, yaw_d, q_d, np.zeros(5), cfg, rng,
                                      offset_pool, geometry)
    noise = noise_model(instrument, origin[:n], nominal, mpe)
    identifiability(yaw, q, cfg, names, noise, settings.rank_tolerance)
    Jw = noise.whiten(arm_jacobian(yaw, q, np.zeros(5), cfg)[..., cols])
    sigma = np.sqrt(np.diag(np.linalg.inv(Jw.T @ Jw)))
    # The linear estimator as one matrix on the stacked (n, 3) residual: pinv(Jw) W.
    K = np.linalg.pinv(Jw) @ noise.whiten(np.eye(3 * n).reshape(n, 3, 3 * n))
    resid = (measured - np.tile(nominal, (D, 1))).reshape(D, 3 * n)
    z0 = (resid @ K.T) / sigma   # (D, m)
    limits = {}
    for k, name in enumerate(names):
        c = np.quantile(np.abs(z0[:, k]), 1.0 - settings.false_alarm)
        sizes = np.linspace(0.0, 2.0 * (c + 3.0), 400) * sigma[k]
        worst = 0.0
        for sign in (1.0, -1.0):
            thetas = np.zeros((sizes.size, 5))
            thetas[:, cols[k]] = sign * sizes
            moved = (arm_points(yaw, q, thetas, cfg) - nominal).reshape(sizes.size, 3 * n)
            shifts = moved @ K[k] / sigma[k]
            power = np.mean(np.abs(z0[:, k][None, :] + shifts[:, None]) > c, axis=1)
            hit = np.flatnonzero(power >= settings.detection)
            if hit.size == 0:
                worst = np.nan
                break
            worst = max(worst, float(sizes[hit[0]]))
        limits[name] = worst
    return limits
