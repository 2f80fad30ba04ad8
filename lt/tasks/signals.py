"""Reference signals: the unit step and ramp of the paper's tasks, the time grid, and
``Reference``, a trajectory x_d(t) with its first two derivatives (section 2)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["EULER_NAMES", "POSE6_NAMES", "POSITION_NAMES", "Generator", "Reference", "unit_step", "unit_ramp",
           "time_grid", "hermite"]

EULER_NAMES = ("omega", "phi", "psi")
POSE6_NAMES = ("x", "y", "z", "omega", "phi", "psi")
POSITION_NAMES = ("x", "y", "z")

#: A generator maps times (m,) in s to (x_d, xdot_d, xddot_d), each of shape (m, n_dof).
Generator = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def unit_step(t) -> np.ndarray:
    """1(t): 0 for t < 0, 1 for t >= 0 (right-continuous). Its derivatives are taken as 0."""
    return (np.asarray(t, dtype=float) >= 0).astype(float)


def unit_ramp(t, ramp_time: float = 1.0):
    """sat(t / ramp_time), the unit ramp clipped to [0, 1], with its first two derivatives.

    Returns
    -------
    value, rate, acceleration : ndarray shaped like t
        rate is 1 / ramp_time on [0, ramp_time) and 0 elsewhere (right-continuous at the
        kinks); acceleration is 0 (the kinks carry no impulse).
    """
    t = np.asarray(t, dtype=float)
    value = np.clip(t / ramp_time, 0.0, 1.0)
    rate = np.where((t >= 0) & (t < ramp_time), 1.0 / ramp_time, 0.0)
    return value, rate, np.zeros_like(t)


def time_grid(duration: float, dt: float) -> np.ndarray:
    """t_k = k dt for k = 0 .. round(duration / dt), in s."""
    return np.arange(int(round(duration / dt)) + 1) * dt


def hermite(tg, y, yd, ydd, t):
    """Cubic Hermite on (y, yd), linear on ydd; t clamped to the grid. Arrays (n, k)."""
    t = np.clip(np.asarray(t, dtype=float), tg[0], tg[-1])
    i = np.clip(np.searchsorted(tg, t, side="right") - 1, 0, len(tg) - 2)
    h = (tg[i + 1] - tg[i])[:, None]
    s = ((t - tg[i]) / (tg[i + 1] - tg[i]))[:, None]
    s2, s3 = s * s, s * s * s
    y0, y1, d0, d1 = y[i], y[i + 1], yd[i] * h, yd[i + 1] * h
    val = (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d0 + (3 * s2 - 2 * s3) * y1 + (s3 - s2) * d1
    der = (
        (6 * s2 - 6 * s) * y0 + (3 * s2 - 4 * s + 1) * d0 + (6 * s - 6 * s2) * y1 + (3 * s2 - 2 * s) * d1
    ) / h
    acc = (1 - s) * ydd[i] + s * ydd[i + 1]
    return val, der, acc


@dataclass(frozen=True, eq=False)
class Reference:
    """A reference trajectory x_d(t) with its first two derivatives.

    Attributes
    ----------
    t : ndarray of shape (n,)
        Strictly increasing sample times, s.
    names : tuple of str
        Pose coordinate names, length n_dof (e.g. ``EULER_NAMES``, ``POSE6_NAMES``).
    x_d, xdot_d, xddot_d : ndarray of shape (n, n_dof)
        Reference (m or rad), rate (m/s or rad/s) and acceleration (m/s^2 or rad/s^2).
    task : str
        Task name.
    generator : callable, optional
        Exact evaluation at any times; without it ``evaluate`` interpolates the samples.
    allow_singular_start : bool
        The task tolerates starting on a singularity it leaves at once (see
        ``lt.tasks.feasibility``); copied from the task settings.
    """

    t: np.ndarray
    names: tuple[str, ...]
    x_d: np.ndarray
    xdot_d: np.ndarray
    xddot_d: np.ndarray
    task: str = ""
    generator: Generator | None = field(default=None, repr=False)
    allow_singular_start: bool = False
    _last: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
            raise ValueError("t must be a strictly increasing 1-D array of at least 2 times")
        names = tuple(str(n) for n in self.names)
        if len(set(names)) != len(names):
            raise ValueError(f"names must be unique, got {names}")
        if not isinstance(self.allow_singular_start, bool):
            raise ValueError(f"allow_singular_start must be true or false, got {self.allow_singular_start!r}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "names", names)
        for key in ("x_d", "xdot_d", "xddot_d"):
            a = np.asarray(getattr(self, key), dtype=float)
            if a.shape != (t.size, len(names)):
                raise ValueError(f"{key} must have shape {(t.size, len(names))}, got {a.shape}")
            object.__setattr__(self, key, a)

    @property
    def n_dof(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Column of the coordinate ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ValueError(f"{name!r} is not in this reference's names {self.names}") from None

    def evaluate(self, t):
        """x_d, xdot_d, xddot_d at arbitrary times (e.g. the controller's samples).

        Parameters
        ----------
        t : float or array-like of shape (m,)
            Times in s. Without a generator they are clamped to [t[0], t[-1]].

        Returns
        -------
        x_d, xdot_d, xddot_d : ndarray of shape (m, n_dof), or (n_dof,) for a scalar t
        """
        ta = np.asarray(t, dtype=float)
        flat = np.atleast_1d(ta).reshape(-1)
        # The last grid's samples are kept: runs of one reference (a robustness batch, a
        # tuning search) sample it at the same controller times again and again. A single
        # time does not replace them.
        last = self._last[0] if self._last else None
        if last is not None and np.array_equal(last[0], flat):
            out = tuple(o.copy() for o in last[1])
        else:
            if self.generator is not None:
                out = self.generator(flat)
            else:
                out = hermite(self.t, self.x_d, self.xdot_d, self.xddot_d, flat)
            out = tuple(np.asarray(o, dtype=float) for o in out)
            if flat.size > 1:
                self._last[:] = [(flat.copy(), tuple(o.copy() for o in out))]
        if ta.ndim == 0:
            return tuple(np.asarray(o)[0] for o in out)
        return tuple(np.asarray(o) for o in out)
