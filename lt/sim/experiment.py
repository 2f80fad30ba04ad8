"""One experiment from a composed config: build everything, check, simulate, measure.

``run_experiment(cfg)`` is what ``lt-run`` calls for every job of a sweep; tests call it
directly on a config from ``hydra.compose``. Config errors raise ``ValueError`` naming
the key before anything is simulated; what happens in the simulation (divergence, a
failed forward kinematics, a singular pose) is recorded in the result.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import time
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

import lt.control
import lt.robots
from lt import store
from lt.control.gravity import GRAVITY_MODES
from lt.config import check_scalar_fields
from lt.jit_cache import compile_timer
from lt.metrics import run_metrics
from lt.robots.mismatch import mismatch_from_config, perturbed_robot
from lt.schema import LTConfig
from lt.seeds import streams
from lt.sim import ahead
from lt.sim.sensing import SensorModel, sensor_from_config
from lt.sim.simulate import SimResult, SimSettings, home_offset, simulate
from lt.tasks import pointing
from lt.tasks.disturbance import disturbance_from_config
from lt.tasks.references import make_reference, task_from_config

__all__ = ["Experiment", "ExperimentOutcome", "build", "run_experiment", "run_built", "SkippedExperiment",
           "matches_rule", "IDENTITY_KEYS"]

log = logging.getLogger(__name__)

#: The top-level keys of a composed config: the schema's, and Hydra's own section.
TOP_LEVEL_KEYS = frozenset({f.name for f in dataclasses.fields(LTConfig)} | {"hydra"})
#: The config sections that shape what a run simulates: a run's identity (``run_id``).
#: The seed fixes the sensor noise and the drawn model mismatch.
IDENTITY_KEYS = ("robot", "ctrl", "task", "disturbance", "sim", "metrics", "arm", "sensing", "mismatch", "gravity",
                 "seed")


class SkippedExperiment(Exception):
    """A combination that makes no sense (a 6-PUS position task on the wrist) or that a
    sweep's ``skip`` rules leave out."""


def _plain(node) -> Any:
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


@dataclass(frozen=True, eq=False)
class Experiment:
    """Everything one run needs, built and validated from a config."""

    config: dict
    robot_name: str
    robot: Any
    controller: Any
    task: Any
    reference: Any
    disturbance: Any
    settings: SimSettings
    transient: float
    beam_range: float
    beam_axis: np.ndarray
    run_id: str
    sensor: SensorModel = SensorModel()
    gravity: str = "model"
    seed: int = 0

    @property
    def model(self):
        """The controller's model of the robot (``robot`` itself without mismatch)."""
        return self.controller.robot


@dataclass(frozen=True, eq=False)
class ExperimentOutcome:
    """A finished run: the simulation, its metrics and the ``runs`` row."""

    experiment: Experiment
    result: SimResult
    metrics: dict
    row: dict = field(default_factory=dict)


def matches_rule(rule: dict, names: dict) -> bool:
    """Whether a sweep's skip rule ({key: value or list of values}) covers a run's names."""
    for key, allowed in rule.items():
        allowed = allowed if isinstance(allowed, (list, tuple)) else [allowed]
        if names.get(key) not in [str(a) for a in allowed]:
            return False
    return True


