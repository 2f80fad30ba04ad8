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
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import lt.robots
from lt.config import load_group_yaml
from lt.io import write_bytes_atomic
from lt.optimize.ga import Bounds, GAConfig

__all__ = [
    "DERIVED",
    "DesignSpace",
    "Evaluation",
    "Objective",
    "OptimizeSettings",
    "ParameterSpec",
    "evaluate_batch",
    "plot_workspaces",
    "preset_mapping",
    "preset_yaml",
    "workspace_frame",
    "write_parquet_atomic",
]


def _platform_offset(cfg: Mapping, value: float) -> dict:
    base = np.asarray(cfg["base_angles_deg"], dtype=float)
    return {"platform_angles_deg": [float(v) for v in (base + value) % 360.0]}


def _platform_offset_of(cfg: Mapping) -> float:
    diff = np.asarray(cfg["platform_angles_deg"], float) - np.asarray(cfg["base_angles_deg"], float)
    return float(((diff + 180.0) % 360.0 - 180.0).mean())


#: Derived design variables per robot kind: name -> (apply(cfg, value) -> field changes,
#: value_of(cfg) -> the preset's value). ``platform_offset_deg`` turns the wrist's
#: platform joints against its base joints (deg); 0 is the paper's radial-leg layout
#: with its singular locus at phi = psi = 0 (PAPER_NOTES).
DERIVED: dict[str, dict[str, tuple[Callable, Callable]]] = {
    "3sps": {"platform_offset_deg": (_platform_offset, _platform_offset_of)},
    "6pus": {},
}

#: Evaluation statuses; only "ok" designs are scored by the objective formula.
STATUSES = ("ok", "invalid_params", "home_singular", "home_outside_workspace", "empty_workspace")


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
            if spec.name in DERIVED.get(kind, {}):
                continue
            if spec.name not in params_cls.field_names() or not isinstance(getattr(defaults, spec.name), float):
                scalars = [f for f in params_cls.field_names() if isinstance(getattr(defaults, f), float)]
                raise ValueError(
                    f"parameters.{spec.name}: not a scalar parameter of {kind}; known: "
                    f"{', '.join(scalars + sorted(DERIVED.get(kind, {})))}"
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
        derived = DERIVED.get(self.kind, {})
        return np.array([
            derived[n][1](self.base_config) if n in derived else float(self.base_config[n]) for n in self.names
        ])

    def changes(self, x) -> dict:
        """The robot-config fields that design x (d,) sets, as plain Python values."""
        derived = DERIVED.get(self.kind, {})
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


# -- outputs ----------------------------------------------------------------------------
def write_parquet_atomic(frame, path: Path) -> None:
    """``frame.to_parquet`` with the same atomic-replace guarantee."""
    import io

    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    write_bytes_atomic(path, buf.getvalue())


def preset_mapping(space: DesignSpace, x, decimals: int = 6) -> dict:
    """The optimised design as a robot preset: defaults on the conventional preset,
    ``name: <preset>_optimized`` and the changed fields rounded to ``decimals``."""
    changes = {}
    for key, value in space.changes(x).items():
        changes[key] = [round(v, decimals) for v in value] if isinstance(value, list) else round(value, decimals)
    return {"defaults": [space.preset, "_self_"], "name": f"{space.preset}_optimized", **changes}


def preset_yaml(mapping: Mapping, header: str = "") -> str:
    """YAML text of a preset mapping, with ``header`` lines as leading comments."""
    from omegaconf import OmegaConf

    comments = "".join(f"# {line}\n" for line in header.splitlines())
    return comments + OmegaConf.to_yaml(OmegaConf.create(dict(mapping)))


def workspace_frame(results: Mapping, pose_names) -> object:
    """The inside points of several workspace scans as one long table.

    Parameters
    ----------
    results : mapping of str to WorkspaceResult
        e.g. ``{"conventional": ws0, "optimized": ws1}``.
    pose_names : sequence of str
        Column names of the pose coordinates (rad or m).

    Returns
    -------
    pandas.DataFrame
        Columns ``design`` and the pose names, one row per inside point.
    """
    import pandas as pd

    frames = []
    for design, ws in results.items():
        frame = pd.DataFrame(ws.points, columns=list(pose_names))
        frame.insert(0, "design", design)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def _points(value) -> np.ndarray:
    pts = value.points if hasattr(value, "points") else np.asarray(value, dtype=float)
    if pts.ndim != 2 or pts.shape[1] < 3:
        raise ValueError(f"workspace points must have shape (k, >= 3), got {pts.shape}")
    return pts[:, :3]


def plot_workspaces(conventional, optimized, labels=("omega (rad)", "phi (rad)", "psi (rad)"),
                    titles=("conventional", "optimised")):
    """Fig. 3: the conventional and the optimised workspace side by side.

    Parameters
    ----------
    conventional, optimized : WorkspaceResult or array-like of shape (k, >= 3)
        Workspace scans, or their inside points; the first three coordinates are drawn
        (the Euler angles of the wrist; the positions x, y, z of the 6-PUS).
    labels : three str
        Axis labels with units.
    titles : two str

    Returns
    -------
    matplotlib.figure.Figure
        Built without pyplot (no global state, rendered by Agg on ``savefig``).
    """
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    sets = [_points(conventional), _points(optimized)]
    both = np.vstack(sets) if sum(len(s) for s in sets) else np.zeros((1, 3))
    lo, hi = both.min(axis=0), both.max(axis=0)
    fig = Figure(figsize=(11, 5), layout="constrained")
    for k, (pts, title) in enumerate(zip(sets, titles)):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=2, alpha=0.5, c=pts[:, 2], cmap="viridis")
        # Shared limits, so the two panels compare by eye.
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_zlabel(labels[2])
        ax.set_title(f"{title} ({len(pts)} points)")
    return fig
