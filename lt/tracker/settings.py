"""Settings of the tracker verdict (``conf/tracker/*.yaml``), as frozen dataclasses.

Every number has its unit in its name or docstring; the YAML file states the basis of
each default. ``tracker_from_config`` reads a mapping or OmegaConf node and raises
ValueError naming the key for an unknown key or an unphysical value.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from typing import Literal

from lt.tasks.disturbance import to_plain_dict

__all__ = [
    "SensorSpec",
    "GeometrySpec",
    "DetectorSpec",
    "DistanceMeterSpec",
    "AccuracySettings",
    "CalibrationSettings",
    "TrackerSettings",
    "tracker_from_config",
]


def _nonneg(obj, key: str, prefix: str) -> None:
    v = float(getattr(obj, key))
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{prefix}.{key} must be finite and >= 0, got {getattr(obj, key)!r}")
    object.__setattr__(obj, key, v)


def _interval(obj, key: str, prefix: str) -> None:
    v = tuple(float(a) for a in getattr(obj, key))
    if len(v) != 2 or not all(math.isfinite(a) for a in v) or v[1] < v[0]:
        raise ValueError(f"{prefix}.{key} must be an interval [low, high] with low <= high, got {v!r}")
    object.__setattr__(obj, key, v)


def _count(obj, key: str, prefix: str, minimum: int) -> None:
    v = getattr(obj, key)
    if int(v) != v or int(v) < minimum:
        raise ValueError(f"{prefix}.{key} must be an integer >= {minimum}, got {v!r}")
    object.__setattr__(obj, key, int(v))


@dataclass(frozen=True)
class SensorSpec:
    """The actuator-coordinate sensors (leg or slider encoders) of the robot.

    resolution_m : quantisation step of the reading, m (0: none).
    noise_m : 1-sigma Gaussian noise of the reading, m.
    """

    resolution_m: float = 1.0e-6
    noise_m: float = 0.5e-6

    def __post_init__(self):
        for key in ("resolution_m", "noise_m"):
            _nonneg(self, key, "tracker.sensors")


@dataclass(frozen=True)
class GeometrySpec:
    """Geometric errors of the built mechanism, drawn once per built instrument.

    joint_sigma_m : 1-sigma error of each coordinate of every base and platform joint
        (and of the 3-SPS-1S centre P), m.
    leg_offset_sigma_m : 1-sigma zero offset of each actuator sensor (leg length or
        slider position), m.
    rod_length_sigma_m : 1-sigma error of each 6-PUS rod length, m (unused by the wrist).
    """

    joint_sigma_m: float = 10.0e-6
    leg_offset_sigma_m: float = 5.0e-6
    rod_length_sigma_m: float = 5.0e-6

    def __post_init__(self):
        for key in ("joint_sigma_m", "leg_offset_sigma_m", "rod_length_sigma_m"):
            _nonneg(self, key, "tracker.geometry")


@dataclass(frozen=True)
class DetectorSpec:
    """The return-beam position-sensitive detector, referred to the SMR.

    noise_m : 1-sigma noise of each of the two offset components, m.
    """

    noise_m: float = 1.0e-6

    def __post_init__(self):
        _nonneg(self, "noise_m", "tracker.detector")


@dataclass(frozen=True)
class DistanceMeterSpec:
    """The absolute distance meter: 1-sigma = sigma_m + sigma_per_m * L.

    source : where the numbers come from (kept with the results).
    """

    sigma_m: float = 5.0e-6
    sigma_per_m: float = 0.15e-6
    source: str = ""

    def __post_init__(self):
        for key in ("sigma_m", "sigma_per_m"):
            _nonneg(self, key, "tracker.adm")
        object.__setattr__(self, "source", str(self.source))


@dataclass(frozen=True)
class AccuracySettings:
    """The ISO 10360-10 style Monte Carlo: poses, ranges, noise and geometry draws.

    n_points : points per geometry draw; n_geometries : built instruments drawn.
    range_m : [L_min, L_max], m; n_bins : range bins of the percentile fit.
    percentile : the MPE's coverage, %.
    omega_rad : held roll; phi_rad, psi_rad : pointing box, rad.
    """

    n_points: int = 200
    n_geometries: int = 50
    range_m: tuple[float, float] = (1.0, 10.0)
    n_bins: int = 9
    percentile: float = 95.0
    omega_rad: float = 0.01
    phi_rad: tuple[float, float] = (-0.25, 0.25)
    psi_rad: tuple[float, float] = (0.1, 0.28)

    def __post_init__(self):
        p = "tracker.accuracy"
        _count(self, "n_points", p, 10)
        _count(self, "n_geometries", p, 1)
        _count(self, "n_bins", p, 2)
        for key in ("range_m", "phi_rad", "psi_rad"):
            _interval(self, key, p)
        if self.range_m[0] <= 0 or self.range_m[1] <= self.range_m[0]:
            raise ValueError(f"{p}.range_m must satisfy 0 < low < high, got {self.range_m}")
        if not 50.0 <= float(self.percentile) < 100.0:
            raise ValueError(f"{p}.percentile must be in [50, 100), got {self.percentile!r}")
        object.__setattr__(self, "percentile", float(self.percentile))
        object.__setattr__(self, "omega_rad", float(self.omega_rad))


@dataclass(frozen=True)
class CalibrationSettings:
    """Calibrating the welding arm with the tracker.

    n_poses, n_holdout : calibration and held-out arm poses.
    reach_m, height_m, yaw_rad : the box the poses are drawn from (wrist reach and
        height from the shoulder, m; base yaw, rad).
    joint_offsets_rad, link_length_errors_m : the true drift (yaw, q1, q2) and (l1, l2).
    parameters : the error parameters identified (names of ``ARM_PARAMETERS``).
    rank_tolerance : singular values of the column-normalised Jacobian below this
        fraction of the largest make a parameter unobservable.
    n_detection_draws : Monte Carlo draws per drift size for the detection limit.
    false_alarm, detection : the detection limit's rates (0.05 and 0.95).
    arm_tolerance_mm : the job: the calibrated arm's largest held-out error, mm.
    """

    n_poses: int = 30
    n_holdout: int = 30
    reach_m: tuple[float, float] = (0.9, 1.5)
    height_m: tuple[float, float] = (-0.5, 0.5)
    yaw_rad: tuple[float, float] = (-0.1, 0.1)
    joint_offsets_rad: tuple[float, float, float] = (0.0009, -0.0007, 0.0012)
    link_length_errors_m: tuple[float, float] = (0.0003, -0.0002)
    parameters: tuple[str, ...] = ("joint_offset_yaw", "joint_offset_q1", "joint_offset_q2",
                                   "link_length_error_l1", "link_length_error_l2")
    rank_tolerance: float = 1.0e-6
    n_detection_draws: int = 200
    false_alarm: float = 0.05
    detection: float = 0.95
    arm_tolerance_mm: float = 0.2

    def __post_init__(self):
        p = "tracker.calibration"
        _count(self, "n_poses", p, 3)
        _count(self, "n_holdout", p, 1)
        _count(self, "n_detection_draws", p, 20)
        for key in ("reach_m", "height_m", "yaw_rad"):
            _interval(self, key, p)
        for key, n in (("joint_offsets_rad", 3), ("link_length_errors_m", 2)):
            v = tuple(float(a) for a in getattr(self, key))
            if len(v) != n or not all(math.isfinite(a) for a in v):
                raise ValueError(f"{p}.{key} must hold {n} finite numbers, got {v!r}")
            object.__setattr__(self, key, v)
        from lt.tracker.calibration import ARM_PARAMETERS

        names = tuple(str(n) for n in self.parameters)
        unknown = [n for n in names if n not in ARM_PARAMETERS]
        if unknown or not names or len(set(names)) != len(names):
            raise ValueError(f"{p}.parameters must be distinct names from {ARM_PARAMETERS}, got {names}")
        object.__setattr__(self, "parameters", names)
        for key in ("false_alarm", "detection"):
            v = float(getattr(self, key))
            if not 0.0 < v < 1.0:
                raise ValueError(f"{p}.{key} must be in (0, 1), got {v}")
            object.__setattr__(self, key, v)
        for key in ("rank_tolerance", "arm_tolerance_mm"):
            v = float(getattr(self, key))
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{p}.{key} must be > 0, got {v}")
            object.__setattr__(self, key, v)


@dataclass(frozen=True)
class TrackerSettings:
    """Everything the verdict needs (``conf/tracker/default.yaml``).

    lock_radius_mm : the detector's capture radius at the SMR, mm.
    lock_hold_s : lock counts as acquired once the miss stays within the radius this long, s.
    required_lock_fraction : below this the servo is what limits the instrument.
    instruments : which instruments the verdict evaluates.
    """

    lock_radius_mm: float = 0.9
    lock_hold_s: float = 0.1
    required_lock_fraction: float = 0.99
    instruments: tuple[Literal["robot", "commercial"], ...] = ("robot", "commercial")
    sensors: SensorSpec = field(default_factory=SensorSpec)
    geometry: GeometrySpec = field(default_factory=GeometrySpec)
    detector: DetectorSpec = field(default_factory=DetectorSpec)
    adm: DistanceMeterSpec = field(default_factory=DistanceMeterSpec)
    accuracy: AccuracySettings = field(default_factory=AccuracySettings)
    calibration: CalibrationSettings = field(default_factory=CalibrationSettings)
    commercial: dict = field(default_factory=dict)

    def __post_init__(self):
        v = float(self.lock_radius_mm)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"tracker.lock_radius_mm must be > 0 mm, got {self.lock_radius_mm!r}")
        object.__setattr__(self, "lock_radius_mm", v)
        _nonneg(self, "lock_hold_s", "tracker")
        f = float(self.required_lock_fraction)
        if not 0.0 < f <= 1.0:
            raise ValueError(f"tracker.required_lock_fraction must be in (0, 1], got {f}")
        object.__setattr__(self, "required_lock_fraction", f)
        inst = tuple(str(i) for i in self.instruments)
        if not inst or any(i not in ("robot", "commercial") for i in inst):
            raise ValueError(f"tracker.instruments must list 'robot' and/or 'commercial', got {inst}")
        object.__setattr__(self, "instruments", inst)
        from lt.tasks.measurement import noise_from_config

        noise_from_config(self.commercial)  # validates tracker.commercial's keys early

    @property
    def commercial_noise(self):
        """The reference instrument's noise (``lt.tasks.measurement.TrackerNoise``)."""
        from lt.tasks.measurement import noise_from_config

        return noise_from_config(self.commercial)


def _build(cls, d: dict, prefix: str):
    known = {f.name: f for f in fields(cls)}
    kwargs = {}
    for key, value in d.items():
        if key not in known:
            raise ValueError(f"{prefix}.{key} is not a known key (known: {sorted(known)})")
        factory = known[key].default_factory
        default = factory() if factory is not MISSING else None
        if is_dataclass(default) and value is not None:
            value = _build(type(default), to_plain_dict(value, f"{prefix}.{key}"), f"{prefix}.{key}")
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    return cls(**kwargs)


def tracker_from_config(cfg=None) -> TrackerSettings:
    """``TrackerSettings`` from a mapping or OmegaConf node; None gives the defaults."""
    if cfg is None:
        return TrackerSettings()
    if isinstance(cfg, TrackerSettings):
        return cfg
    d = to_plain_dict(cfg, "tracker")
    d.pop("name", None)
    return _build(TrackerSettings, d, "tracker")