def build(cfg) -> Experiment:
    """Build and validate an experiment; raise SkippedExperiment for a senseless one."""
    config = _plain(cfg)
    unknown = sorted(set(config) - TOP_LEVEL_KEYS)
    if unknown:
        raise ValueError(f"unknown config key {unknown[0]!r} (known: {', '.join(sorted(TOP_LEVEL_KEYS))})")
    for key in ("robot", "ctrl", "task", "disturbance", "sim"):
        if not isinstance(config.get(key), dict):
            raise ValueError(f"config needs a '{key}' section, got {config.get(key)!r}")
    robot_cfg = dict(config["robot"])
    robot_name = str(robot_cfg.get("name", robot_cfg.get("kind")))
    names = {"robot": robot_name, "ctrl": str(config["ctrl"].get("scheme")),
             "task": str(config["task"].get("name")), "disturbance": str(config["disturbance"].get("name"))}
    for rule in config.get("skip") or []:
        if matches_rule(dict(rule), names):
            raise SkippedExperiment(f"skipped by the sweep's rule {rule}: {names}")
    robot = lt.robots.from_config(robot_cfg)
    task = task_from_config(config["task"])
    if getattr(task, "kind", "") == "position" and "x" not in robot.pose_names:
        raise SkippedExperiment(f"task {names['task']!r} moves x, y, z: {robot_name} has no position axes")
    for key in config["ctrl"].get("gains") or {}:
        if key not in ("default", *lt.robots.KINDS):
            raise ValueError(f"ctrl.gains.{key}: no robot kind {key!r} (known: {', '.join(lt.robots.KINDS)})")
    # The stored config (and the run's hash) holds the controller settings this robot ran with.
    config["ctrl"] = lt.control.resolve_config(config["ctrl"], robot.kind)
    seed = config.get("seed", 0)
    rngs = streams(seed)
    sensor = sensor_from_config(config.get("sensing"))
    gravity = str(config.get("gravity", "model"))
    if gravity not in GRAVITY_MODES:
        raise ValueError(f"gravity must be one of {', '.join(GRAVITY_MODES)}, got {gravity!r}")
    # The controller is built on its model of the robot; the plant stays nominal.
    model = perturbed_robot(robot, mismatch_from_config(config.get("mismatch")), rngs["mismatch"])
    controller = lt.control.from_config(config["ctrl"], model)
    disturbance = disturbance_from_config(config["disturbance"])
    sim = dict(config["sim"])
    known = {f.name for f in dataclasses.fields(SimSettings)}
    unknown = sorted(set(sim) - known)
    if unknown:
        raise ValueError(f"sim.{unknown[0]} is not a sim setting (known: {', '.join(sorted(known))})")
    settings = SimSettings(**check_scalar_fields(SimSettings, sim, "sim"))
    metrics_cfg = dict(config.get("metrics") or {})
    transient = float(config["task"].get("transient", metrics_cfg.get("transient_s", 5.0)))
    beam_range = float(metrics_cfg.get("beam_range_m", 1.0))
    if not beam_range > 0:
        raise ValueError(f"metrics.beam_range_m must be > 0, got {beam_range}")
    arm_disturbance = disturbance if disturbance.kind != "none" else None
    reference = make_reference(config["task"], robot.pose_names, arm=config.get("arm"), arm_disturbance=arm_disturbance)
    beam_axis = np.asarray(config["task"].get("beam_axis", pointing.E_X), dtype=float)
    identity = {k: config[k] for k in IDENTITY_KEYS if k in config}
    return Experiment(config=config, robot_name=robot_name, robot=robot, controller=controller, task=task,
                      reference=reference, disturbance=disturbance, settings=settings, transient=transient,
                      beam_range=beam_range, beam_axis=beam_axis, run_id=store.run_id(identity), sensor=sensor,
                      gravity=gravity, seed=int(seed))


def miss_distance(exp: Experiment, result: SimResult) -> np.ndarray:
    """Beam miss distance (m) per sample at ``beam_range`` along the reference beam.

    The target is the point the reference pose's beam reaches at that range; the miss
    is the distance from the target to the actual beam (``lt.tasks.pointing``).
    """
    names = result.pose_names
    offset = home_offset(exp.robot)
    pos = [names.index(n) for n in ("x", "y", "z") if n in names]
    ang = [names.index(n) for n in ("omega", "phi", "psi")]

    def origin(pose):
        return np.zeros(3) + (pose[:, pos] if pos else 0.0)

    # Every draw of a robustness study has the experiment's reference: its targets are
    # computed once per experiment (and again for any other reference).
    cached = _BEAM_TARGETS.get(exp)
    if cached is not None and np.array_equal(cached[0], result.x_d):
        target = cached[1]
    else:
        ref = result.x_d - offset
        target = origin(ref) + exp.beam_range * pointing.beam_direction(ref[:, ang], exp.beam_axis)
        _BEAM_TARGETS[exp] = (result.x_d.copy(), target)
    actual = result.x - offset
    out = np.full(len(result.t), np.nan)
    ok = np.all(np.isfinite(actual), axis=1)
    out[ok] = pointing.miss_distance(actual[ok][:, ang], origin(actual[ok]), target[ok], exp.beam_axis)
    return out


#: The last reference (x_d) of each experiment and its beam targets (``miss_distance``).
_BEAM_TARGETS: "weakref.WeakKeyDictionary[Experiment, tuple]" = weakref.WeakKeyDictionary()


