"""One closed-loop run: a robot, a controller, a reference and a disturbance.

``simulate`` prepares the compiled loop's inputs (``lt.sim.loop``) and wraps its output
in a ``SimResult`` whose arrays have the same shapes whether the run succeeded or
stopped early: a diverged run is a result with a status, never an exception.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

from lt.control import gravity as gravity_treatment
from lt.jit_cache import compile_timer
from lt.robots import kernels
from lt.sim import ahead, loop
from lt.sim.limits import LimitHit
from lt.sim.sensing import SensorModel, SensorRecord

__all__ = ["SimSettings", "SimResult", "simulate", "home_offset", "disturbance_record", "loop_settings", "run_loop"]

POSITION_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class SimSettings:
    """How a run is integrated and measured.

    Parameters
    ----------
    plant_substeps : int
        RK4 plant steps per controller sample (the plant step is T_c / plant_substeps).
    measurement : {"fk", "pose"}
        "fk": the controller sees the pose from the actuator coordinates by forward
        kinematics (Newton-Raphson from the previous measurement), as a real tracker
        does; "pose": it sees the true pose.
    fk_tolerance : float
        Newton-Raphson tolerance on |IK(x) - q|, m.
    fk_max_iterations : int
    angle_error_bound, position_error_bound : float
        A run whose error leaves these (rad, m) has diverged.
    rate_bound : float
        Likewise for any |xdot| (rad/s or m/s).
    limits : {"stop", "ignore"}
        "stop": a run whose reference or true pose reaches a physical limit (a joint out
        of its cone, a collision, an end stop) ends there with status "limit"
        (``lt.sim.limits``); "ignore": the limits are not checked.
    """

    plant_substeps: int = 1
    measurement: Literal["fk", "pose"] = "fk"
    fk_tolerance: float = 1e-10
    fk_max_iterations: int = 20
    angle_error_bound: float = 10.0
    position_error_bound: float = 0.5
    rate_bound: float = 1e3
    limits: Literal["stop", "ignore"] = "stop"

    def __post_init__(self):
        if int(self.plant_substeps) != self.plant_substeps or self.plant_substeps < 1:
            raise ValueError(f"sim.plant_substeps must be an integer >= 1, got {self.plant_substeps}")
        if self.measurement not in ("fk", "pose"):
            raise ValueError(f"sim.measurement must be 'fk' or 'pose', got {self.measurement!r}")
        for key in ("fk_tolerance", "angle_error_bound", "position_error_bound", "rate_bound"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"sim.{key} must be > 0, got {value}")
        if self.limits not in ("stop", "ignore"):
            raise ValueError(f"sim.limits must be 'stop' or 'ignore', got {self.limits!r}")
        if int(self.fk_max_iterations) < 1:
            raise ValueError(f"sim.fk_max_iterations must be >= 1, got {self.fk_max_iterations}")

    def error_bounds(self, names) -> np.ndarray:
        return np.array([self.position_error_bound if n in POSITION_NAMES else self.angle_error_bound for n in names])


@dataclass(frozen=True, eq=False)
class SimResult:
    """A run's signals at the controller samples, and how it ended.

    Attributes
    ----------
    t : ndarray (N + 1,)
        Sample times, s.
    pose_names, actuator_names : tuple of str
    x_d, xdot_d, xddot_d : ndarray (N + 1, n_dof)
        The reference.
    x, xdot : ndarray (N + 1, n_dof)
        The true pose and rate (NaN after a stop).
    x_measured : ndarray (N + 1, n_dof)
        What the controller saw.
    u : ndarray (N + 1, n_dof)
        The generalised force (N or N m), held over each sample; NaN at the last one.
    tau : ndarray (N + 1, n_act)
        Actuator forces, N.
    q : ndarray (N + 1, n_act)
        Actuator coordinates, m.
    clipped : ndarray of bool (N + 1,)
        The actuator stage clipped tau at this sample.
    condition : ndarray (N + 1,)
        cond(J) at the measured pose.
    fk_iterations : ndarray of int (N + 1,)
    status : {"ok", "diverged", "fk_failed", "singular", "limit"}
    message : str
    stop_time : float
        Time of the last valid sample, s (the end of the run when status is "ok").
    wall_time_s : float
        Time the compiled loop took to simulate, s (compiling excluded).
    compile_s : float
        Time numba spent compiling the loop's kernels, or loading them from its cache, s.
    """

    t: np.ndarray
    pose_names: tuple[str, ...]
    actuator_names: tuple[str, ...]
    x_d: np.ndarray
    xdot_d: np.ndarray
    xddot_d: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    x_measured: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    clipped: np.ndarray
    condition: np.ndarray
    fk_iterations: np.ndarray
    status: str
    message: str
    stop_time: float
    wall_time_s: float
    compile_s: float = 0.0
    extras: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time (NaN when the wall time is 0)."""
        simulated = self.stop_time if self.status != "ok" else self.duration
        return simulated / self.wall_time_s if self.wall_time_s > 0 else float("nan")

    @property
    def valid(self) -> np.ndarray:
        """Mask of the samples before the stop (all of them for a run that finished)."""
        return self.t <= self.stop_time + 1e-12

    def to_frame(self, every: int = 1) -> pd.DataFrame:
        """The signals as a table, one row every ``every`` samples (the timeseries schema)."""
        rows = slice(None, None, max(int(every), 1))
        data = {"t": self.t[rows]}
        for i, name in enumerate(self.pose_names):
            data[f"ref_{name}"] = self.x_d[rows, i]
            data[f"x_{name}"] = self.x[rows, i]
            data[f"xdot_{name}"] = self.xdot[rows, i]
            data[f"u_{name}"] = self.u[rows, i]
        for j in range(len(self.actuator_names)):
            data[f"tau_{j + 1}"] = self.tau[rows, j]
            data[f"q_{j + 1}"] = self.q[rows, j]
        data["clipped"] = self.clipped[rows]
        for key, value in self.extras.items():
            if isinstance(value, np.ndarray) and value.shape[:1] == self.t.shape:
                data[key] = value[rows]
        return pd.DataFrame(data)


