"""Task settings: what each task of paper sections 2 and 6.4.1 asks the robot to do.

Frozen dataclasses, validated on construction with errors that name the key; each
computes its signals on a time grid (``euler_signals`` or ``position_signals``). The
registry that builds them from ``conf/task/*.yaml`` is ``lt.tasks.references``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lt.tasks.pointing import E_X
from lt.tasks.signals import unit_ramp, unit_step

__all__ = ["RegulationTask", "TrackingTask", "PaperLiteralTask", "TuningTask", "CircleTask", "Swing3DTask",
           "LetterMTask"]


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
    #: The task's name, the class's own unless a preset (``type: <task>`` in its YAML) names it.
    name: str = ""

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

    name: str = "regulation"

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

    name: str = "paper_literal"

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

    name: str = "tuning"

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

    name: str = "tracking"

    def __post_init__(self):
        super().__post_init__()
        for key in ("tracker_origin", "beam_axis", "branch_hint"):
            _vector(self, key, 3)
        if not any(self.beam_axis):
            raise ValueError("task.beam_axis must not be zero")
        if self.psi_source not in ("ramp", "pointing"):
            raise ValueError(f"task.psi_source must be 'ramp' or 'pointing', got {self.psi_source!r}")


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

    name: str = "circle"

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

    name: str = "swing3d"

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

    name: str = "letter_m"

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
