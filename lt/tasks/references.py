"""Reference generators for the tasks of paper sections 2 and 6.4.1.

Every task gives x_d, xdot_d and xddot_d on a time grid, analytically where possible,
as a ``Reference``. Euler-angle tasks (3-SPS-1S and 6-PUS):

- ``regulation``: omega = 0.01, phi = 1(t), psi = 3 sat(t).
- ``tracking``: omega = 0.01, phi from the arm's SMR through the pointing geometry
  (about 0.5 sin(2 pi 0.5 t)), psi = 3 sat(t) (or, optionally, psi from the geometry).
- ``paper_literal``: omega = 0.01, phi = 0.5 sin(2 pi 0.5 t), psi = 3 sat(t).
- ``tuning``: the gain-tuning task of ``lt-tune``, two sinusoids at other frequencies
  (``TuningTask``); no evaluation uses it.

sat(t) is the unit ramp clipped at 1, stretched over ``ramp_time`` (1 s): psi reaches
``psi_amplitude`` (3 rad) at 1 s, which leaves the workspace of every robot we model
(``lt.tasks.feasibility`` says where and when); the ``scaled`` option swaps in the
smaller amplitudes ``scaled_psi_amplitude`` and ``scaled_phi_scale``, and the tasks
``regulation_scaled`` and ``tracking_scaled`` are the same tasks with ``scaled`` on. 1(t) is the right-continuous unit step,
1(0) = 1. A step is a step: there is no impulse, its xdot_d and xddot_d are 0 and the
controller sees only the jump in x_d. The ramp's kink at ``ramp_time`` gives a finite
jump in xdot_d (from psi_amplitude / ramp_time to 0) and xddot_d = 0 throughout.

6-PUS position tasks (positions relative to the robot's home pose, orientation constant):
``circle`` (x-y circle at z = home + 5 cm), ``swing3d`` (3-D oscillation) and
``letter_m`` (an M through waypoints, minimum-jerk between them, so velocity and
acceleration are continuous). Euler-angle tasks emitted for a 6-dof robot hold x, y, z
at home (0 relative, zero rates).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields
from typing import Literal

import numpy as np

from lt.config import check_scalar_fields
from lt.tasks.disturbance import Disturbance, to_plain_dict
from lt.tasks.pointing import E_X, pointing_angles_path, pointing_rates

__all__ = [
    "EULER_NAMES",
    "POSE6_NAMES",
    "Reference",
    "RegulationTask",
    "RegulationScaledTask",
    "TrackingTask",
    "TrackingScaledTask",
    "PaperLiteralTask",
    "TuningTask",
    "CircleTask",
    "Swing3DTask",
    "LetterMTask",
    "TASKS",
    "task_from_config",
    "make_reference",
    "unit_step",
    "unit_ramp",
    "time_grid",
]

EULER_NAMES = ("omega", "phi", "psi")
POSE6_NAMES = ("x", "y", "z", "omega", "phi", "psi")
_POSITION_NAMES = ("x", "y", "z")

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


def _hermite(tg, y, yd, ydd, t):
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
        if self.generator is not None:
            out = self.generator(flat)
        else:
            out = _hermite(self.t, self.x_d, self.xdot_d, self.xddot_d, flat)
        if ta.ndim == 0:
            return tuple(np.asarray(o)[0] for o in out)
        return tuple(np.asarray(o) for o in out)


# ---------------------------------------------------------------------- task settings


def _check_finite(obj, keys):
    for key in keys:
        v = float(getattr(obj, key))
        if not math.isfinite(v):
            raise ValueError(f"task.{key} must be finite, got {v}")
        object.__setattr__(obj, key, v)


def _vector(obj, key: str, n: int):
    a = np.asarray(getattr(obj, key), dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ValueError(f"task.{key} must be {n} finite numbers, got {getattr(obj, key)!r}")
    object.__setattr__(obj, key, tuple(float(v) for v in a))


@dataclass(frozen=True)
class _Task:
    """Settings shared by every task: duration (s, > 0), grid step dt (s, > 0) and
    allow_singular_start (the feasibility check tolerates a reference that starts on a
    singularity and leaves it at once, see ``lt.tasks.feasibility``)."""

    duration: float = 20.0
    dt: float = 1e-3
    allow_singular_start: bool = False

    name = ""
    kind = ""

    def __post_init__(self):
        if not isinstance(self.allow_singular_start, bool):
            raise ValueError(
                f"task.allow_singular_start must be true or false, got {self.allow_singular_start!r}"
            )
        _check_finite(self, ("duration", "dt"))
        if self.duration <= 0:
            raise ValueError(f"task.duration must be > 0 s, got {self.duration}")
        if self.dt <= 0 or self.dt > self.duration:
            raise ValueError(f"task.dt must be in (0, duration], got {self.dt}")


@dataclass(frozen=True)
class _EulerTask(_Task):
    """Euler-angle task settings (section 2).

    omega : held roll, rad. psi_amplitude : psi's final value, rad (paper 3.0).
    ramp_time : time for psi to reach it, s. phi_scale : factor on the phi signal.
    scaled : use ``scaled_psi_amplitude`` (rad) and ``scaled_phi_scale`` instead, for
    robots whose workspace does not reach the paper's amplitudes. The defaults are the
    values measured to be feasible for the 3-SPS-1S and the 6-PUS
    (``conf/task/regulation_scaled.yaml`` explains them).
    """

    omega: float = 0.01
    psi_amplitude: float = 3.0
    ramp_time: float = 1.0
    phi_scale: float = 1.0
    scaled: bool = False
    scaled_psi_amplitude: float = 0.25
    scaled_phi_scale: float = 0.25

    kind = "euler"

    def __post_init__(self):
        super().__post_init__()
        _check_finite(self, ("omega", "psi_amplitude", "ramp_time", "phi_scale",
                             "scaled_psi_amplitude", "scaled_phi_scale"))
        if self.ramp_time <= 0:
            raise ValueError(f"task.ramp_time must be > 0 s, got {self.ramp_time}")
        if not isinstance(self.scaled, bool):
            raise ValueError(f"task.scaled must be true or false, got {self.scaled!r}")

    @property
    def psi_final(self) -> float:
        """psi's plateau in rad (paper or scaled)."""
        return self.scaled_psi_amplitude if self.scaled else self.psi_amplitude

    @property
    def phi_gain(self) -> float:
        """Factor on the phi signal (paper or scaled)."""
        return self.scaled_phi_scale if self.scaled else self.phi_scale

    def _omega_psi(self, t):
        r, rd, rdd = unit_ramp(t, self.ramp_time)
        a = self.psi_final
        return (np.full_like(t, self.omega), np.zeros_like(t), np.zeros_like(t)), (a * r, a * rd, a * rdd)


