"""The design space of the robot-design optimisation (paper section 3.1): which parameter
fields of a robot preset vary, within which bounds, and the robots they build.

Design variables are scalar fields of the robot's parameter dataclass, plus the derived
variables its class lists in ``design_variables`` (the wrist's joint layout
``platform_offset_deg``, ``lt.robots.sps3``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

import lt.robots
from lt.optimize.ga import Bounds

__all__ = ["DERIVED", "ParameterSpec", "DesignSpace", "derived_variables"]


def derived_variables(kind: str) -> dict[str, tuple[Callable, Callable]]:
    """The derived design variables of robot ``kind``: name -> (apply(cfg, value) -> field
    changes, value_of(cfg) -> the preset's value), from its class's ``design_variables``."""
    return dict(getattr(lt.robots.KINDS[kind][0], "design_variables", {}))


#: Derived design variables per registered robot kind (``derived_variables``).
DERIVED: Mapping[str, dict[str, tuple[Callable, Callable]]] = {kind: derived_variables(kind) for kind in lt.robots.KINDS}


@dataclass(frozen=True)
class ParameterSpec:
    """One design variable: its bounds, desired value and closeness weight.

    Parameters
    ----------
    name : str
        A scalar field of the robot's parameter dataclass, or a derived variable.
    lower, upper : float
        Bounds in the field's unit (m or deg), ``lower < upper``.
    desired : float
        The value the installation asks for, inside the bounds.
    weight : float
        Weight w_k >= 0 of the normalised squared deviation from ``desired``.
    """

    name: str
    lower: float
    upper: float
    desired: float
    weight: float = 1.0

    def __post_init__(self):
        for attr in ("lower", "upper", "desired", "weight"):
            try:
                value = float(getattr(self, attr))
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{self.name}.{attr} must be a number, got {getattr(self, attr)!r}") from exc
            if not math.isfinite(value):
                raise ValueError(f"{self.name}.{attr} must be finite, got {value}")
            object.__setattr__(self, attr, value)
        if self.lower >= self.upper:
            raise ValueError(f"{self.name}.lower ({self.lower}) must be below {self.name}.upper ({self.upper})")
        if not self.lower <= self.desired <= self.upper:
            raise ValueError(f"{self.name}.desired ({self.desired}) must lie in [{self.lower}, {self.upper}]")
        if self.weight < 0:
            raise ValueError(f"{self.name}.weight must be >= 0, got {self.weight}")


@dataclass(frozen=True)
class DesignSpace:
    """Maps a design vector to a robot: the preset's config with some fields replaced.

    Parameters
    ----------
    preset : str
        The robot preset in ``conf/robot/`` that is the conventional design.
    base_config : mapping
        That preset's resolved config (``kind`` and every field).
    specs : tuple of ParameterSpec
    """

    preset: str
    base_config: Mapping
    specs: tuple[ParameterSpec, ...]

    def __post_init__(self):
        kind = self.base_config.get("kind")
        if kind not in lt.robots.KINDS:
            raise ValueError(f"robot preset {self.preset!r} has kind {kind!r}, not one of {sorted(lt.robots.KINDS)}")
        if not self.specs:
            raise ValueError("parameters must name at least one design variable")
        _, params_cls = lt.robots.KINDS[kind]
        defaults = params_cls()
        for spec in self.specs:
            if spec.name in derived_variables(kind):
                continue
            if spec.name not in params_cls.field_names() or not isinstance(getattr(defaults, spec.name), float):
                scalars = [f for f in params_cls.field_names() if isinstance(getattr(defaults, f), float)]
                raise ValueError(
                    f"parameters.{spec.name}: not a scalar parameter of {kind}; known: "
                    f"{', '.join(scalars + sorted(derived_variables(kind)))}"
                )
        object.__setattr__(self, "base_config", dict(self.base_config))
        object.__setattr__(self, "specs", tuple(self.specs))

    @property
    def kind(self) -> str:
        return self.base_config["kind"]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.specs)

    @property
    def bounds(self) -> Bounds:
        return Bounds(self.names, tuple(s.lower for s in self.specs), tuple(s.upper for s in self.specs))

    @property
    def desired(self) -> np.ndarray:
        return np.array([s.desired for s in self.specs])

    @property
    def weights(self) -> np.ndarray:
        return np.array([s.weight for s in self.specs])

    def preset_values(self) -> np.ndarray:
        """The conventional design's values of the design variables."""
        derived = derived_variables(self.kind)
        return np.array([
            derived[n][1](self.base_config) if n in derived else float(self.base_config[n]) for n in self.names
        ])

    def changes(self, x) -> dict:
        """The robot-config fields that design x (d,) sets, as plain Python values."""
        derived = derived_variables(self.kind)
        out: dict = {}
        for name, value in zip(self.names, np.asarray(x, dtype=float)):
            if name in derived:
                out.update(derived[name][0](self.base_config, float(value)))
            else:
                out[name] = float(value)
        return out

    def robot_config(self, x) -> dict:
        return {**self.base_config, **self.changes(x)}

    def build(self, x):
        """The robot for design x; ValueError when its parameters are not physical."""
        return lt.robots.from_config(self.robot_config(x))

    def distance(self, x) -> float:
        """sum_k w_k ((x_k - desired_k) / span_k)^2, dimensionless."""
        delta = (np.asarray(x, dtype=float) - self.desired) / self.bounds.span
        return float(np.sum(self.weights * delta**2))
