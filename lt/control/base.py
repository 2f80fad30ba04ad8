"""The digital controller shared by every scheme (template method).

``Controller`` owns what all schemes share: the sample rate and zero-order hold, the
internal state and its reset, the plant model a model-based law needs (with an optional
mismatch factor), and the actuator stage tau = J^-T u with its condition check and
force clipping. A scheme supplies only its id, which gains it takes and how they are
checked; its law is a compiled kernel in ``lt.control.laws``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping

import numpy as np

from lt.control import laws
from lt.control.fuzzy import CompiledRuleBase, RuleBase

__all__ = ["Controller", "ActuatorOutput", "axis_gain"]


def axis_gain(gains: Mapping, key: str, n: int, *, positive: bool = False, where: str = "ctrl") -> np.ndarray:
    """A per-axis gain of length n from a scalar or a list; ValueError naming the key."""
    if key not in gains:
        raise ValueError(f"{where}.{key} is missing")
    try:
        value = np.asarray(gains[key], dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}.{key} must be numeric, got {gains[key]!r}") from exc
    if value.ndim == 0:
        value = np.full(n, float(value))
    if value.shape != (n,):
        raise ValueError(f"{where}.{key} needs 1 or {n} values, got {value.size}")
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{where}.{key} must be finite, got {value}")
    if positive and np.any(value <= 0):
        raise ValueError(f"{where}.{key} must be > 0, got {value}")
    if not positive and np.any(value < 0):
        raise ValueError(f"{where}.{key} must be >= 0, got {value}")
    return value


@dataclass(frozen=True)
class ActuatorOutput:
    """The actuator stage's result: forces (N), whether they were clipped, cond(J), and
    whether the pose was too close to a singularity for any force to be applied."""

    tau: np.ndarray
    clipped: bool
    condition: float
    singular: bool


class Controller:
    """A digital controller at ``rate_hz`` with zero-order hold.

    Call it as ``controller(t, x, xdot, x_d, xdot_d, xddot_d) -> u``: a new sample is
    taken when t reaches the next sample instant (the first at t = 0), otherwise the
    held output is returned. ``u`` is the generalised force on the pose coordinates
    (N for positions, N m for angles); ``actuator_forces(x, u)`` maps it to the actuators.

    Parameters
    ----------
    robot : lt.robots.Robot
    gains : mapping
        The scheme's gains, per axis (a scalar applies to every axis).
    rate_hz : float
        Sample rate, Hz.
    model_mismatch : float
        The model-based laws use ``model_mismatch`` times the robot's M and h.
    max_condition : float
        cond(J) beyond which the actuator stage refuses the step (a singular pose).
    rule_base : RuleBase, optional
        For the fuzzy schemes.
    """

    scheme: ClassVar[str]
    needs_model: ClassVar[bool] = False
    needs_rules: ClassVar[bool] = False

    def __init__(self, robot, gains: Mapping, *, rate_hz: float = 1000.0, model_mismatch: float = 1.0,
                 max_condition: float = 1e4, rule_base: RuleBase | None = None):
        where = f"ctrl.{self.scheme}"
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"{where}.rate_hz must be > 0, got {rate_hz}")
        if not (np.isfinite(model_mismatch) and model_mismatch > 0):
            raise ValueError(f"{where}.model_mismatch must be > 0, got {model_mismatch}")
        if not max_condition > 1:
            raise ValueError(f"{where}.max_condition must exceed 1, got {max_condition}")
        if self.needs_rules and rule_base is None:
            raise ValueError(f"{where}.rules: this scheme needs a rule base")
        self.robot = robot
        self.rate_hz = float(rate_hz)
        self.model_mismatch = float(model_mismatch)
        self.max_condition = float(max_condition)
        self.rule_base = rule_base
        self.gains = dict(gains)
        self.params = self._pack(self.gains, robot.n_dof, where)
        self.force_limit = np.asarray(robot.force_limit, dtype=float)
        self.reset()

    # -- what a scheme supplies ---------------------------------------------------------
    def _pack(self, gains: Mapping, n: int, where: str) -> np.ndarray:
        raise NotImplementedError

    @property
    def scheme_id(self) -> int:
        return laws.SCHEMES[self.scheme]

    @property
    def rules(self) -> CompiledRuleBase:
        """The compiled rule base the kernel receives (a placeholder for crisp schemes)."""
        return (self.rule_base or _placeholder_rule_base()).compiled

    # -- shared behaviour -------------------------------------------------------------
    @property
    def sample_time(self) -> float:
        return 1.0 / self.rate_hz

    def reset(self) -> None:
        """Forget everything of the previous run: state, held output, counters."""
        self.state = np.zeros(laws.state_size(self.robot.n_dof))
        self._held = np.zeros(self.robot.n_dof)
        self._samples_taken = 0
        self.samples = 0
        self.clipped_samples = 0

    def model(self, x, xdot) -> tuple[np.ndarray, np.ndarray]:
        """The controller's plant model (M, h), scaled by ``model_mismatch``."""
        f = self.model_mismatch
        return f * self.robot.mass_matrix(x), f * self.robot.bias_force(x, xdot)

    def __call__(self, t, x, xdot, x_d, xdot_d, xddot_d) -> np.ndarray:
        n = self.robot.n_dof
        if t + 1e-9 * self.sample_time >= self._samples_taken * self.sample_time:
            x, xdot = np.asarray(x, float), np.asarray(xdot, float)
            if self.needs_model:
                M, h = self.model(x, xdot)
            else:
                M, h = np.zeros((n, n)), np.zeros(n)
            self._held = laws.control_law(
                self.scheme_id, self.params, self.state, self.rules, self.sample_time, float(t), x, xdot,
                np.asarray(x_d, float), np.asarray(xdot_d, float), np.asarray(xddot_d, float), M, h,
            )
            self._samples_taken = int(np.floor(t / self.sample_time + 1e-9)) + 1
            self.samples += 1
        return self._held.copy()

    def actuator_forces(self, x, u) -> ActuatorOutput:
        """tau = J^-T u clipped to the robot's force limits; records the clipping.

        At a pose whose cond(J) exceeds ``max_condition`` no force is applied and the
        output reports the condition: the simulation ends such a run as singular.
        """
        J = self.robot.jacobian(x)
        tau, clipped, cond = laws.actuator_stage(J, np.asarray(u, float), self.force_limit, self.max_condition)
        self.state[2 * self.robot.n_dof] = 1.0 if clipped else 0.0
        self.clipped_samples += int(clipped)
        return ActuatorOutput(tau, bool(clipped), float(cond), not cond <= self.max_condition)


_PLACEHOLDER: list[RuleBase] = []


def _placeholder_rule_base() -> RuleBase:
    from lt.control.registry import load_rules

    if not _PLACEHOLDER:
        _PLACEHOLDER.append(load_rules("fsmc_3sps"))
    return _PLACEHOLDER[0]
