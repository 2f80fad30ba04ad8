"""``check_robot(robot)``: the named checks every robot model must pass.

In the manner of Gymnasium's ``check_env``: each check is a function of the robot that
raises ``RobotCheckError`` naming itself and what it measured. The oracles are
physical or numerical, never the model's own output: the forward kinematics must
invert the inverse kinematics, the Jacobian must be the derivative of the inverse
kinematics (central differences), forward dynamics must invert inverse dynamics, free
motion without gravity must conserve energy (the shared RK4, ``lt.integrate``), the
bias force at rest must be the gradient of the potential energy (statics), and bad
input must raise a ``ValueError``.

What a robot provides for them: ``model`` (a record with registered kernels),
``n_dof``, ``n_act``, ``sample_workspace(n, seed)``, ``inverse_kinematics``,
``forward_kinematics(q, guess=...)``, ``jacobian``, ``forward_dynamics``,
``inverse_dynamics``, ``bias_force``, ``kinetic_energy``, ``potential_energy`` and
``replace(gravity=...)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lt.robots import kernels

__all__ = ["RobotCheckError", "CHECKS", "check_robot"]


class RobotCheckError(AssertionError):
    """A named robot check failed; ``check`` is its name."""

    def __init__(self, check: str, message: str):
        super().__init__(f"check_robot: {check!r} failed: {message}")
        self.check = check


def _poses(robot, n: int, seed: int) -> np.ndarray:
    return np.ascontiguousarray(robot.sample_workspace(n, seed=seed), dtype=float)


def _rates(robot, x: np.ndarray, seed: int, scale: float) -> np.ndarray:
    return scale * np.random.default_rng(seed).normal(size=x.shape)


def _relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def check_kernels(robot, seed: int) -> str:
    """Every kernel operation is registered for the robot's model record, and its limits
    record's ``physical`` gives one flag per physical check."""
    missing = [op for op in kernels.MODEL_OPERATIONS if op not in kernels.registered(robot.model)]
    if missing:
        raise RobotCheckError("kernels", f"{type(robot.model).__name__} registers no {missing}")
    limits = robot.limits
    if "physical" not in kernels.registered(limits):
        raise RobotCheckError("kernels", f"the limits record {type(limits).__name__} registers no 'physical'")
    flags = kernels.physical_one(limits, np.ascontiguousarray(robot.home_pose, dtype=float))
    if flags.shape != (len(robot.physical_checks),):
        raise RobotCheckError("kernels", f"physical gives {flags.shape[0]} flags for the "
                              f"{len(robot.physical_checks)} physical checks {robot.physical_checks}")
    return (f"{type(robot.model).__name__}: {', '.join(kernels.MODEL_OPERATIONS)}; "
            f"{type(limits).__name__}: physical ({len(flags)} checks)")


def check_ik_fk_round_trip(robot, seed: int) -> str:
    """FK(IK(x)) = x from a start 0.01 away, over sampled workspace poses."""
    x = _poses(robot, 8, seed)
    q = robot.inverse_kinematics(x)
    back = robot.forward_kinematics(q, guess=x + 0.01)
    err = float(np.max(np.abs(back - x)))
    if not err < 1e-7:
        raise RobotCheckError("ik_fk_round_trip", f"|FK(IK(x)) - x| = {err:.3g} (> 1e-7) over {len(x)} poses")
    return f"max |FK(IK(x)) - x| = {err:.1e}"


def check_jacobian(robot, seed: int) -> str:
    """J(x) against central differences of IK, step 1e-6."""
    x = _poses(robot, 4, seed)
    h = 1e-6
    eye = np.eye(robot.n_dof)
    fd = np.stack([(robot.inverse_kinematics(x + h * e) - robot.inverse_kinematics(x - h * e)) / (2 * h) for e in eye],
                  axis=-1)
    err = _relative(robot.jacobian(x), fd)
    if not err < 1e-6:
        raise RobotCheckError("jacobian", f"J differs from central differences of IK by {err:.3g} (relative, > 1e-6)")
    return f"relative error against central differences {err:.1e}"


def check_inverse_forward_dynamics(robot, seed: int) -> str:
    """forward_dynamics(x, xd, inverse_dynamics(x, xd, xdd)) = xdd."""
    x = _poses(robot, 6, seed)
    xd, xdd = _rates(robot, x, seed, 0.3), _rates(robot, x, seed + 1, 2.0)
    back = robot.forward_dynamics(x, xd, robot.inverse_dynamics(x, xd, xdd))
    err = _relative(back, xdd)
    if not err < 1e-8:
        raise RobotCheckError("inverse_forward_dynamics", f"forward(inverse(xdd)) differs from xdd by {err:.3g}")
    return f"relative error {err:.1e}"