@dataclass(frozen=True)
class RegulationTask(_EulerTask):
    """omega = 0.01, phi = phi_scale 1(t), psi = psi_amplitude sat(t / ramp_time)."""

    name = "regulation"

    def euler_signals(self, t):
        om, ps = self._omega_psi(t)
        phi = self.phi_gain * unit_step(t)
        z = np.zeros_like(t)
        return tuple(np.stack([om[i], (phi, z, z)[i], ps[i]], -1) for i in range(3))


@dataclass(frozen=True)
class PaperLiteralTask(_EulerTask):
    """phi = phi_scale phi_amplitude sin(2 pi phi_frequency t) taken literally; psi as regulation."""

    scaled_phi_scale: float = 0.5
    phi_amplitude: float = 0.5
    phi_frequency: float = 0.5

    name = "paper_literal"

    def __post_init__(self):
        super().__post_init__()
        _check_finite(self, ("phi_amplitude", "phi_frequency"))
        if self.phi_frequency < 0:
            raise ValueError(f"task.phi_frequency must be >= 0 Hz, got {self.phi_frequency}")

    def euler_signals(self, t):
        om, ps = self._omega_psi(t)
        w = 2 * np.pi * self.phi_frequency
        a = self.phi_gain * self.phi_amplitude
        phi = (a * np.sin(w * t), a * w * np.cos(w * t), -a * w**2 * np.sin(w * t))
        return tuple(np.stack([om[i], phi[i], ps[i]], -1) for i in range(3))


