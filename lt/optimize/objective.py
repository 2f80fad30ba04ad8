"""Robot design by workspace maximisation (paper section 3.1, Fig. 3).

The paper's genetic algorithm looks for the 3-SPS-1S parameters (r_b, r_p, h) with the
largest workspace that stay close to a set of desired parameters, because the
installation space is limited. The objective here is

    f(theta) = V(theta) / V_0 - sum_k w_k ((theta_k - theta*_k) / (u_k - l_k))^2,

where V is the robot's workspace volume with all five checks (``robot.workspace``: rad^3
for the wrist, m^3 of constant-orientation positions for the 6-PUS), V_0 the volume of
the conventional design (the preset) on the same grid, theta* the desired parameters,
[l_k, u_k] the bounds and w_k >= 0 the weights. Dividing V by V_0 makes the first term
dimensionless and 1 for the conventional design, so a weight reads directly: w_k = 1
trades the whole conventional workspace against a parameter moved across its full
bound span. Dividing each deviation by its bound span makes parameters in m and in
degrees comparable.

A degenerate design (one the robot's parameter dataclass rejects, one whose home pose
fails a workspace check, among them the singularity-distance check, or one without any
workspace) scores ``penalty``. Every non-degenerate design inside the bounds scores at
least -sum(w_k) (each normalised deviation is at most 1), and the penalty is required to
lie below that, so any working design beats any degenerate one.

Design variables are scalar fields of the robot's parameter dataclass, plus derived
variables listed in ``DERIVED`` (the wrist's joint layout ``platform_offset_deg``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from lt.config import load_group_yaml
from lt.optimize.ga import GAConfig
from lt.optimize.space import DesignSpace, ParameterSpec

__all__ = ["STATUSES", "Evaluation", "Objective", "OptimizeSettings", "evaluate_batch"]

#: Evaluation statuses; only "ok" designs are scored by the objective formula.
STATUSES = ("ok", "invalid_params", "home_singular", "home_outside_workspace", "empty_workspace")


@dataclass(frozen=True)
class Evaluation:
    """The objective at one design; failure is a status, not an exception.

    Attributes
    ----------
    fitness : float
        Objective value (larger is better); ``penalty`` unless status is "ok".
    volume : float
        Workspace volume in the robot's unit (rad^3 or m^3); 0 for degenerate designs.
    volume_ratio : float
        volume / V_0.
    distance : float
        Weighted normalised squared distance from the desired parameters.
    status : str
        One of ``STATUSES``.
    message : str
        Why a degenerate design is degenerate ("" when ok).
    """

    fitness: float
    volume: float
    volume_ratio: float
    distance: float
    status: str
    message: str = ""


@dataclass(frozen=True)
class Objective:
    """Normalised workspace volume minus the weighted distance from the desired design.

    Parameters
    ----------
    space : DesignSpace
    grid : int
        Workspace grid points per axis (the scan costs grid^3 poses).
    reference_volume : float
        V_0: the conventional design's volume on the same grid (> 0).
    penalty : float
        Fitness of a degenerate design, below -sum(weights).
    """

    space: DesignSpace
    grid: int
    reference_volume: float
    penalty: float = -10.0

    def __post_init__(self):
        if int(self.grid) < 2:
            raise ValueError(f"grid must be at least 2 points per axis, got {self.grid}")
        object.__setattr__(self, "grid", int(self.grid))
        if not (math.isfinite(self.reference_volume) and self.reference_volume > 0):
            raise ValueError(f"reference_volume must be positive, got {self.reference_volume}")
        if not self.penalty < -float(self.space.weights.sum()):
            raise ValueError(f"penalty must be below -sum(weights) = {-self.space.weights.sum()}, got {self.penalty}")

    def _degenerate(self, status: str, message: str, distance: float) -> Evaluation:
        return Evaluation(self.penalty, 0.0, 0.0, distance, status, message)

    def __call__(self, x) -> Evaluation:
        x = np.asarray(x, dtype=float)
        distance = self.space.distance(x)
        try:
            robot = self.space.build(x)
        except ValueError as exc:
            return self._degenerate("invalid_params", str(exc), distance)
        home = robot.home_pose[None]
        failed = [name for name, check in robot.workspace_checks().items() if not check(home)[0]]
        if "singularity_distance" in failed:
            return self._degenerate("home_singular", f"home pose {tuple(robot.home_pose)} is (near) singular", distance)
        if failed:
            return self._degenerate("home_outside_workspace", f"home pose fails {', '.join(failed)}", distance)
        try:
            volume = robot.workspace(n=self.grid).volume
        except ValueError as exc:
            # e.g. a 6-PUS whose reachable position box is empty
            return self._degenerate("empty_workspace", str(exc), distance)
        if volume <= 0:
            return self._degenerate("empty_workspace", "no grid pose passes every check", distance)
        ratio = volume / self.reference_volume
        return Evaluation(ratio - distance, volume, ratio, distance, "ok")


def evaluate_batch(objective: Objective, X: np.ndarray, n_jobs: int = 1) -> list[Evaluation]:
    """Evaluate designs X (n, d) in order, on ``n_jobs`` joblib (loky) workers.

    Each worker's BLAS runs one thread, so two workers on two cores do not oversubscribe.
    The objective is deterministic and results come back in input order, so the outcome
    does not depend on ``n_jobs`` or scheduling.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    if n_jobs == 1 or X.shape[0] < 2:
        return [objective(x) for x in X]
    from joblib import Parallel, delayed, parallel_config

    with parallel_config(backend="loky", inner_max_num_threads=1):
        return Parallel(n_jobs=n_jobs)(delayed(objective)(x) for x in X)


