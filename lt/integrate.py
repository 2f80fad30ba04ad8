"""Fixed-step integrators for mechanical systems (state z = [x, xdot])."""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["rk4_step", "simulate_free"]


def rk4_step(f: Callable[[float, np.ndarray], np.ndarray], t: float, z: np.ndarray, dt: float) -> np.ndarray:
    """One classical Runge-Kutta step of zdot = f(t, z)."""
    k1 = f(t, z)
    k2 = f(t + dt / 2, z + dt / 2 * k1)
    k3 = f(t + dt / 2, z + dt / 2 * k2)
    k4 = f(t + dt, z + dt * k3)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def simulate_free(robot, x0, xdot0, duration: float, dt: float = 1e-3, tau=None) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the robot's forward dynamics with constant actuator forces (default 0).

    Returns the poses and pose rates at every step, each of shape (n + 1, n_dof).
    """
    if duration <= 0 or dt <= 0:
        raise ValueError(f"duration and dt must be positive, got duration={duration}, dt={dt}")
    n = int(round(duration / dt))
    d = robot.n_dof
    tau = np.zeros(robot.n_act) if tau is None else np.asarray(tau, float)

    def f(_t, z):
        return np.concatenate([z[d:], robot.forward_dynamics(z[:d], z[d:], tau)])

    z = np.concatenate([np.asarray(x0, float), np.asarray(xdot0, float)])
    out = np.empty((n + 1, 2 * d))
    out[0] = z
    for k in range(n):
        z = rk4_step(f, k * dt, z, dt)
        out[k + 1] = z
    return out[:, :d], out[:, d:]