@dataclass(frozen=True)
class TuningTask(_Task):
    """The gain-tuning task (``lt-tune``), deliberately none of the evaluation tasks.

    omega held; phi = phi_amplitude sin(2 pi phi_frequency t);
    psi = psi_offset + psi_sine_amplitude sin(2 pi psi_frequency t). The psi offset from
    the home pose is a small initial step. All angles in rad, frequencies in Hz.
    """

    omega: float = 0.01
    phi_amplitude: float = 0.15
    phi_frequency: float = 0.3
    psi_offset: float = 0.15
    psi_sine_amplitude: float = 0.1
    psi_frequency: float = 0.7

    name = "tuning"
    kind = "euler"

    def __post_init__(self):
        super().__post_init__()
        _check_finite(self, ("omega", "phi_amplitude", "phi_frequency", "psi_offset", "psi_sine_amplitude",
                             "psi_frequency"))
        for key in ("phi_frequency", "psi_frequency"):
            if getattr(self, key) < 0:
                raise ValueError(f"task.{key} must be >= 0 Hz, got {getattr(self, key)}")

    def euler_signals(self, t):
        z = np.zeros_like(t)
        om = (np.full_like(t, self.omega), z, z)
        out = []
        for a, f, c in ((self.phi_amplitude, self.phi_frequency, 0.0),
                        (self.psi_sine_amplitude, self.psi_frequency, self.psi_offset)):
            w = 2 * np.pi * f
            out.append((c + a * np.sin(w * t), a * w * np.cos(w * t), -a * w**2 * np.sin(w * t)))
        return tuple(np.stack([om[i], out[0][i], out[1][i]], -1) for i in range(3))


@dataclass(frozen=True)
class TrackingTask(_EulerTask):
    """phi follows the arm's SMR through the pointing geometry (section 2).

    tracker_origin : beam origin in the arm base frame at the robot's home pose, m.
    beam_axis : beam direction in the platform frame (default e_x).
    branch_hint : pointing solution the first sample is nearest to, rad. The default
        (0.01, 0, 3) picks the branch on which psi is near the paper's 3 rad.
    psi_source : "ramp" (paper: psi = psi_amplitude sat(t)) or "pointing" (psi from the
        geometry, so that the beam actually lands on the SMR).
    """

    scaled_phi_scale: float = 0.5
    tracker_origin: tuple[float, float, float] = (2.19, -0.141, 0.8)
    beam_axis: tuple[float, float, float] = E_X
    branch_hint: tuple[float, float, float] = (0.01, 0.0, 3.0)
    psi_source: Literal["ramp", "pointing"] = "ramp"

    name = "tracking"

    def __post_init__(self):
        super().__post_init__()
        for key in ("tracker_origin", "beam_axis", "branch_hint"):
            _vector(self, key, 3)
        if not any(self.beam_axis):
            raise ValueError("task.beam_axis must not be zero")
        if self.psi_source not in ("ramp", "pointing"):
            raise ValueError(f"task.psi_source must be 'ramp' or 'pointing', got {self.psi_source!r}")


def _require_scaled(task):
    if task.scaled is not True:
        raise ValueError(f"task.scaled must be true for task {task.name!r} (use {task.name[:-7]!r})")


@dataclass(frozen=True)
class RegulationScaledTask(RegulationTask):
    """``regulation`` with ``scaled`` on: phi = scaled_phi_scale 1(t), psi to scaled_psi_amplitude."""

    scaled: bool = True

    name = "regulation_scaled"

    def __post_init__(self):
        super().__post_init__()
        _require_scaled(self)


@dataclass(frozen=True)
class TrackingScaledTask(TrackingTask):
    """``tracking`` with ``scaled`` on: phi = scaled_phi_scale x geometry, psi to scaled_psi_amplitude."""

    scaled: bool = True

    name = "tracking_scaled"

    def __post_init__(self):
        super().__post_init__()
        _require_scaled(self)


@dataclass(frozen=True)
class _PositionTask(_Task):
    """6-PUS position task: orientation (omega, phi, psi) held, rad."""

    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    kind = "position"

    def __post_init__(self):
        super().__post_init__()
        _vector(self, "orientation", 3)