def check_energy_conservation(robot, seed: int) -> str:
    """Free motion (tau = 0, no gravity) from the home pose keeps T + V within 1e-6 of T(0)
    over 0.3 s."""
    from lt.integrate import simulate_free

    free = robot.replace(gravity=(0.0, 0.0, 0.0))
    x0 = free.home_pose
    xd0 = _rates(free, x0, seed, 0.05)
    xs, xds = simulate_free(free, x0, xd0, 0.3, dt=1e-3)
    if not np.all(np.isfinite(xs)):
        raise RobotCheckError("energy_conservation", f"free motion from {x0.tolist()} left the reachable set")
    energy = free.kinetic_energy(xs, xds) + free.potential_energy(xs)
    drift = float(np.max(np.abs(energy - energy[0])) / free.kinetic_energy(x0, xd0))
    if not drift < 1e-6:
        raise RobotCheckError("energy_conservation", f"energy drifts by {drift:.3g} of T(0) in 0.3 s (> 1e-6)")
    return f"energy drift {drift:.1e} of T(0)"


def check_statics(robot, seed: int) -> str:
    """At rest the bias force is the gradient of the potential energy (central differences)."""
    x = _poses(robot, 4, seed)
    h = 1e-6
    grad = np.stack([(robot.potential_energy(x + h * e) - robot.potential_energy(x - h * e)) / (2 * h)
                     for e in np.eye(robot.n_dof)], axis=-1)
    h0 = robot.bias_force(x, np.zeros_like(x))
    scale = max(float(np.max(np.abs(grad))), 1e-9)
    err = float(np.max(np.abs(h0 - grad))) / scale
    if not err < 1e-6:
        raise RobotCheckError("statics", f"h(x, 0) differs from grad V by {err:.3g} of max |grad V| = {scale:.3g}")
    if scale == 1e-9:
        return f"balanced: h(x, 0) = grad V = 0 to {err * scale:.1e}"
    return f"relative error against grad V {err:.1e}"


def check_bad_input(robot, seed: int) -> str:
    """NaN poses, wrong widths and wrong force shapes raise ValueError."""
    n = robot.n_dof
    cases = {
        "inverse_kinematics(NaN)": lambda: robot.inverse_kinematics(np.full(n, np.nan)),
        "jacobian(width n_dof + 1)": lambda: robot.jacobian(np.zeros(n + 1)),
        "forward_dynamics(tau of width n_act + 1)": lambda: robot.forward_dynamics(
            np.zeros(n), np.zeros(n), np.zeros(robot.n_act + 1)),
    }
    for name, call in cases.items():
        try:
            call()
        except ValueError:
            continue
        except Exception as exc:  # noqa: BLE001 (any other error is the failure being reported)
            raise RobotCheckError("bad_input", f"{name} raised {type(exc).__name__}, not ValueError") from exc
        raise RobotCheckError("bad_input", f"{name} raised nothing")
    return f"{len(cases)} bad calls raise ValueError"


#: The checks, in the order they run.
CHECKS: dict[str, Callable] = {
    "kernels": check_kernels,
    "ik_fk_round_trip": check_ik_fk_round_trip,
    "jacobian": check_jacobian,
    "inverse_forward_dynamics": check_inverse_forward_dynamics,
    "energy_conservation": check_energy_conservation,
    "statics": check_statics,
    "bad_input": check_bad_input,
}


def check_robot(robot, *, seed: int = 0, skip: tuple[str, ...] = ()) -> dict[str, str]:
    """Run every named check (``CHECKS``) on ``robot``; raise on the first that fails.

    Parameters
    ----------
    robot
        A robot model (see the module docstring for what it must provide).
    seed : int
        Seeds the sampled poses and rates.
    skip : tuple of str
        Checks not to run (a model known to fail one, e.g. the printed 3-SPS-1S
        dynamics and ``energy_conservation``).

    Returns
    -------
    dict
        Check name -> what it measured.

    Raises
    ------
    RobotCheckError
        Naming the check that failed (``err.check``) and what it measured.
    """
    unknown = sorted(set(skip) - set(CHECKS))
    if unknown:
        raise ValueError(f"check_robot: unknown check(s) {unknown}; known: {', '.join(CHECKS)}")
    return {name: fn(robot, seed) for name, fn in CHECKS.items() if name not in skip}
