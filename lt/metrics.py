"""Performance metrics of a closed-loop run, each defined once here.

All metrics use the samples before the run stopped (``SimResult.valid``); a run that
stopped early still gets metrics up to its stop. Errors are e = x_d - x, in rad for
angles and m for positions. Definitions, per pose axis i:

rmse_i
    sqrt(mean_t e_i^2) over the whole run.
rmse_after_i
    The same over t >= transient (the task's ``transient`` in s).
max_error_after_i
    max_t |e_i| over t >= transient.
mean_error_after_i
    mean_t e_i over t >= transient: the steady offset (a platform sagging under its
    weight has x_d,z - x_z > 0).
iae_i
    integral |e_i| dt (trapezoidal), rad s or m s.
settling_time_i
    With the step size S_i = max_t |x_d,i(t) - x_i(0)| (the largest commanded
    excursion from the start), the time after which |e_i| stays within 0.02 S_i until
    the end of the run, in s. NaN when it never settles, when the run did not finish,
    or when the axis is not commanded to move (S_i < 1e-9).
overshoot_i
    Only for a step-like reference: 100 max(0, max_t sign(D_i) (x_i - x_d,i(end))) / |D_i| %,
    with D_i = x_d,i(end) - x_i(0), the net commanded change. The reference is step-like on
    axis i (``step_like``) when, starting from x_i(0), it moves only in the direction of
    D_i and is at rest at its end: a step, a ramp to a plateau, a monotone move to a hold.
    Overshoot past the final value then measures the controller alone. Otherwise it is NaN:
    a sinusoid, a circle or a path that reverses has no final value to overshoot, and the
    old figure (the largest excursion over the net change) grew without bound as the net
    change went to zero. NaN as well when |D_i| < 1e-9 (the axis is not commanded) and
    for a run that stopped mid-move (its reference is not at rest at the stop).

Across the actuators: ``tau_rms`` = sqrt(mean over time and actuators of tau^2) and
``tau_peak`` = max |tau| (N); ``stroke_used`` = max over actuators of (max q - min q) (m);
``clipped_fraction``, the share of samples whose forces were clipped. The beam miss
distance (``lt.tasks.pointing.miss_distance``): its RMS and maximum in mm
(``miss_rms_mm``, ``miss_max_mm``) after the transient. ``wall_time_s`` (the loop's
simulation, compiling excluded) and ``rtf`` (simulated over that wall time).
"""

from __future__ import annotations

import numpy as np

__all__ = ["axis_metrics", "run_metrics", "after_transient", "settling_time", "overshoot", "step_like", "rmse", "iae"]

_EPS = 1e-9


def rmse(e: np.ndarray) -> np.ndarray:
    """Root-mean-square over the first axis; NaN for no samples."""
    e = np.asarray(e, float)
    if e.shape[0] == 0:
        return np.full(e.shape[1:], np.nan)
    return np.sqrt(np.mean(e**2, axis=0))