@dataclass(frozen=True)
class CircleTask(_PositionTask):
    """A circle in x-y at constant height (section 6.4.1).

    radius (m, >= 0), period (s, > 0), height above home (m; paper 5 cm),
    center (x, y) relative to home (m), direction +1 counter-clockwise or -1.
    """

    radius: float = 0.02
    period: float = 4.0
    height: float = 0.05
    center: tuple[float, float] = (0.0, 0.0)
    direction: int = 1

    name = "circle"

    def __post_init__(self):
        super().__post_init__()
        _check_finite(self, ("radius", "period", "height"))
        _vector(self, "center", 2)
        if self.radius < 0:
            raise ValueError(f"task.radius must be >= 0 m, got {self.radius}")
        if self.period <= 0:
            raise ValueError(f"task.period must be > 0 s, got {self.period}")
        if self.direction not in (1, -1):
            raise ValueError(f"task.direction must be 1 or -1, got {self.direction!r}")

    def position_signals(self, t):
        w = self.direction * 2 * np.pi / self.period
        c, s = np.cos(w * t), np.sin(w * t)
        R, z = self.radius, np.zeros_like(t)
        x = np.stack([self.center[0] + R * c, self.center[1] + R * s, np.full_like(t, self.height)], -1)
        xd = np.stack([-R * w * s, R * w * c, z], -1)
        xdd = np.stack([-R * w**2 * c, -R * w**2 * s, z], -1)
        return x, xd, xdd


@dataclass(frozen=True)
class Swing3DTask(_PositionTask):
    """A 3-D oscillation x_i = offset_i + A_i sin(2 pi f_i t + phase_i) (section 6.4.1).

    amplitudes (m), frequencies (Hz, >= 0), phases (rad), offset relative to home (m).
    """

    amplitudes: tuple[float, float, float] = (0.02, 0.02, 0.01)
    frequencies: tuple[float, float, float] = (0.25, 0.5, 0.25)
    phases: tuple[float, float, float] = (0.0, 0.0, 1.5707963267948966)
    offset: tuple[float, float, float] = (0.0, 0.0, 0.05)

    name = "swing3d"

    def __post_init__(self):
        super().__post_init__()
        for key in ("amplitudes", "frequencies", "phases", "offset"):
            _vector(self, key, 3)
        if min(self.frequencies) < 0:
            raise ValueError(f"task.frequencies must be >= 0 Hz, got {self.frequencies}")

    def position_signals(self, t):
        A, ph, off = np.array(self.amplitudes), np.array(self.phases), np.array(self.offset)
        w = 2 * np.pi * np.array(self.frequencies)
        arg = w * t[:, None] + ph
        return off + A * np.sin(arg), A * w * np.cos(arg), -A * w**2 * np.sin(arg)


