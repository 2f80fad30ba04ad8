"""Uncertain worlds for the robustness study: what a draw perturbs, and how it is seeded.

A draw is one plausible real robot and environment around the nominal one:

=====================  ===========================================================
``mass_scale``         factor on the platform's (and laser unit's) mass
``inertia_scale``      factor on the platform's inertia tensor
``com_offset_mm``      a centre-of-mass shift of this size (mm), random direction
``leg_inertia_scale``  factor on the legs' inertia (3-SPS-1S) or the slider mass (6-PUS)
``geometry_mm``        each link length (radii, height or rod length) off by up to this (mm)
``noise_scale``        factor on the encoders' reading noise (``sensing.noise_std``)
``dist_amp_scale``     factor on the floor vibration's amplitude (0-2x by default)
``dist_freq_hz``       the vibration's frequency (1-20 Hz by default)
``x0_error_mrad``      the initial pose is this far (mrad) from home, random direction
=====================  ===========================================================

Every draw also has an uncertainty ``level`` lambda in [0, 1]. Each parameter has a
``low``, ``nominal`` and ``high`` value and a unit number u in [-1, 1]: the value moves
from ``nominal`` a fraction lambda |u| of the way towards ``high`` (u > 0) or ``low``
(u < 0), linearly or, with ``scale: log``, geometrically. A one-sided parameter
moves towards its only other end: |u| towards ``high`` when ``low == nominal``, towards
``low`` when ``high == nominal``. At lambda = 0 every draw is the nominal
world; at lambda = 1 the draws cover the whole box. That makes "success against
uncertainty level" a curve one can read (``lt.robust.stats.degradation_curve``).

Seeding: draw ``i`` of a study with seed ``s`` uses the i-th child of the seed's
``robustness`` stream (``lt.seeds.stream_sequence(s, "robustness", i)``), a branch of its
own: a draw's numbers never coincide with the sensor noise or the model mismatch that
the same seed gives a run. They depend on the seed and the draw index only, never on the
batch the draw falls in or the worker that runs it. The draw's encoder noise comes from
that sequence's first child (``noise_rng``), a stream of its own: drawing another
parameter would change neither the noise nor the other parameters. Every robot x controller cell sees the same worlds (common random numbers),
so controllers are compared on identical draws.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Mapping

import numpy as np

from lt.seeds import stream_sequence

__all__ = ["ParameterRange", "UncertaintySpec", "Draw", "PARAMETERS", "draw", "draw_rng", "noise_rng"]

#: The drawn parameters, in the order their unit numbers are taken from a draw's generator.
PARAMETERS = ("mass_scale", "inertia_scale", "com_offset_mm", "leg_inertia_scale", "geometry_mm",
              "noise_scale", "dist_amp_scale", "dist_freq_hz", "x0_error_mrad")
#: Parameters that must stay strictly positive (factors that divide, a frequency).
_POSITIVE = ("mass_scale", "inertia_scale", "dist_freq_hz")


@dataclass(frozen=True)
class ParameterRange:
    """One uncertain parameter: low <= nominal <= high, and how values spread between them.

    Parameters
    ----------
    low, nominal, high : float
        In the parameter's unit (a factor, mm, mrad or Hz).
    scale : {"linear", "log"}
        ``log`` interpolates geometrically (needs low > 0), e.g. for a frequency.
    """

    low: float
    nominal: float
    high: float
    scale: Literal["linear", "log"] = "linear"
    name: str = "parameter"

    def __post_init__(self):
        for key in ("low", "nominal", "high"):
            value = getattr(self, key)
            try:
                value = float(value)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"robustness.parameters.{self.name}.{key} must be a number, got {value!r}") from exc
            if not math.isfinite(value):
                raise ValueError(f"robustness.parameters.{self.name}.{key} must be finite, got {value}")
            object.__setattr__(self, key, value)
        if not self.low <= self.nominal <= self.high:
            raise ValueError(f"robustness.parameters.{self.name} needs low <= nominal <= high, "
                             f"got {self.low}, {self.nominal}, {self.high}")
        if self.scale not in ("linear", "log"):
            raise ValueError(f"robustness.parameters.{self.name}.scale must be 'linear' or 'log', got {self.scale!r}")
        if self.scale == "log" and self.low <= 0:
            raise ValueError(f"robustness.parameters.{self.name}: scale 'log' needs low > 0, got {self.low}")
        if self.low < 0:
            raise ValueError(f"robustness.parameters.{self.name}.low must be >= 0, got {self.low}")
        if self.name in _POSITIVE and self.low <= 0:
            raise ValueError(f"robustness.parameters.{self.name}.low must be > 0, got {self.low}")

    def value(self, level: float, u: float) -> float:
        """The parameter at uncertainty level ``level`` in [0, 1] and unit number u in [-1, 1]."""
        if self.low == self.nominal:
            u = abs(u)
        elif self.high == self.nominal:
            u = -abs(u)
        end = self.high if u >= 0 else self.low
        fraction = level * abs(u)
        if self.scale == "log":
            return float(self.nominal * (end / self.nominal) ** fraction)
        return float(self.nominal + fraction * (end - self.nominal))


@dataclass(frozen=True)
class UncertaintySpec:
    """The ranges of every drawn parameter and of the uncertainty level."""

    mass_scale: ParameterRange
    inertia_scale: ParameterRange
    com_offset_mm: ParameterRange
    leg_inertia_scale: ParameterRange
    geometry_mm: ParameterRange
    noise_scale: ParameterRange
    dist_amp_scale: ParameterRange
    dist_freq_hz: ParameterRange
    x0_error_mrad: ParameterRange
    level_low: float = 0.0
    level_high: float = 1.0

    def __post_init__(self):
        if not 0.0 <= self.level_low <= self.level_high <= 1.0:
            raise ValueError(f"robustness.level needs 0 <= low <= high <= 1, got {self.level_low}, {self.level_high}")

    @classmethod
    def from_config(cls, parameters: Mapping, level: Mapping | None = None) -> "UncertaintySpec":
        """From ``robustness.parameters`` ({name: {low, nominal, high, scale}}) and ``robustness.level``."""
        parameters = dict(parameters or {})
        unknown = sorted(set(parameters) - set(PARAMETERS))
        if unknown:
            raise ValueError(f"unknown robustness.parameters {unknown}; known: {', '.join(PARAMETERS)}")
        ranges = {}
        for name in PARAMETERS:
            if name not in parameters:
                raise ValueError(f"robustness.parameters.{name} is missing")
            entry = dict(parameters[name])
            extra = sorted(set(entry) - {"low", "nominal", "high", "scale"})
            if extra:
                raise ValueError(f"unknown robustness.parameters.{name} key(s) {extra}; known: low, nominal, high, scale")
            missing = sorted({"low", "nominal", "high"} - set(entry))
            if missing:
                raise ValueError(f"robustness.parameters.{name} needs {missing}")
            ranges[name] = ParameterRange(name=name, **entry)
        level = dict(level or {})
        extra = sorted(set(level) - {"low", "high"})
        if extra:
            raise ValueError(f"unknown robustness.level key(s) {extra}; known: low, high")
        return cls(**ranges, level_low=float(level.get("low", 0.0)), level_high=float(level.get("high", 1.0)))


@dataclass(frozen=True)
class Draw:
    """One uncertain world: the drawn parameters and the random directions they act along.

    ``com_direction`` is a unit 3-vector in the platform frame, ``x0_direction`` a unit
    vector over the pose's angle axes (omega, phi, psi), ``geometry_signs`` three numbers
    in [-1, 1] scaling ``geometry_mm`` per link length.
    """

    index: int
    seed: int
    level: float
    mass_scale: float
    inertia_scale: float
    com_offset_mm: float
    leg_inertia_scale: float
    geometry_mm: float
    noise_scale: float
    dist_amp_scale: float
    dist_freq_hz: float
    x0_error_mrad: float
    com_direction: tuple
    x0_direction: tuple
    geometry_signs: tuple

    def columns(self, ignored: tuple[str, ...] = ()) -> dict:
        """The draw's columns of a robustness row (``lt.robust.batch``): ``level`` and
        ``p_<parameter>``, NaN for the ``ignored`` parameters (those that change nothing
        in the experiment's worlds, ``lt.robust.world.ignored_parameters``)."""
        unknown = sorted(set(ignored) - set(PARAMETERS))
        if unknown:
            raise ValueError(f"unknown drawn parameter(s) {unknown}; known: {', '.join(PARAMETERS)}")
        return {"level": self.level,
                **{f"p_{name}": math.nan if name in ignored else getattr(self, name) for name in PARAMETERS}}


def _sequence(seed: int, index: int, *child: int) -> np.random.SeedSequence:
    if int(index) != index or index < 0:
        raise ValueError(f"draw index must be an integer >= 0, got {index}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed}")
    return stream_sequence(int(seed), "robustness", int(index), *child)


def draw_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of draw ``index``: child ``index`` of the seed's ``robustness`` stream."""
    return np.random.default_rng(_sequence(seed, index))


def noise_rng(seed: int, index: int) -> np.random.Generator:
    """The generator of draw ``index``'s encoder noise: the first child of the draw's sequence."""
    return np.random.default_rng(_sequence(seed, index, 0))


def _unit(rng: np.random.Generator, n: int) -> tuple:
    v = rng.standard_normal(n)
    return tuple(float(c) for c in v / np.linalg.norm(v))


def draw(spec: UncertaintySpec, seed: int, index: int) -> Draw:
    """Draw ``index`` of the study seeded by ``seed`` (see the module docstring)."""
    rng = draw_rng(seed, index)
    level = float(spec.level_low + (spec.level_high - spec.level_low) * rng.random())
    units = rng.uniform(-1.0, 1.0, len(PARAMETERS))
    values = {name: getattr(spec, name).value(level, u) for name, u in zip(PARAMETERS, units)}
    return Draw(index=int(index), seed=int(seed), level=level, **values, com_direction=_unit(rng, 3),
                x0_direction=_unit(rng, 3), geometry_signs=tuple(float(v) for v in rng.uniform(-1.0, 1.0, 3)))
