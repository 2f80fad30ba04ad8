"""The controller's model of the robot: the nominal robot with identification errors.

No controller knows its plant exactly. ``perturbed_robot`` draws, from a seeded generator,
the robot a controller believes in: the same preset with its mass properties and its
geometry off by errors of a stated size (``conf/mismatch/*.yaml``):

mass, leg inertia (relative, lognormal)
    m' = m exp(s_m n), n ~ N(0, 1), so a factor is never negative and its logarithm has
    standard deviation s_m. The 3-SPS-1S legs' inertias each get their own draw; for the
    6-PUS the slider mass takes the leg term.
platform inertia (relative, lognormal per principal axis)
    I' = D I D with D = diag(exp(s_I n_j / 2)): each diagonal entry is scaled by
    exp(s_I n_j) and the matrix stays symmetric positive definite.
centre of mass (absolute)
    e' = e + s_e n, per component, m (platform frame).
geometry (absolute)
    Every joint-circle radius, height and rod length gets + s_g n (m); every joint angle
    gets + (s_g / radius) n, the same s_g as an arc length on its circle (in degrees in
    the presets).

The controller's model then computes M, h, the Jacobian and the forward kinematics with
these parameters, while the plant keeps the nominal ones. ``mismatch: none`` (every
standard deviation 0) returns the nominal robot itself.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from lt.config import nonnegative, reject_unknown

__all__ = ["Mismatch", "mismatch_from_config", "perturbed_robot", "PERTURBED_FIELDS"]

#: Per robot kind, which parameter fields each error term perturbs. Angle fields name the
#: radius field their arc length is measured on.
PERTURBED_FIELDS: dict[str, dict] = {
    "3sps": {
        "mass": ("platform_mass",),
        "leg": ("leg_inertia",),
        "inertia": "platform_inertia",
        "com": "com_offset",
        "lengths": ("r_b", "r_p", "h"),
        "angles": {"base_angles_deg": "r_b", "platform_angles_deg": "r_p"},
    },
    "6pus": {
        "mass": ("platform_mass",),
        "leg": ("slider_mass",),
        "inertia": "platform_inertia",
        "com": "com_offset",
        "lengths": ("base_radius", "platform_radius", "rod_length"),
        "angles": {"base_pair_angle_deg": "base_radius", "platform_pair_angle_deg": "platform_radius",
                   "pair_centers_deg": "base_radius"},
    },
}


@dataclass(frozen=True)
class Mismatch:
    """Standard deviations of the controller model's errors (module docstring).

    Parameters
    ----------
    name : str
    mass_rel_std : float
        s_m, of log(m' / m) for the platform mass.
    inertia_rel_std : float
        s_I, of log(I'_jj / I_jj) for the platform inertia's diagonal.
    com_std : float
        s_e, m, per component of the centre of mass.
    leg_inertia_rel_std : float
        Of log(J' / J) for each leg's inertia (the 6-PUS: its slider mass).
    geometry_std : float
        s_g, m, on radii, heights and rod lengths, and as an arc length on joint angles.
    """

    name: str = "none"
    mass_rel_std: float = 0.0
    inertia_rel_std: float = 0.0
    com_std: float = 0.0
    leg_inertia_rel_std: float = 0.0
    geometry_std: float = 0.0

    def __post_init__(self):
        for key in ("mass_rel_std", "inertia_rel_std", "com_std", "leg_inertia_rel_std", "geometry_std"):
            object.__setattr__(self, key, nonnegative(getattr(self, key), f"mismatch.{key}"))

    @property
    def none(self) -> bool:
        """No error at all: the controller's model is the plant."""
        return not any((self.mass_rel_std, self.inertia_rel_std, self.com_std, self.leg_inertia_rel_std,
                        self.geometry_std))


def mismatch_from_config(cfg: Mapping | None) -> Mismatch:
    """A ``Mismatch`` from a ``mismatch`` config section (None: no mismatch)."""
    if cfg is None:
        return Mismatch()
    cfg = dict(cfg)
    reject_unknown(cfg, Mismatch.__dataclass_fields__, "mismatch")
    return Mismatch(**cfg)


def _lognormal(values, rel_std: float, rng: np.random.Generator) -> tuple:
    values = np.atleast_1d(np.asarray(values, dtype=float))
    return tuple(float(v) for v in values * np.exp(rel_std * rng.standard_normal(values.shape)))


def perturbed_robot(robot, mismatch: Mismatch, rng: np.random.Generator):
    """The robot the controller believes in: ``robot`` with errors drawn from ``rng``.

    Every draw happens in a fixed order whatever the standard deviations, so one seed gives
    the same error in each term whichever others are switched on.

    Parameters
    ----------
    robot : lt.robots.ParallelRobot
        The nominal robot (the plant).
    mismatch : Mismatch
    rng : numpy.random.Generator

    Returns
    -------
    lt.robots.ParallelRobot
        A new robot of the same class, validated like any preset; ``robot`` itself when
        ``mismatch.none``.
    """
    if mismatch.none:
        return robot
    if robot.kind not in PERTURBED_FIELDS:
        raise ValueError(f"no mismatch model for robot kind {robot.kind!r}; known: {', '.join(PERTURBED_FIELDS)}")
    fields = PERTURBED_FIELDS[robot.kind]
    p = robot.params
    changes: dict = {}
    for name in fields["mass"]:
        changes[name] = _lognormal(getattr(p, name), mismatch.mass_rel_std, rng)[0]
    for name in fields["leg"]:
        drawn = _lognormal(getattr(p, name), mismatch.leg_inertia_rel_std, rng)
        changes[name] = drawn if np.ndim(getattr(p, name)) else drawn[0]
    inertia = np.asarray(getattr(p, fields["inertia"]), dtype=float)
    d = np.exp(0.5 * mismatch.inertia_rel_std * rng.standard_normal(3))
    changes[fields["inertia"]] = tuple(map(tuple, (d[:, None] * inertia * d[None, :]).tolist()))
    com = np.asarray(getattr(p, fields["com"]), dtype=float)
    changes[fields["com"]] = tuple((com + mismatch.com_std * rng.standard_normal(3)).tolist())
    for name in fields["lengths"]:
        changes[name] = float(getattr(p, name) + mismatch.geometry_std * rng.standard_normal())
    for name, radius_field in fields["angles"].items():
        value = np.asarray(getattr(p, name), dtype=float)
        step_deg = np.degrees(mismatch.geometry_std / getattr(p, radius_field))
        drawn = value + step_deg * rng.standard_normal(value.shape)
        changes[name] = tuple(drawn.tolist()) if value.ndim else float(drawn)
    try:
        params = dataclasses.replace(p, **changes)
    except ValueError as exc:
        raise ValueError(f"mismatch {mismatch.name!r} drew an invalid {robot.kind} model: {exc}") from exc
    return type(robot)(params)