@dataclass(frozen=True)
class LetterMTask(_PositionTask):
    """A letter M through waypoints, minimum-jerk between consecutive ones (section 6.4.1).

    waypoints : (k, 3) positions relative to home, m; each must lie in the box
        [extent_low, extent_high]. segment_duration : s per segment. repeat : after the
        last waypoint, go back to the first and start again (the closing segment is the
        M's baseline); otherwise hold the last waypoint. Velocity and acceleration are 0
        at each waypoint, so both are continuous along the path.
    """

    waypoints: tuple[tuple[float, float, float], ...] = (
        (-0.03, -0.03, 0.05),
        (-0.03, 0.03, 0.05),
        (0.0, 0.0, 0.05),
        (0.03, 0.03, 0.05),
        (0.03, -0.03, 0.05),
    )
    segment_duration: float = 2.0
    repeat: bool = True
    extent_low: tuple[float, float, float] = (-0.05, -0.05, 0.0)
    extent_high: tuple[float, float, float] = (0.05, 0.05, 0.10)

    name = "letter_m"

    def __post_init__(self):
        super().__post_init__()
        _check_finite(self, ("segment_duration",))
        if self.segment_duration <= 0:
            raise ValueError(f"task.segment_duration must be > 0 s, got {self.segment_duration}")
        _vector(self, "extent_low", 3)
        _vector(self, "extent_high", 3)
        lo, hi = np.array(self.extent_low), np.array(self.extent_high)
        if np.any(lo > hi):
            raise ValueError(f"task.extent_low must be <= task.extent_high, got {lo} and {hi}")
        W = np.asarray(self.waypoints, dtype=float)
        if W.ndim != 2 or W.shape[1] != 3 or W.shape[0] < 2 or not np.all(np.isfinite(W)):
            raise ValueError(
                f"task.waypoints must be at least 2 finite (x, y, z) points, got {self.waypoints!r}"
            )
        for i, w in enumerate(W):
            if np.any(w < lo) or np.any(w > hi):
                raise ValueError(
                    f"task.waypoints[{i}] = {w.tolist()} lies outside the extent box "
                    f"[{lo.tolist()}, {hi.tolist()}] (task.extent_low/extent_high)"
                )
        if not isinstance(self.repeat, bool):
            raise ValueError(f"task.repeat must be true or false, got {self.repeat!r}")
        object.__setattr__(self, "waypoints", tuple(tuple(float(v) for v in w) for w in W))

    def position_signals(self, t):
        W = np.asarray(self.waypoints)
        if self.repeat:
            starts, ends = W, np.roll(W, -1, axis=0)
        else:
            starts, ends = W[:-1], W[1:]
        n_seg, T = len(starts), self.segment_duration
        k = np.floor(np.maximum(t, 0.0) / T).astype(int)
        tau = np.clip(np.maximum(t, 0.0) / T - k, 0.0, 1.0)
        if self.repeat:
            k = k % n_seg
        else:
            done = k >= n_seg
            k = np.minimum(k, n_seg - 1)
            tau = np.where(done, 1.0, tau)
        # Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5.
        s = tau**3 * (10 - 15 * tau + 6 * tau**2)
        sd = 30 * tau**2 * (1 - tau) ** 2 / T
        sdd = 60 * tau * (1 - 3 * tau + 2 * tau**2) / T**2
        d = ends[k] - starts[k]
        return starts[k] + s[:, None] * d, sd[:, None] * d, sdd[:, None] * d


TASKS: dict[str, type[_Task]] = {
    cls.name: cls
    for cls in (RegulationTask, RegulationScaledTask, TrackingTask, TrackingScaledTask,
                PaperLiteralTask, CircleTask, Swing3DTask, LetterMTask, TuningTask)
}


def task_from_config(cfg):
    """The task settings named by ``cfg["name"]`` (a dict or OmegaConf node).

    Raises
    ------
    ValueError
        For an unknown task name (listing the known ones), an unknown key, or a bad value;
        the message names the key.
    """
    if isinstance(cfg, _Task):
        return cfg
    d = to_plain_dict(cfg, "task")
    name = d.pop("name", None)
    if name not in TASKS:
        raise ValueError(f"task.name {name!r} is not a known task; known: {sorted(TASKS)}")
    cls = TASKS[name]
    known = {f.name for f in fields(cls) if f.init}
    for key in d:
        if key not in known:
            raise ValueError(f"task.{key} is not a key of task {name!r} (known: {sorted(known)})")
    if cls is LetterMTask and "waypoints" in d:
        d["waypoints"] = tuple(tuple(w) for w in d["waypoints"])
    return cls(**check_scalar_fields(cls, d, "task"))


# ------------------------------------------------------------------------- assembling


def _check_names(names: Sequence[str], task) -> tuple[str, ...]:
    names = tuple(names)
    allowed = set(POSE6_NAMES)
    for n in names:
        if n not in allowed:
            raise ValueError(f"pose_names contains {n!r}; known coordinates: {POSE6_NAMES}")
    if task.kind == "position" and not set(_POSITION_NAMES) <= set(names):
        raise ValueError(
            f"task {task.name!r} moves x, y, z and needs a 6-dof robot; pose_names = {names}"
        )
    if task.kind == "euler" and not set(EULER_NAMES) <= set(names):
        raise ValueError(f"task {task.name!r} needs omega, phi, psi in pose_names = {names}")
    return names


def _assemble(names, euler, position):
    """Columns in ``names`` order from (m, 3) Euler and position triples (or None: hold 0)."""
    m = (euler or position)[0].shape[0]
    out = []
    for i in range(3):
        cols = []
        for n in names:
            if n in EULER_NAMES:
                src, j = euler, EULER_NAMES.index(n)
            else:
                src, j = position, _POSITION_NAMES.index(n)
            cols.append(np.zeros(m) if src is None else src[i][:, j])
        out.append(np.stack(cols, -1))
    return tuple(out)