def home_offset(robot) -> np.ndarray:
    """What turns a task reference into absolute poses, shape (n_dof,).

    Task references hold positions relative to the robot's home position and angles
    absolute; the loop needs absolute poses.
    """
    offset = np.array([robot.home_pose[i] if n in POSITION_NAMES else 0.0 for i, n in enumerate(robot.pose_names)])
    return offset


def disturbance_record(robot, disturbance) -> loop.DisturbanceRecord | loop.BaseMotionRecord:
    """The loop's disturbance record (``lt.integrate``) for ``robot``."""
    if disturbance is None or disturbance.kind == "none":
        return loop.DisturbanceRecord(0.0, 0.0, 0.0, loop.INJECT_POSE, np.zeros(robot.n_dof))
    wave = (float(disturbance.amplitude), float(disturbance.frequency), float(disturbance.phase))
    if disturbance.kind == "base_motion":
        return loop.BaseMotionRecord(*wave, np.array(disturbance.direction, dtype=float))
    if disturbance.injection == "actuator_force":
        injection, weights = loop.INJECT_ACTUATORS, disturbance.axis_weights(robot.actuator_names)
    else:
        injection, weights = loop.INJECT_POSE, disturbance.axis_weights(robot.pose_names)
    return loop.DisturbanceRecord(*wave, injection, np.ascontiguousarray(weights, dtype=float))


def loop_settings(robot, settings: SimSettings, same_model: bool = True) -> loop.LoopSettings:
    """The loop's settings record for ``robot``."""
    return loop.LoopSettings(int(settings.plant_substeps), settings.measurement == "fk", float(settings.fk_tolerance),
                             int(settings.fk_max_iterations), settings.error_bounds(robot.pose_names),
                             np.full(robot.n_dof, float(settings.rate_bound)), bool(same_model))


def run_loop(robot, controller, x_d, xd_d, xdd_d, dist, x0, xd0, settings: loop.LoopSettings, *, model=None,
             u_ff=None, sensor: SensorRecord | None = None, limits=kernels.NO_LIMITS):
    """Reset the controller and run the compiled loop.

    ``model`` is the robot whose record the loop uses as the controller's model (default:
    ``controller.robot``), ``u_ff`` the feedforward (N + 1, n_dof) (default zeros),
    ``sensor`` the sensor record (default: ideal) and ``limits`` the plant's limits
    record (default: none checked). Returns the loop's outputs, the wall
    time of the simulation (s) and the time numba spent compiling or loading the loop
    (s), which is set-up, not simulation.
    """
    model = controller.robot if model is None else model
    n_rows, n_act = x_d.shape[0], len(controller.force_limit)
    if u_ff is None:
        u_ff = np.zeros_like(x_d)
    if sensor is None:
        sensor = SensorModel().record(n_rows, n_act, controller.sample_time, None)
    unsupported = [op for op in ("system", "dynamics", "measure") if op not in kernels.registered(robot.model)]
    if unsupported:
        raise ValueError(f"robot {type(robot).__name__}: its model record {type(robot.model).__name__} has no "
                         f"compiled kernels for {unsupported} (lt.robots.kernels.register)")
    if type(model.model) is not type(robot.model):
        raise ValueError(f"the controller's model ({type(model.model).__name__}) must be a robot of the plant's kind "
                         f"({type(robot.model).__name__})")
    controller.reset()  # a new state: the loop below updates it in place
    args = (robot.model, model.model, controller.record, controller.state, x_d, xd_d, xdd_d,
            np.ascontiguousarray(u_ff, dtype=float), dist, np.ascontiguousarray(x0, dtype=float),
            np.ascontiguousarray(xd0, dtype=float), settings, sensor, limits)
    started = time.perf_counter()
    known = len(loop.closed_loop.overloads)
    with compile_timer() as compiled:
        ahead.prepare(args)
        out = loop.closed_loop(*args)
    if len(loop.closed_loop.overloads) > known:  # compiled, or loaded from the cache, just now
        ahead.mark_compiled(ahead.loop_types(args))
    return out, time.perf_counter() - started - compiled.seconds, compiled.seconds


