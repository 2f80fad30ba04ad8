"""The floor-vibration disturbance p(t) of paper section 2.

Other machines on the welding line shake the floor; the paper models it as
p(t) = 0.1 sin(2 pi 5 t), ten times the frequency of the arm's reference. Here it is an
additive generalised force on every controlled axis of a plant, scaled per axis by a
weight. The value is in the axis's generalised-force unit: N m for an Euler angle or a
revolute joint, N for a Cartesian position. No controller sees p(t) unless it is given
it explicitly (PAPER_NOTES, "Controllers").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

__all__ = ["Disturbance", "INJECTION_POINTS", "disturbance_from_config", "to_plain_dict"]

#: Where a plant adds p(t): to the generalised force on the pose coordinates
#: (u + p, the default), or to the actuator forces before the J^T map (tau + p).
INJECTION_POINTS = ("generalised_force", "actuator_force")
_KINDS = ("none", "sinusoid")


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
    """A sinusoidal additive disturbance, p_i(t) = w_i A sin(2 pi f t + phase).

    Parameters
    ----------
    kind : {"none", "sinusoid"}
        ``"none"`` gives p = 0 on every axis.
    amplitude : float
        A, in the axis's generalised-force unit (N m or N). Paper: 0.1.
    frequency : float
        f in Hz, >= 0. Paper: 5.
    phase : float
        Phase in rad.
    default_weight : float
        Weight of an axis not listed in ``weights``.
    weights : mapping of str to float
        Per-axis weights keyed by pose or joint name, e.g. ``{"omega": 0.0}``.
    injection : {"generalised_force", "actuator_force"}
        Where the plant adds p(t); see ``INJECTION_POINTS``.
    """

    kind: Literal["none", "sinusoid"] = "none"
    amplitude: float = 0.1
    frequency: float = 5.0
    phase: float = 0.0
    default_weight: float = 1.0
    weights: Mapping[str, float] = field(default_factory=dict)
    injection: Literal["generalised_force", "actuator_force"] = "generalised_force"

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
        t = np.asarray(t, dtype=float)
        w = self.axis_weights(names)
        if self.kind == "none":
            return np.zeros(t.shape + w.shape)
        s = self.amplitude * np.sin(2.0 * np.pi * self.frequency * t + self.phase)
        return s[..., None] * w

    def as_callable(self, names: Sequence[str]) -> Callable[[float], np.ndarray] | None:
        """A fast scalar-time function t -> p(t) of shape (n_axes,), or None for "none".

        Integrators call it at every stage, so it avoids the array set-up of ``evaluate``.
        """
        if self.kind == "none":
            return None
        w = self.axis_weights(names)
        a, om, ph = float(self.amplitude), 2.0 * math.pi * float(self.frequency), float(self.phase)

        def p(t: float) -> np.ndarray:
            return (a * math.sin(om * t + ph)) * w

        return p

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
    known = {"kind", "amplitude", "frequency", "phase", "default_weight", "weights", "injection"}
    for key in d:
        if key not in known:
            raise ValueError(f"disturbance.{key} is not a known key (known: {sorted(known)})")
    if d.get("weights") is None:
        d["weights"] = {}
    return Disturbance(**d)
