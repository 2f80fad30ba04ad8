"""Accuracy in ISO 10360-10 terms: MPE = A + B L from a seeded Monte Carlo.

Tracker specifications state the maximum permissible error at range L as A + B L. Here
it is measured on single points, not on the standard's calibrated test lengths: a
Monte Carlo draws built instruments (geometry), beam directions in a pointing box,
ranges spread evenly over [L_min, L_max] and the sensors' noise, and compares measured
with true SMR positions. The error splits along the line of sight (radial, the range
error) and across it (two transverse components, pooled). In each range bin the
``percentile`` (95th) of |error| is taken, and A + B L is fitted to those by least
squares with A, B >= 0 (a specification has no negative part; errors that grow faster
than linearly would otherwise pull A below zero). For Gaussian noise the 95th percentile of |e| is 1.96 sigma, which is how a
1-sigma budget of half the MPE gives the MPE back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from lt.rotations import rotation_matrix
from lt.tracker.instrument import transverse_basis
from lt.tracker.settings import AccuracySettings

__all__ = ["MpeFit", "PointErrors", "sample_errors", "fit_mpe", "measure_mpe", "transverse_offsets"]


@dataclass(frozen=True)
class MpeFit:
    """MPE = a + b L for the transverse and the radial error.

    a_m, b : transverse, m and m/m; radial_a_m, radial_b : radial. range_m : the bins'
    median ranges (n_bins,), transverse_m, radial_m : the bins' percentiles, m.
    """

    a_m: float
    b: float
    radial_a_m: float
    radial_b: float
    range_m: np.ndarray
    transverse_m: np.ndarray
    radial_m: np.ndarray

    def at(self, L: float) -> tuple[float, float]:
        """(transverse, radial) MPE at range L (m), m."""
        return self.a_m + self.b * L, self.radial_a_m + self.radial_b * L


@dataclass(frozen=True, eq=False)
class PointErrors:
    """Monte Carlo errors: range (n,) m, transverse (n, 2) m, radial (n,) m."""

    range_m: np.ndarray
    transverse_m: np.ndarray
    radial_m: np.ndarray


def transverse_offsets(direction, magnitudes, rng: np.random.Generator) -> np.ndarray:
    """Offsets (n, 3) perpendicular to ``direction`` (n, 3), of the given lengths, random angle."""
    t1, t2 = transverse_basis(direction)
    ang = rng.uniform(0.0, 2.0 * np.pi, len(direction))
    m = np.asarray(magnitudes, dtype=float)
    return m[:, None] * (np.cos(ang)[:, None] * t1 + np.sin(ang)[:, None] * t2)


def _poses(robot, settings: AccuracySettings, rng, n):
    phi = rng.uniform(*settings.phi_rad, n)
    psi = rng.uniform(*settings.psi_rad, n)
    angles = np.stack([np.full(n, settings.omega_rad), phi, psi], -1)
    if robot.n_dof == 6:
        return np.concatenate([np.broadcast_to(robot.home_pose[:3], (n, 3)), angles], 1)
    return angles


def sample_errors(instrument, robot_instrument, settings: AccuracySettings, rng: np.random.Generator,
                  offset_pool=None) -> PointErrors:
    """Point errors of ``instrument`` over the Monte Carlo of ``settings``.

    Parameters
    ----------
    instrument : Instrument
        What measures (``RobotInstrument`` or ``CommercialInstrument``).
    robot_instrument : RobotInstrument
        Where the beam comes from (robot, tracker base, beam axis): the poses.
    offset_pool : array-like of shape (k,), optional
        Servo misses at the SMR (m) to draw the SMR's offset from the beam from; default 0.
    """
    n = settings.n_points * settings.n_geometries
    robot = robot_instrument.robot
    # Geometry and poses first, so that instruments compared under one seed share them.
    geometry = instrument.draw_geometry(rng, settings.n_geometries)
    poses = _poses(robot, settings, rng, n)
    angles = poses[:, 3:] if poses.shape[1] == 6 else poses
    b = rotation_matrix(angles) @ robot_instrument.beam_unit
    lo, hi = settings.range_m
    # Stratified: the same number of points in every range bin.
    edges = np.linspace(lo, hi, settings.n_bins + 1)
    which = np.arange(n) % settings.n_bins
    L = rng.uniform(edges[which], edges[which + 1])
    origin = robot_instrument.beam_origin(poses)
    pool = np.zeros(1) if offset_pool is None or len(offset_pool) == 0 else np.asarray(offset_pool, dtype=float)
    smr = origin + L[:, None] * b + transverse_offsets(b, rng.choice(pool, n), rng)
    if geometry is not None:
        geometry = geometry.take(np.repeat(np.arange(settings.n_geometries), settings.n_points))
    err = instrument.measure(poses, smr, rng, geometry) - smr
    d = smr - origin
    los = d / np.linalg.norm(d, axis=-1, keepdims=True)
    t1, t2 = transverse_basis(los)
    return PointErrors(
        range_m=np.linalg.norm(d, axis=-1),
        transverse_m=np.stack([np.sum(err * t1, -1), np.sum(err * t2, -1)], -1),
        radial_m=np.sum(err * los, -1),
    )


def fit_mpe(errors: PointErrors, settings: AccuracySettings) -> MpeFit:
    """Fit A + B L (A, B >= 0) to the per-bin percentiles of |error|, transverse pooled
    over both axes; at least two bins with 5 points each."""
    lo, hi = settings.range_m
    edges = np.linspace(lo, hi, settings.n_bins + 1)
    L = errors.range_m
    idx = np.clip(np.searchsorted(edges, L, side="right") - 1, 0, settings.n_bins - 1)
    centres, tr, ra = [], [], []
    for k in range(settings.n_bins):
        sel = idx == k
        if sel.sum() < 5:
            continue
        centres.append(np.median(L[sel]))
        tr.append(np.percentile(np.abs(errors.transverse_m[sel]).ravel(), settings.percentile))
        ra.append(np.percentile(np.abs(errors.radial_m[sel]), settings.percentile))
    centres, tr, ra = (np.asarray(v) for v in (centres, tr, ra))
    if len(centres) < 2:
        raise ValueError("tracker.accuracy: fewer than two range bins hold points; raise n_points")
    X = np.stack([np.ones_like(centres), centres], -1)
    (a, b), _ = nnls(X, tr)
    (ra_a, ra_b), _ = nnls(X, ra)
    return MpeFit(float(a), float(b), float(ra_a), float(ra_b), centres, tr, ra)


def measure_mpe(instrument, robot_instrument, settings: AccuracySettings, rng: np.random.Generator,
                offset_pool=None) -> MpeFit:
    """``fit_mpe(sample_errors(...))``: the instrument's MPE over the Monte Carlo."""
    return fit_mpe(sample_errors(instrument, robot_instrument, settings, rng, offset_pool), settings)