@dataclass(frozen=True)
class OptimizeSettings:
    """The validated ``optimize`` config group (see ``conf/optimize/3sps.yaml``).

    Build it with ``from_config``; every error names the offending key.

    Attributes
    ----------
    space : DesignSpace
        The preset, the design variables, their bounds, desired values and weights.
    ga : GAConfig
        Population, generations, seed and operator settings.
    grid, report_grid : int
        Workspace grid points per axis inside the GA and for the final comparison.
    penalty : float
        Fitness of a degenerate design.
    n_jobs : int
        joblib workers evaluating a population.
    write_preset : bool
        Also copy the optimised preset into ``conf/robot/``.
    progress : {"auto", "always", "never"}
        A progress line per generation on stderr; "auto" when stdout is a terminal.
    preset_decimals : int
        Decimals the preset's values are rounded to (6: 1e-6 m).
    """

    space: DesignSpace
    ga: GAConfig
    grid: int
    report_grid: int
    penalty: float
    n_jobs: int
    write_preset: bool
    progress: str
    preset_decimals: int

    @classmethod
    def from_config(cls, cfg: Mapping, prefix: str = "optimize") -> OptimizeSettings:
        """Validate a plain mapping (``OmegaConf.to_container(cfg.optimize)``)."""
        cfg = dict(cfg)
        required = ("robot", "parameters", "population", "generations", "seed")
        for key in required:
            if key not in cfg:
                raise ValueError(f"{prefix}.{key} is required")
        robot = str(cfg["robot"])
        try:
            base = load_group_yaml("robot", robot)
        except ValueError as exc:
            raise ValueError(f"{prefix}.robot: {exc}") from exc
        params = cfg["parameters"]
        if not isinstance(params, Mapping) or not params:
            raise ValueError(f"{prefix}.parameters must map parameter names to bounds, got {params!r}")
        specs = []
        for name, entry in params.items():
            key = f"{prefix}.parameters.{name}"
            if not isinstance(entry, Mapping):
                # A wrong YAML shape is a bad config value: one error type for every config fault.
                raise ValueError(f"{key} must be a mapping with lower, upper, desired, weight")  # noqa: TRY004
            extra = sorted(set(entry) - {"lower", "upper", "desired", "weight"})
            if extra:
                raise ValueError(f"{key}: unknown key(s) {extra}; allowed: lower, upper, desired, weight")
            for field_ in ("lower", "upper"):
                if entry.get(field_) is None:
                    raise ValueError(f"{key}.{field_} is required")
            desired = entry.get("desired")
            try:
                if desired is None:
                    # No desired value given: the conventional design's is the natural one.
                    probe = DesignSpace(robot, base, (ParameterSpec(name, entry["lower"], entry["upper"],
                                                                    entry["lower"], 0.0),))
                    desired = float(probe.preset_values()[0])
                specs.append(ParameterSpec(str(name), entry["lower"], entry["upper"], desired,
                                           entry.get("weight", 1.0)))
            except ValueError as exc:
                raise ValueError(f"{prefix}.parameters.{exc}") from exc
        try:
            space = DesignSpace(robot, base, tuple(specs))
        except ValueError as exc:
            raise ValueError(f"{prefix}.{exc}") from exc
        ga_fields = {f.name for f in dataclasses.fields(GAConfig)}
        try:
            ga = GAConfig(**{k: cfg[k] for k in ga_fields if k in cfg})
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{prefix}.{exc}") from exc
        grid = _int(cfg.get("grid", 21), f"{prefix}.grid", minimum=2)
        report_grid = _int(cfg.get("report_grid", 41), f"{prefix}.report_grid", minimum=2)
        n_jobs = _int(cfg.get("n_jobs", 2), f"{prefix}.n_jobs", minimum=1)
        decimals = _int(cfg.get("preset_decimals", 6), f"{prefix}.preset_decimals", minimum=0)
        penalty = float(cfg.get("penalty", -10.0))
        if not penalty < -float(space.weights.sum()):
            raise ValueError(f"{prefix}.penalty ({penalty}) must be below -sum(weights) = {-space.weights.sum()}")
        progress = str(cfg.get("progress", "auto"))
        if progress not in ("auto", "always", "never"):
            raise ValueError(f"{prefix}.progress must be auto, always or never, got {progress!r}")
        write_preset = cfg.get("write_preset", False)
        if not isinstance(write_preset, bool):
            raise ValueError(f"{prefix}.write_preset must be true or false, got {write_preset!r}")  # noqa: TRY004
        known = ga_fields | set(required) | {"grid", "report_grid", "n_jobs", "penalty", "progress",
                                             "write_preset", "preset_decimals"}
        unknown = sorted(set(cfg) - known)
        if unknown:
            raise ValueError(f"{prefix}: unknown key(s) {unknown}")
        return cls(space, ga, grid, report_grid, penalty, n_jobs, write_preset, progress, decimals)


def _int(value, key: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) and not (
        isinstance(value, float) and value.is_integer()
    ):
        raise ValueError(f"{key} must be an integer, got {value!r}")
    if int(value) < minimum:
        raise ValueError(f"{key} must be at least {minimum}, got {value}")
    return int(value)