def simulate(robot, controller, reference, disturbance=None, settings: SimSettings | None = None,
             x0=None, xdot0=None, *, sensor: SensorModel | None = None, rng: np.random.Generator | None = None,
             gravity: str = "model") -> SimResult:
    """Run the closed loop over the reference's duration at the controller's rate.

    Parameters
    ----------
    robot : lt.robots.ParallelRobot
        The plant.
    controller : lt.control.Controller
        Reset before the run. Its ``robot`` is the controller's model of the plant: the
        plant itself, or a mismatched robot of the same kind
        (``lt.robots.mismatch.perturbed_robot``); the measurement's forward kinematics and
        Jacobian, and a model-based law's M and h (times ``model_mismatch``), are the model's.
    reference : lt.tasks.references.Reference
        Its names must be the robot's pose names; positions relative to home.
    disturbance : lt.tasks.disturbance.Disturbance, optional
    settings : SimSettings, optional
    x0, xdot0 : array-like (n_dof,), optional
        The initial state; by default the robot's home pose at rest.
    sensor : lt.sim.sensing.SensorModel, optional
        The encoders and the rate estimate; default ideal.
    rng : numpy.random.Generator, optional
        Draws the reading noise; needed when the sensor has any.
    gravity : {"model", "feedforward", "none"}
        How every scheme treats gravity (``lt.control.gravity``).
    """
    settings = settings or SimSettings()
    sensor = sensor or SensorModel()
    model = controller.robot
    if tuple(reference.names) != tuple(robot.pose_names):
        raise ValueError(f"reference names {reference.names} differ from the robot's {robot.pose_names}")
    t_c = controller.sample_time
    n_samples = int(round(reference.t[-1] / t_c))
    t = np.arange(n_samples + 1) * t_c
    offset = home_offset(robot)
    x_d, xd_d, xdd_d = (np.ascontiguousarray(a) for a in reference.evaluate(t))
    x_d = np.ascontiguousarray(x_d + offset)
    x0 = robot.home_pose if x0 is None else np.asarray(x0, float)
    xd0 = np.zeros(robot.n_dof) if xdot0 is None else np.asarray(xdot0, float)
    dist = disturbance_record(robot, disturbance)
    law_model = gravity_treatment.law_model(model, gravity)
    u_ff = gravity_treatment.feedforward(model, x_d, gravity)
    record = sensor.record(n_samples + 1, robot.n_act, t_c, rng)
    limits = robot.limits if settings.limits == "stop" else kernels.NO_LIMITS
    (X, XD, _, XM, _, U, TAU, Q, CLIPPED, COND, FK_IT, status, stop, limit_check, limit_source), wall, compile_s = \
        run_loop(robot, controller, x_d, xd_d, xdd_d, dist, x0, xd0, loop_settings(robot, settings, law_model is robot),
                 model=law_model, u_ff=u_ff, sensor=record, limits=limits)
    status_name = loop.STATUS[status]
    stop_time = float(t[stop])
    extras = {}
    if status_name == "limit":
        hit = LimitHit(int(stop), stop_time, robot.physical_checks[limit_check],
                       "reference" if limit_source == 0 else "robot")
        message = hit.message
        extras = {"limit_check": hit.check, "limit_source": hit.source}
    else:
        message = {
            "ok": f"completed {t[-1]:g} s",
            "diverged": f"left the bounds or stopped being finite after t = {stop_time:.3f} s",
            "fk_failed": f"forward kinematics failed at t = {stop_time:.3f} s",
            "singular": f"cond(J) = {COND[stop]:.3g} exceeded {controller.max_condition:g} at t = {stop_time:.3f} s",
        }[status_name]
    return SimResult(
        t=t, pose_names=tuple(robot.pose_names), actuator_names=tuple(robot.actuator_names), x_d=x_d,
        xdot_d=xd_d, xddot_d=xdd_d, x=X, xdot=XD, x_measured=XM, u=U, tau=TAU, q=Q, clipped=CLIPPED,
        condition=COND, fk_iterations=FK_IT, status=status_name, message=message, stop_time=stop_time,
        wall_time_s=wall, compile_s=compile_s, extras=extras,
    )