def _analytic_generator(task, names) -> Generator:
    if task.kind == "euler":
        return lambda t: _assemble(names, task.euler_signals(t), None)
    orient = np.asarray(task.orientation)

    def gen(t):
        z = np.zeros((t.size, 3))
        euler = (np.broadcast_to(orient, (t.size, 3)), z, z)
        return _assemble(names, euler, task.position_signals(t))

    return gen


def _tracking_generator(task: TrackingTask, names, arm_cfg, arm_trajectory, arm_disturbance):
    from lt.tasks.arm_sim import smr_trajectory
    from lt.tasks.serial_arm import arm_from_config

    if arm_trajectory is None:
        arm_trajectory = smr_trajectory(arm_from_config(arm_cfg), task.duration, disturbance=arm_disturbance)
    tr = arm_trajectory
    if tr.t[-1] < task.duration - 1e-9:
        raise ValueError(
            f"the arm trajectory ends at {tr.t[-1]} s, before task.duration = {task.duration} s"
        )
    if tr.status != "ok":
        raise ValueError(f"the arm simulation failed ({tr.status}: {tr.message})")
    grid = time_grid(task.duration, task.dt)
    if len(tr.t) == len(grid) and np.allclose(tr.t, grid):
        p, v, a = tr.position, tr.velocity, tr.acceleration
    else:
        p, v, a = _hermite(tr.t, tr.position, tr.velocity, tr.acceleration, grid)
    origin = np.asarray(task.tracker_origin)
    x = pointing_angles_path(p, origin, task.omega, task.beam_axis, initial=task.branch_hint)
    xd, xdd = pointing_rates(x, p, v, a, origin, task.beam_axis)
    g = task.phi_gain
    # Columns 1 (phi) and, with psi_source = "pointing", 2 (psi) come from the geometry.
    geo = [1, 2] if task.psi_source == "pointing" else [1]
    scale = np.array([1.0, g, 1.0])
    y, yd, ydd = (arr * scale for arr in (x, xd, xdd))

    def gen(t):
        om, ps = task._omega_psi(t)
        gv, gd, ga = _hermite(grid, y, yd, ydd, t)
        e = [np.stack([om[i], np.zeros_like(t), ps[i]], -1) for i in range(3)]
        for i, src in enumerate((gv, gd, ga)):
            e[i][:, geo] = src[:, geo]
        return _assemble(names, tuple(e), None)

    return gen, grid


def make_reference(
    task,
    pose_names: Sequence[str] = EULER_NAMES,
    *,
    arm=None,
    arm_trajectory=None,
    arm_disturbance: Disturbance | None = None,
) -> Reference:
    """Build the reference of a task on its time grid.

    Parameters
    ----------
    task : mapping, OmegaConf node or task dataclass
        ``conf/task/*.yaml``; ``name`` picks the task (see ``TASKS``).
    pose_names : sequence of str
        The robot's pose coordinates, e.g. ``EULER_NAMES`` (3-SPS-1S) or ``POSE6_NAMES``
        (6-PUS). Coordinates a task does not move are held at home (0, zero rates).
    arm : mapping, OmegaConf node or ArmConfig, optional
        ``tracking`` only: the welding arm (``conf/arm/*.yaml``); default ``ArmConfig()``.
    arm_trajectory : ArmTrajectory, optional
        ``tracking`` only: use this SMR trajectory instead of simulating (or loading) one.
    arm_disturbance : Disturbance, optional
        ``tracking`` only: floor torque acting on the arm while it is simulated.

    Returns
    -------
    Reference
        Sampled at t_k = k dt, with a ``generator`` for evaluation at any t.
    """
    task = task_from_config(task)
    names = _check_names(pose_names, task)
    if isinstance(task, TrackingTask):
        gen, grid = _tracking_generator(task, names, arm, arm_trajectory, arm_disturbance)
    else:
        gen, grid = _analytic_generator(task, names), time_grid(task.duration, task.dt)
    x, xd, xdd = gen(grid)
    return Reference(
        t=grid, names=names, x_d=x, xdot_d=xd, xddot_d=xdd, task=task.name, generator=gen,
        allow_singular_start=task.allow_singular_start,
    )
