"""A draw applied to the nominal experiment: the perturbed plant, disturbance, sensor and start.

The plant is rebuilt from the nominal robot's parameters with the draw's overrides
(``lt.robots.from_config``); the controller keeps the nominal robot it was built and
tuned for (its gains and force limits). The reference stays the nominal one (the welding
arm's path is not redrawn).

What the controller sees of the drawn plant: the compiled loop
(``lt.sim.loop.closed_loop``) integrates the plant, and the model-based laws (SMC, F-SMC,
CTC) compute M and h from the controller's own robot, the nominal one, so the drawn
mass, inertia, centre of mass, leg inertia and geometry are a real model mismatch for
them and an unknown plant for PID and F-PD. The encoders read the drawn plant's actuator
coordinates, and the controller turns them into a pose with its own model's forward
kinematics and Jacobian (``lt.sim.loop``): a geometry error biases the measured pose as
well as changing the dynamics. The encoders are the experiment's (``sensing``, realistic
by default) with the draw's noise level, and their noise is the draw's own stream
(``lt.robust.draws.noise_rng``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

import lt.robots
from lt.robust.draws import Draw, noise_rng
from lt.sim.sensing import SensorModel

__all__ = ["plant_overrides", "perturbed_plant", "perturbed_disturbance", "perturbed_sensor", "initial_pose",
           "ignored_parameters"]

ANGLE_NAMES = ("omega", "phi", "psi")


def _perturbed_fields(robot) -> tuple[tuple[str, ...], str]:
    """The robot's link-length fields and leg-inertia field (``ParallelRobot``)."""
    if not robot.link_length_fields or robot.leg_inertia_field is None:
        raise ValueError(f"robustness: no perturbation model for robot kind {robot.kind!r} "
                         "(it declares no link_length_fields or leg_inertia_field)")
    return robot.link_length_fields, robot.leg_inertia_field


def plant_overrides(robot, d: Draw) -> dict:
    """Parameter overrides that turn the nominal ``robot`` into the draw's plant.

    Mass and inertia tensor are scaled; the centre of mass moves by ``com_offset_mm`` along
    ``com_direction`` (platform frame); each of the robot's link lengths
    (``robot.link_length_fields``) moves by ``geometry_mm`` times its sign in [-1, 1]; the
    legs' inertia (``robot.leg_inertia_field``: the 3-SPS-1S's leg inertia, the 6-PUS's
    slider mass) is scaled.
    """
    links, leg = _perturbed_fields(robot)
    p = robot.params
    out = {
        "platform_mass": p.platform_mass * d.mass_scale,
        "platform_inertia": (np.asarray(p.platform_inertia) * d.inertia_scale).tolist(),
        "com_offset": (np.asarray(p.com_offset) + 1e-3 * d.com_offset_mm * np.asarray(d.com_direction)).tolist(),
    }
    for name, sign in zip(links, d.geometry_signs):
        out[name] = getattr(p, name) + 1e-3 * d.geometry_mm * sign
    out[leg] = (np.asarray(getattr(p, leg)) * d.leg_inertia_scale).tolist()
    return out


def perturbed_plant(robot, d: Draw):
    """The draw's plant: the nominal robot's parameters with ``plant_overrides``."""
    params = {f.name: getattr(robot.params, f.name) for f in dataclasses.fields(robot.params)}
    return lt.robots.from_config({"kind": robot.kind, **params}, **plant_overrides(robot, d))


def perturbed_disturbance(disturbance, d: Draw):
    """The nominal disturbance with its amplitude scaled and the draw's frequency (Hz)."""
    if disturbance.kind == "none":
        return disturbance
    return dataclasses.replace(disturbance, amplitude=disturbance.amplitude * d.dist_amp_scale,
                               frequency=d.dist_freq_hz)


def perturbed_sensor(sensor: SensorModel, d: Draw) -> tuple[SensorModel, np.random.Generator]:
    """The nominal encoders with their reading noise scaled by ``noise_scale`` (resolution
    unchanged), and the generator of the draw's noise."""
    return dataclasses.replace(sensor, noise_std=sensor.noise_std * d.noise_scale), noise_rng(d.seed, d.index)


def initial_pose(robot, d: Draw) -> np.ndarray:
    """Home pose with the angles off by ``x0_error_mrad`` along ``x0_direction``, shape (n_dof,)."""
    x0 = np.array(robot.home_pose, dtype=float)
    angles = [robot.pose_names.index(n) for n in ANGLE_NAMES]
    x0[angles] += 1e-3 * d.x0_error_mrad * np.asarray(d.x0_direction)
    return x0


def ignored_parameters(robot, disturbance, sensor: SensorModel) -> tuple[str, ...]:
    """The drawn parameters that change nothing in this experiment's worlds: a scale on
    a leg inertia that is zero (the 6-PUS's massless sliders), the floor vibration's
    amplitude and frequency when there is none, and a scale on zero encoder noise. A
    draw's row records them as NaN, so no statistic credits them with an effect."""
    ignored = []
    if not np.any(np.asarray(getattr(robot.params, _perturbed_fields(robot)[1])) != 0):
        ignored.append("leg_inertia_scale")
    if disturbance.kind == "none" or disturbance.amplitude == 0:
        ignored += ["dist_amp_scale", "dist_freq_hz"]
    if sensor.noise_std == 0:
        ignored.append("noise_scale")
    return tuple(ignored)
