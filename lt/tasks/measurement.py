"""The laser tracker's measurement: azimuth, elevation and range to the SMR (section 1).

A tracker "determines three dimensional coordinates of a point by measuring two
orthogonal angles (azimuth and elevation) and a distance". Here the measuring head sits
at ``origin`` with its axes parallel to the world frame (z up): azimuth
atan2(dy, dx), elevation atan2(dz, hypot(dx, dy)), range |d|, for d = smr - origin.

Noise follows a published tracker error budget in the ISO 10360-10 style of maximum
permissible errors (MPE) at range L: distance ±(10 µm + 0.3 µm/m · L) and transverse
±(15 µm + 6 µm/m · L). A typical (1-sigma) error is about half the MPE, so the defaults
are sigma_range = 5 µm + 0.15 µm/m · L and sigma_transverse = 7.5 µm + 3 µm/m · L. The
transverse error acts on each of the two directions perpendicular to the line of sight,
so it enters the angles as sigma_el = sigma_t / L and sigma_az = sigma_t / (L cos el).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lt.tasks.disturbance import to_plain_dict

__all__ = [
    "TrackerNoise",
    "noise_from_config",
    "spherical_from_cartesian",
    "cartesian_from_spherical",
    "noise_sigmas",
    "measure",
]

#: ISO 10360-10 style MPE of the reference budget (m and m/m).
DISTANCE_MPE = (10e-6, 0.3e-6)
TRANSVERSE_MPE = (15e-6, 6e-6)
#: Typical 1-sigma error as a fraction of the MPE.
SIGMA_FRACTION = 0.5


@dataclass(frozen=True)
class TrackerNoise:
    """1-sigma measurement noise of the tracker, growing linearly with range.

    Parameters
    ----------
    distance_sigma : float
        Range noise at zero range, m (default 5e-6, half of 10 µm).
    distance_sigma_per_m : float
        Range noise growth, m per m of range (default 0.15e-6).
    transverse_sigma : float
        Transverse noise at zero range, m (default 7.5e-6, half of 15 µm).
    transverse_sigma_per_m : float
        Transverse noise growth, m per m (default 3e-6, half of 6 µm/m).
    enabled : bool
        False gives noise-free measurements.
    """

    distance_sigma: float = SIGMA_FRACTION * DISTANCE_MPE[0]
    distance_sigma_per_m: float = SIGMA_FRACTION * DISTANCE_MPE[1]
    transverse_sigma: float = SIGMA_FRACTION * TRANSVERSE_MPE[0]
    transverse_sigma_per_m: float = SIGMA_FRACTION * TRANSVERSE_MPE[1]
    enabled: bool = True

    def __post_init__(self):
        for key in ("distance_sigma", "distance_sigma_per_m", "transverse_sigma",
                    "transverse_sigma_per_m"):
            v = float(getattr(self, key))
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"measurement.{key} must be finite and >= 0, got {v}")
            object.__setattr__(self, key, v)
        object.__setattr__(self, "enabled", bool(self.enabled))


def noise_from_config(cfg=None) -> TrackerNoise:
    """A ``TrackerNoise`` from a dict or OmegaConf node; None gives the defaults.

    Unknown keys raise ValueError naming the key.
    """
    if cfg is None:
        return TrackerNoise()
    d = to_plain_dict(cfg, "measurement")
    for key in d:
        if key not in TrackerNoise.__dataclass_fields__:
            raise ValueError(f"measurement.{key} is not a known key")
    return TrackerNoise(**d)


def spherical_from_cartesian(points, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(azimuth, elevation, range) of ``points`` seen from ``origin``.

    Parameters
    ----------
    points, origin : array-like of shape (..., 3)
        World frame, m (broadcast).

    Returns
    -------
    ndarray of shape (..., 3)
        Azimuth in (-pi, pi] rad, elevation in [-pi/2, pi/2] rad, range in m.
    """
    d = np.asarray(points, dtype=float) - np.asarray(origin, dtype=float)
    if d.shape[-1:] != (3,):
        raise ValueError(f"points must have shape (..., 3), got {d.shape}")
    horiz = np.hypot(d[..., 0], d[..., 1])
    return np.stack(
        [np.arctan2(d[..., 1], d[..., 0]), np.arctan2(d[..., 2], horiz), np.linalg.norm(d, axis=-1)],
        -1,
    )


def cartesian_from_spherical(spherical, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Inverse of ``spherical_from_cartesian``: points of shape (..., 3) in m."""
    s = np.asarray(spherical, dtype=float)
    if s.shape[-1:] != (3,):
        raise ValueError(f"spherical must have shape (..., 3), got {s.shape}")
    az, el, r = s[..., 0], s[..., 1], s[..., 2]
    ce = np.cos(el)
    d = np.stack([r * ce * np.cos(az), r * ce * np.sin(az), r * np.sin(el)], -1)
    return d + np.asarray(origin, dtype=float)


def noise_sigmas(distance, noise: TrackerNoise):
    """(sigma_range, sigma_transverse) in m at range ``distance`` (m), each shaped like it."""
    L = np.asarray(distance, dtype=float)
    return (
        noise.distance_sigma + noise.distance_sigma_per_m * L,
        noise.transverse_sigma + noise.transverse_sigma_per_m * L,
    )


def measure(points, origin, noise: TrackerNoise, rng: np.random.Generator) -> np.ndarray:
    """Noisy tracker readings of ``points``.

    Parameters
    ----------
    points, origin : array-like of shape (..., 3)
        SMR and tracker head positions, m.
    noise : TrackerNoise
    rng : numpy.random.Generator
        The only source of randomness, so a seeded generator reproduces the noise.

    Returns
    -------
    ndarray of shape (..., 3)
        (azimuth rad, elevation rad, range m), each with Gaussian noise of the budget's
        1-sigma at the true range.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator (seed it for reproducible noise)")
    true = spherical_from_cartesian(points, origin)
    if not noise.enabled:
        return true
    L = true[..., 2]
    s_r, s_t = noise_sigmas(L, noise)
    # Near the zenith the azimuth is ill-defined; the floor keeps the sigma finite.
    safe_L = np.maximum(L, 1e-9)
    s_el = s_t / safe_L
    s_az = s_t / (safe_L * np.maximum(np.cos(true[..., 1]), 1e-9))
    e = rng.standard_normal(true.shape)
    out = true.copy()
    out[..., 0] += s_az * e[..., 0]
    out[..., 1] += s_el * e[..., 1]
    out[..., 2] += s_r * e[..., 2]
    return out
