"""The digital controller shared by every scheme (template method).

``Controller`` owns what all schemes share: the sample rate, the state and its reset,
the model mismatch factor and the force limits. Its behaviour, the zero-order hold, the
law, the actuator stage tau = J^-T u with its condition check and the force clipping, is
the compiled ``lt.control.step.controller_step``, the very code the simulation loop
runs. A scheme supplies only which gains it takes, how they are checked and packed into
its gains record (``lt.control.laws``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Mapping

import numpy as np

from lt.control import laws
from lt.control.fuzzy import RuleBase
from lt.control.step import ControllerRecord, controller_step, new_state
from lt.robots import kernels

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
        self.force_limit = np.asarray(robot.force_limit, dtype=float)
        self.record = ControllerRecord(self._pack(self.gains, robot.n_dof, where), self.sample_time,
                                       self.model_mismatch, self.force_limit, self.max_condition)
        self.reset()

    # -- what a scheme supplies ---------------------------------------------------------
    def _pack(self, gains: Mapping, n: int, where: str) -> tuple:
        """The scheme's gains record (``lt.control.laws``), checked; ValueError naming the key."""
        raise NotImplementedError

    # -- shared behaviour -------------------------------------------------------------
    @property
    def params(self) -> tuple:
        """The gains record the compiled law reads."""
        return self.record.gains

    @property
    def needs_model(self) -> bool:
        """Whether the law reads the plant model (M, h)."""
        return laws.needs_model(self.record.gains)

    @property
    def sample_time(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def samples(self) -> int:
        """Samples taken since the last reset."""
        return int(self.state.counters[1])

    @property
    def clipped_samples(self) -> int:
        """Samples whose actuator forces were clipped since the last reset."""
        return int(self.state.counters[2])

    def reset(self) -> None:
        """Forget everything of the previous run: memory, held output, counters."""
        self.state = new_state(self.robot.n_dof, len(self.force_limit))

    def model(self, x, xdot) -> tuple[np.ndarray, np.ndarray]:
        """The controller's plant model (M, h), scaled by ``model_mismatch``."""
        f = self.model_mismatch
        return f * self.robot.mass_matrix(x), f * self.robot.bias_force(x, xdot)

    def __call__(self, t, x, xdot, x_d, xdot_d, xddot_d) -> np.ndarray:
        """u at time t (s) for the measured pose and rate and the reference: a new sample
        when t reaches the next sample instant, otherwise the held one."""
        x, xdot = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(xdot, dtype=float)
        J = kernels.jacobian_batch(self.robot.model, x[None])[0]
        controller_step(self.record, self.robot.model, self.state, float(t), x, xdot,
                        np.ascontiguousarray(x_d, dtype=float), np.ascontiguousarray(xdot_d, dtype=float),
                        np.ascontiguousarray(xddot_d, dtype=float), J, np.zeros(self.robot.n_dof))
        return self.state.u.copy()

    def actuator_forces(self, x, u) -> ActuatorOutput:
        """tau = J^-T u clipped to the robot's force limits; sets the law's clipped flag.

        At a pose whose cond(J) exceeds ``max_condition`` no force is applied and the
        output reports the condition: the simulation ends such a run as singular.
        """
        J = self.robot.jacobian(x)
        tau, clipped, cond = laws.actuator_stage(J, np.asarray(u, float), self.force_limit, self.max_condition)
        self.state.memory[2 * self.robot.n_dof] = 1.0 if clipped else 0.0
        return ActuatorOutput(tau, bool(clipped), float(cond), not cond <= self.max_condition)