#: Feasibility records by robot and reference content (``feasibility_record``), the
#: most recent last.
_FEASIBILITY: "OrderedDict[tuple, dict]" = OrderedDict()
_FEASIBILITY_KEPT = 64


def _feasibility_key(exp: Experiment) -> tuple:
    """What the feasibility of ``exp`` depends on: the robot (its type and every
    parameter, ``repr``) and the reference's samples, names and start setting."""
    ref = exp.reference
    digest = hashlib.sha256()
    for samples in (ref.t, ref.x_d):
        array = np.ascontiguousarray(samples, dtype=float)
        digest.update(repr(array.shape).encode())
        digest.update(array.tobytes())
    return (repr(exp.robot), tuple(ref.names), bool(getattr(ref, "allow_singular_start", False)), digest.hexdigest())


def feasibility_record(exp: Experiment) -> dict:
    """The reference's feasibility (all workspace checks, over its whole duration).

    It depends on the robot and the reference only, so the jobs of a sweep that differ in
    the controller share one computation: the last ``_FEASIBILITY_KEPT`` records are kept,
    keyed by their content (``_feasibility_key``). On the paper grid that saves the
    6-PUS's batched SVD of cond(J) over every reference sample, about 0.1 s a job.
    """
    try:
        from lt.tasks.feasibility import check_feasibility
    except ImportError:  # the check is optional for the loop itself
        return {"feasible": None, "infeasible_time": np.nan, "infeasible_check": ""}
    key = _feasibility_key(exp)
    record = _FEASIBILITY.get(key)
    if record is None:
        f = check_feasibility(exp.robot, exp.reference)
        record = {"feasible": bool(f.feasible), "infeasible_time": float(f.first_time),
                  "infeasible_check": f.first_check}
        _FEASIBILITY[key] = record
        while len(_FEASIBILITY) > _FEASIBILITY_KEPT:
            _FEASIBILITY.popitem(last=False)
    _FEASIBILITY.move_to_end(key)
    return dict(record)


def run_experiment(cfg, *, feasibility: bool = True) -> ExperimentOutcome:
    """Build, check and simulate one composed config, and compute its metrics."""
    return run_built(build(cfg), feasibility=feasibility)


def run_built(exp: Experiment, *, feasibility: bool = True) -> ExperimentOutcome:
    """Check and simulate an experiment from ``build``, and compute its metrics."""
    started = time.perf_counter()
    with compile_timer() as compiled:
        # A cold loop's forked compile (lt.sim.ahead) also compiles the feasibility check.
        with ahead.alongside(lambda: feasibility_record(exp) if feasibility else None):
            result = simulate(exp.robot, exp.controller, exp.reference, exp.disturbance, exp.settings,
                              sensor=exp.sensor, rng=streams(exp.seed)["sensing"], gravity=exp.gravity)
        record = feasibility_record(exp) if feasibility else {}
        metrics = run_metrics(result, exp.transient, miss_distance(exp, result))
    config = exp.config
    row = {
        "robot": exp.robot_name,
        "robot_kind": exp.robot.kind,
        # The preset's name: the scheme for the hand tuning, <scheme>_tuned for lt-tune's gains.
        "ctrl": str(config["ctrl"].get("name", exp.controller.scheme)),
        "ctrl_scheme": exp.controller.scheme,
        "task": exp.task.name,
        "disturbance": config["disturbance"].get("name", exp.disturbance.kind),
        "status": result.status,
        "message": result.message,
        "limit_check": result.extras.get("limit_check", ""),
        "limit_source": result.extras.get("limit_source", ""),
        **metrics,
        "clipped_any": bool(result.clipped[result.valid].any()),
        **record,
        "duration_s": result.duration,
        "rate_hz": exp.controller.rate_hz,
        "compile_s": compiled.seconds,
        "total_time_s": time.perf_counter() - started,
        "git_commit": store.git_commit(),
        "source_hash": store.source_hash(),
        "package_versions": store.package_versions(),
        "seed": exp.seed,
        "sensing": exp.sensor.name,
        "mismatch": str((config.get("mismatch") or {}).get("name", "none")),
        "gravity": exp.gravity,
        "config_json": json.dumps(config, sort_keys=True, default=str),
    }
    return ExperimentOutcome(exp, result, metrics, row)
