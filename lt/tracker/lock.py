"""Lock metrics: pure functions on the beam miss at the SMR, sampled in time.

A tracker holds lock while the return beam stays on its position-sensitive detector,
that is while the miss at the SMR is within the capture radius. Samples where the miss
is not finite (a run that stopped) count as out of lock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LockMetrics", "lock_metrics"]


@dataclass(frozen=True)
class LockMetrics:
    """How well a run held lock.

    lock_fraction : fraction of samples within the radius (from ``t_from`` on).
    lock_losses : transitions from in lock to out of lock (from ``t_from`` on).
    longest_loss_s : longest stretch out of lock after lock was first acquired, s
        (NaN if never locked; a stretch still open at the end counts to the last sample).
    time_to_lock_s : first time from which the miss stays within the radius for at
        least ``hold_s``, s from the start of the signal (NaN if never).
    """

    lock_fraction: float
    lock_losses: int
    longest_loss_s: float
    time_to_lock_s: float


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the runs of True in a boolean array."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def lock_metrics(t, miss, radius: float, *, t_from: float | None = None, hold_s: float = 0.0) -> LockMetrics:
    """Lock metrics of a miss signal.

    Parameters
    ----------
    t : array-like of shape (n,)
        Strictly increasing sample times, s.
    miss : array-like of shape (n,)
        Miss distance at the SMR (any length unit, the same as ``radius``).
    radius : float
        Capture radius (> 0). A sample with miss <= radius is in lock.
    t_from : float, optional
        Fraction, losses and longest loss count samples with t >= t_from (default: all).
        ``time_to_lock_s`` always looks at the whole signal.
    hold_s : float
        Lock counts as acquired once the miss stays within the radius this long, s.

    Returns
    -------
    LockMetrics
    """
    t = np.asarray(t, dtype=float)
    miss = np.asarray(miss, dtype=float)
    if t.ndim != 1 or t.shape != miss.shape or t.size < 2:
        raise ValueError(f"t and miss must be 1-D of the same length >= 2, got {t.shape} and {miss.shape}")
    if not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius must be > 0, got {radius!r}")
    dt = float(np.median(np.diff(t)))
    inside = np.isfinite(miss) & (miss <= radius)

    time_to_lock = float("nan")
    starts, ends = _runs(inside)
    for s, e in zip(starts, ends):
        # A run of in-lock samples [s, e) lasts until the next sample (or one step at the end).
        end_t = t[e] if e < t.size else t[-1] + dt
        if end_t - t[s] >= hold_s - 1e-12:
            time_to_lock = float(t[s])
            break

    sel = slice(None) if t_from is None else t >= t_from
    tin, win = t[sel], inside[sel]
    if tin.size == 0:
        raise ValueError(f"t_from = {t_from} leaves no samples")
    fraction = float(win.mean())
    losses = int(np.count_nonzero(win[:-1] & ~win[1:]))
    longest = float("nan")
    if win.any():
        first = int(np.argmax(win))
        s_out, e_out = _runs(~win[first:])
        longest = 0.0
        tt = tin[first:]
        for s, e in zip(s_out, e_out):
            end_t = tt[e] if e < tt.size else tt[-1] + dt
            longest = max(longest, float(end_t - tt[s]))
    return LockMetrics(fraction, losses, longest, time_to_lock)