def iae(t: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Integral of |e| dt by the trapezoidal rule, per column."""
    if len(t) < 2:
        return np.zeros(np.shape(e)[1:])
    return np.trapezoid(np.abs(e), t, axis=0)


def settling_time(t: np.ndarray, e: np.ndarray, step: np.ndarray, band: float = 0.02) -> np.ndarray:
    """Time after which |e| stays within band x |step| to the end, per column (s).

    NaN where the last sample is outside the band or |step| < 1e-9.
    """
    e = np.abs(np.asarray(e, float))
    tol = band * np.abs(np.asarray(step, float))
    out = np.full(e.shape[1], np.nan)
    for i in range(e.shape[1]):
        if tol[i] < band * _EPS or not np.all(np.isfinite(e[:, i])):
            continue
        outside = np.flatnonzero(e[:, i] > tol[i])
        if outside.size == 0:
            out[i] = t[0]
        elif outside[-1] < len(t) - 1:
            out[i] = t[outside[-1] + 1]
    return out


def overshoot(x: np.ndarray, final: np.ndarray, change: np.ndarray) -> np.ndarray:
    """Percent overshoot past ``final`` in the direction of ``change``, per column."""
    change = np.asarray(change, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        past = np.max(np.sign(change) * (np.asarray(x) - final), axis=0)
        out = 100.0 * np.maximum(past, 0.0) / np.abs(change)
    return np.where(np.abs(change) < _EPS, np.nan, out)


def step_like(x_d: np.ndarray, start: np.ndarray, rel_tol: float = 1e-9) -> np.ndarray:
    """Whether a reference is step-like, per column: see ``overshoot_i`` in the module docstring.

    Parameters
    ----------
    x_d : ndarray (N, n)
        The reference samples (rad or m).
    start : ndarray (n,)
        Where the axis starts, x(0).
    rel_tol : float
        A backward move or a final rate smaller than rel_tol x max(|D|, 1) counts as none
        (the reference's own rounding).

    Returns
    -------
    ndarray of bool (n,)
        False also where the net change |D| = |x_d(end) - start| is below 1e-9.
    """
    x_d = np.asarray(x_d, float)
    start = np.asarray(start, float)
    change = x_d[-1] - start
    tol = rel_tol * np.maximum(np.abs(change), 1.0)
    path = np.vstack([start[None, :], x_d])
    moves = np.sign(change) * np.diff(path, axis=0)
    monotone = np.all(moves >= -tol, axis=0)
    at_rest = np.abs(x_d[-1] - x_d[-2]) <= tol if x_d.shape[0] > 1 else np.ones(x_d.shape[1], bool)
    return monotone & at_rest & (np.abs(change) >= _EPS) & np.all(np.isfinite(path), axis=0)


def axis_metrics(t, x, x_d, transient: float, finished: bool) -> dict[str, np.ndarray]:
    """The per-axis tracking metrics of the module docstring, each of shape (n_dof,)."""
    e = x_d - x
    after = t >= transient
    step = np.max(np.abs(x_d - x[0]), axis=0)
    change = x_d[-1] - x[0]
    settle = settling_time(t, e, step) if finished else np.full(x.shape[1], np.nan)
    return {
        "rmse": rmse(e),
        "rmse_after": rmse(e[after]),
        "mean_error_after": np.mean(e[after], axis=0) if after.any() else np.full(x.shape[1], np.nan),
        "iae": iae(t, e),
        "settling_time": settle,
        "overshoot": np.where(step_like(x_d, x[0]), overshoot(x, x_d[-1], change), np.nan),
    }


def run_metrics(result, transient: float, miss_m: np.ndarray | None = None) -> dict[str, float]:
    """Every metric of a ``SimResult`` as a flat dict (the ``runs`` table's columns).

    Per-axis metrics are named ``<metric>_<pose name>``; ``miss_m`` is the beam miss
    distance per sample in m, if the task defines one.
    """
    v = result.valid
    t, x, x_d = result.t[v], result.x[v], result.x_d[v]
    out: dict[str, float] = {}
    for metric, values in axis_metrics(t, x, x_d, transient, result.status == "ok").items():
        for name, value in zip(result.pose_names, values):
            out[f"{metric}_{name}"] = float(value)
    e = x_d - x
    for group, axes in _groups(result.pose_names).items():
        out[f"rmse_{group}"] = float(np.sqrt(np.mean(e[:, axes] ** 2)))
    out.update(after_transient(result, transient, miss_m))
    tau = result.tau[v][:-1] if v.sum() > 1 else result.tau[v]
    tau = tau[np.all(np.isfinite(tau), axis=1)]
    out["tau_rms"] = float(np.sqrt(np.mean(tau**2))) if tau.size else np.nan
    out["tau_peak"] = float(np.max(np.abs(tau))) if tau.size else np.nan
    q = result.q[v]
    q = q[np.all(np.isfinite(q), axis=1)]
    out["stroke_used"] = float(np.max(q.max(axis=0) - q.min(axis=0))) if q.size else np.nan
    out["clipped_fraction"] = float(np.mean(result.clipped[v]))
    out["wall_time_s"] = float(result.wall_time_s)
    out["rtf"] = float(result.real_time_factor)
    out["stop_time"] = float(result.stop_time)
    return out


def _groups(names) -> dict[str, list[int]]:
    """The indices of the angle axes and of the position axes, for the groups the pose has."""
    groups = {"angles": [i for i, n in enumerate(names) if n in ("omega", "phi", "psi")],
              "positions": [i for i, n in enumerate(names) if n in ("x", "y", "z")]}
    return {group: axes for group, axes in groups.items() if axes}


def after_transient(result, transient: float, miss_m: np.ndarray | None = None) -> dict[str, float]:
    """The errors after the transient, the part of ``run_metrics`` a robustness draw keeps.

    ``max_error_after_<name>`` per axis, ``rmse_angles_after`` and ``rmse_positions_after``
    (for the groups the pose has) and ``miss_rms_mm``, ``miss_max_mm`` (NaN without
    ``miss_m``); NaN when no valid sample is past the transient.
    """
    v = result.valid
    after = result.t[v] >= transient
    e = (result.x_d[v] - result.x[v])[after]
    out: dict[str, float] = {}
    for i, name in enumerate(result.pose_names):
        out[f"max_error_after_{name}"] = float(np.max(np.abs(e[:, i]))) if e.shape[0] else np.nan
    for group, axes in _groups(result.pose_names).items():
        out[f"rmse_{group}_after"] = float(np.sqrt(np.mean(e[:, axes] ** 2))) if e.shape[0] else np.nan
    m = np.asarray(miss_m)[v][after] if miss_m is not None else np.zeros(0)
    m = m[np.isfinite(m)]
    out["miss_rms_mm"] = float(1e3 * np.sqrt(np.mean(m**2))) if m.size else np.nan
    out["miss_max_mm"] = float(1e3 * np.max(m)) if m.size else np.nan
    return out
