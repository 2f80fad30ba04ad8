"""The floor-vibration disturbance p(t) of paper section 2.

Other machines on the welding line shake the floor; the paper models it as
p(t) = 0.1 sin(2 pi 5 t), ten times the frequency of the arm's reference. Two readings:

``kind: sinusoid`` (the paper's)
    An additive generalised force on every controlled axis of a plant, scaled per axis
    by a weight. The value is in the axis's generalised-force unit: N m for an Euler
    angle or a revolute joint, N for a Cartesian position.
``kind: base_motion``
    The floor moves: the base frame accelerates by a(t) = A sin(2 pi f t + phase) n
    (A in m/s^2, n a unit direction in the base frame). In the base frame every moving
    mass m at r feels the fictitious force -m a(t), exactly like an extra gravity -a(t),
    so the generalised force is Q = -(dr_com/dx)^T m a(t) = -grad_x (m a . r_com). For a
    platform with centre of mass r_com = p + R e (R e in the base frame, p the
    reference point) and w = E(x) (Euler rates):

        Q_position = -m a,    Q_angles = E^T ((R e) x (-m a)),

    the moment of -m a about p mapped to the Euler angles. The 3-SPS-1S has no position
    coordinates and p = P fixed, so with its centre of mass at P (com_offset = 0, the
    default balanced head) Q = 0: a balanced wrist on a rigid base does not feel a
    uniform base acceleration, only its com offset does. The 6-PUS's sliders (mass m_s,
    along u_i) add -J^T (m_s u_i . a). Each robot computes Q in its compiled kernels
    (``base_acceleration_force``); the loop adds it at every RK4 stage (``lt.integrate``).

No controller sees the disturbance unless it is given it explicitly (PAPER_NOTES,
"Controllers").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from lt.config import check_scalar_fields

__all__ = [
    "Disturbance",
    "INJECTION_POINTS",
    "disturbance_from_config",
    "to_plain_dict",
]

#: Where a plant adds p(t): to the generalised force on the pose coordinates
#: (u + p, the default), or to the actuator forces before the J^T map (tau + p).
INJECTION_POINTS = ("generalised_force", "actuator_force")
_KINDS = ("none", "sinusoid", "base_motion")


def to_plain_dict(cfg, key: str) -> dict[str, Any]:
    """A config section as a plain dict: accepts a mapping or an OmegaConf node.

    Every ``lt.tasks`` config reader goes through here, so it lives in this dependency-free
    module. ``key`` names the section in the error message.
    """
    try:
        from omegaconf import DictConfig, OmegaConf
    except ImportError:  # omegaconf is optional for plain-dict users
        DictConfig = None
    if DictConfig is not None and isinstance(cfg, DictConfig):
        # Nested nodes become plain lists and dicts too.
        out = OmegaConf.to_container(cfg, resolve=True)
    elif isinstance(cfg, Mapping):
        out = dict(cfg)
    else:
        raise ValueError(f"{key} must be a mapping, got {type(cfg).__name__}")
    return {str(k): v for k, v in out.items()}


@dataclass(frozen=True)
class Disturbance:
    """A sinusoidal disturbance: p_i(t) = w_i A sin(2 pi f t + phase), or a base motion.

    Parameters
    ----------
    kind : {"none", "sinusoid", "base_motion"}
        ``"none"`` gives p = 0 on every axis; see the module docstring for the others.
    amplitude : float
        A: in the axis's generalised-force unit (N m or N) for ``sinusoid`` (paper: 0.1),
        the base acceleration in m/s^2 for ``base_motion``.
    frequency : float
        f in Hz, >= 0. Paper: 5.
    phase : float
        Phase in rad.
    default_weight : float
        Weight of an axis not listed in ``weights``.
    weights : mapping of str to float
        ``sinusoid``: per-axis weights keyed by pose or joint name, e.g. ``{"omega": 0.0}``.
    injection : {"generalised_force", "actuator_force"}
        Where the plant adds p(t); see ``INJECTION_POINTS``. A base motion acts on the
        masses, so it needs ``"generalised_force"``.
    direction : tuple of 3 float
        ``base_motion``: direction of a(t) in the base frame (normalised here; z up).
    """

    kind: Literal["none", "sinusoid", "base_motion"] = "none"
    amplitude: float = 0.1
    frequency: float = 5.0
    phase: float = 0.0
    default_weight: float = 1.0
    weights: Mapping[str, float] = field(default_factory=dict)
    injection: Literal["generalised_force", "actuator_force"] = "generalised_force"
    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"disturbance.kind must be one of {_KINDS}, got {self.kind!r}")
        if self.injection not in INJECTION_POINTS:
            raise ValueError(
                f"disturbance.injection must be one of {INJECTION_POINTS}, got {self.injection!r}"
            )
        for key in ("amplitude", "frequency", "phase", "default_weight"):
            if not math.isfinite(float(getattr(self, key))):
                raise ValueError(f"disturbance.{key} must be finite, got {getattr(self, key)!r}")
        if self.frequency < 0:
            raise ValueError(f"disturbance.frequency must be >= 0 Hz, got {self.frequency}")
        clean = {}
        for name, w in dict(self.weights).items():
            if not math.isfinite(float(w)):
                raise ValueError(f"disturbance.weights.{name} must be finite, got {w!r}")
            clean[str(name)] = float(w)
        object.__setattr__(self, "weights", clean)
        try:
            n = np.asarray(self.direction, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"disturbance.direction must be 3 numbers, got {self.direction!r}") from exc
        norm = float(np.linalg.norm(n)) if n.shape == (3,) else 0.0
        if n.shape != (3,) or not math.isfinite(norm) or norm < 1e-12:
            raise ValueError(f"disturbance.direction must be a nonzero finite 3-vector, got {self.direction!r}")
        object.__setattr__(self, "direction", tuple(float(v) for v in n / norm))
        if self.kind == "base_motion" and self.injection != "generalised_force":
            raise ValueError(
                "disturbance.injection must be 'generalised_force' for kind 'base_motion' "
                f"(the floor acts on the moving masses), got {self.injection!r}"
            )

    def axis_weights(self, names: Sequence[str]) -> np.ndarray:
        """Weights of shape (n_axes,) for the axes ``names``."""
        return np.array([self.weights.get(n, self.default_weight) for n in names], dtype=float)

    def evaluate(self, t, names: Sequence[str]) -> np.ndarray:
        """p(t) per axis.

        Parameters
        ----------
        t : float or array-like of shape (n,)
            Time in s.
        names : sequence of str
            Axis names, length n_axes.

        Returns
        -------
        ndarray of shape (n, n_axes), or (n_axes,) for a scalar t
            Generalised force per axis (N m or N).
        """
        if self.kind == "base_motion":
            raise ValueError("disturbance.kind 'base_motion' depends on the robot's pose: use "
                             "robot.base_acceleration_force(t, x, acceleration(t))")
        t = np.asarray(t, dtype=float)
        w = self.axis_weights(names)
        if self.kind == "none":
            return np.zeros(t.shape + w.shape)
        s = self.amplitude * np.sin(2.0 * np.pi * self.frequency * t + self.phase)
        return s[..., None] * w

    def acceleration(self, t) -> np.ndarray:
        """``base_motion``: the base acceleration a(t) in m/s^2, shape t.shape + (3,).

        Zero for the other kinds (their floor does not move).
        """
        t = np.asarray(t, dtype=float)
        if self.kind != "base_motion":
            return np.zeros(t.shape + (3,))
        s = self.amplitude * np.sin(2.0 * np.pi * self.frequency * t + self.phase)
        return s[..., None] * np.asarray(self.direction)

    def to_dict(self) -> dict[str, Any]:
        """Plain-dict form (for config hashes and result records)."""
        return {
            "kind": self.kind,
            "amplitude": float(self.amplitude),
            "frequency": float(self.frequency),
            "phase": float(self.phase),
            "default_weight": float(self.default_weight),
            "weights": dict(sorted(self.weights.items())),
            "injection": self.injection,
            "direction": list(self.direction),
        }




def disturbance_from_config(cfg) -> Disturbance:
    """Build a ``Disturbance`` from a dict or OmegaConf node (``conf/disturbance/*.yaml``).

    Unknown keys raise ValueError naming the key, so that a typo is not silently ignored.
    ``None`` gives the "none" disturbance.
    """
    if cfg is None:
        return Disturbance()
    d = to_plain_dict(cfg, "disturbance")
    d.pop("name", None)
    known = {"kind", "amplitude", "frequency", "phase", "default_weight", "weights", "injection", "direction"}
    for key in d:
        if key not in known:
            raise ValueError(f"disturbance.{key} is not a known key (known: {sorted(known)})")
    if d.get("weights") is None:
        d["weights"] = {}
    if "direction" in d and isinstance(d["direction"], (list, tuple)):
        d["direction"] = tuple(d["direction"])
    return Disturbance(**check_scalar_fields(Disturbance, d, "disturbance"))
