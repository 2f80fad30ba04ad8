"""One gravity treatment for every scheme.

Which scheme holds the load decides the 6-PUS comparison: its platform weighs 56.7 N, a
model-based law (SMC, F-SMC, computed torque) cancels that through its model's h(x, xdot),
and a PD with no integral and no model (F-PD) sags until its error pays for the weight.
``gravity`` chooses one treatment and applies it alike:

``model``
    Each law as written: the model-based laws' h includes gravity at the measured pose;
    PID and F-PD carry none (PID's integral learns it).
``feedforward``
    Every scheme gets the same static gravity feedforward, the force that holds the
    reference pose in the controller's model, u += g_m(x_d(t)) = h_m(x_d(t), 0); the
    model-based laws then use a gravity-free model, so gravity is counted once for all.
``none``
    No scheme compensates gravity: gravity-free models, no feedforward.

g_m and h_m are the controller's (mismatched) model, never the plant.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["GRAVITY_MODES", "law_model", "feedforward"]

GRAVITY_MODES = ("model", "feedforward", "none")


def _check(mode: str) -> None:
    if mode not in GRAVITY_MODES:
        raise ValueError(f"gravity must be one of {', '.join(GRAVITY_MODES)}, got {mode!r}")


def law_model(model, mode: str):
    """The robot whose M and h the model-based laws use: ``model`` itself for ``model``,
    the same robot with zero gravity otherwise."""
    _check(mode)
    if mode == "model":
        return model
    return type(model)(dataclasses.replace(model.params, gravity=(0.0, 0.0, 0.0)))


def feedforward(model, x_d: np.ndarray, mode: str) -> np.ndarray:
    """u_ff = h_m(x_d, 0) per sample for ``feedforward``, zeros otherwise; (N + 1, n_dof),
    N or N m, for absolute reference poses x_d (N + 1, n_dof)."""
    _check(mode)
    x_d = np.ascontiguousarray(x_d, dtype=float)
    if mode != "feedforward":
        return np.zeros_like(x_d)
    return np.ascontiguousarray(model.bias_force(x_d, np.zeros_like(x_d)))
