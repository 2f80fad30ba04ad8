"""``lt-tune``: the fair gain search for every robot x scheme (``lt.control.search``).

A thin Hydra main around ``run_tune(cfg)`` (``conf/tune_config.yaml``). For every robot
preset of ``tune.robots`` and scheme of ``tune.schemes`` it runs differential evolution
on the tuning task, with the same budget, population and seed, and writes under
``<results_dir>/tune/``:

``history.parquet``
    One row per simulation: robot, kind, scheme, evaluation number, the search variables
    ``z_<gain>`` (log10 multipliers on the hand tuning; NaN for another scheme's), the
    objective (mm) and its parts, status and stop time.
``<scheme>_tuned.yaml``
    The best gains per robot kind as a ctrl preset (``defaults: [<scheme>, _self_]``),
    selected by ``lt-run ctrl=<scheme>_tuned``; copied to ``conf/ctrl/`` only when
    ``tune.write_presets`` is true (which needs every robot kind tuned).
``summary.json``, ``config.yaml``
    Hand and tuned objective per robot x scheme, the gains, evaluations and wall time;
    the resolved config.

    lt-tune
    lt-tune tune.budget=24 tune.population=8 tune.robots=[3sps]
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
import pandas as pd
from omegaconf import DictConfig, OmegaConf

import lt.control
import lt.robots
from lt.config import conf_dir, load_group_yaml, reject_unknown
from lt.schema import register_schemas
from lt.control.search import Score, SearchSpace, Weights, score_run, search_gains, spaces_from_config
from lt.io import write_bytes_atomic
from lt.robots.mismatch import mismatch_from_config, perturbed_robot
from lt.seeds import streams
from lt.sim.sensing import sensor_from_config
from lt.sim.simulate import SimSettings, simulate
from lt.tasks.disturbance import disturbance_from_config
from lt.tasks.references import make_reference

__all__ = ["TuneSettings", "TuningProblem", "preset_text", "run_tune", "main"]


def _plain(node) -> Any:
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


@dataclass(frozen=True)
class TuneSettings:
    """The ``tune`` section (``conf/tune_config.yaml`` documents each key)."""

    robots: tuple[str, ...]
    schemes: tuple[str, ...]
    budget: int
    population: int
    write_presets: bool
    weights: Weights
    spaces: dict[str, SearchSpace]
    n_jobs: int = 1

    @classmethod
    def from_config(cls, cfg) -> "TuneSettings":
        cfg = dict(_plain(cfg))
        known = {"robots", "schemes", "budget", "population", "write_presets", "weights", "space", "n_jobs"}
        reject_unknown(cfg, known, "tune")
        spaces = spaces_from_config(cfg.get("space") or {})
        schemes = tuple(str(s) for s in cfg.get("schemes") or ())
        robots = tuple(str(r) for r in cfg.get("robots") or ())
        if not schemes or not robots:
            raise ValueError("tune.robots and tune.schemes must each list at least one name")
        for scheme in schemes:
            if scheme not in lt.control.CONTROLLERS:
                raise ValueError(f"tune.schemes: unknown scheme {scheme!r}; known: {', '.join(lt.control.CONTROLLERS)}")
            if scheme not in spaces:
                raise ValueError(f"tune.space has no search box for scheme {scheme!r}")
        for robot in robots:
            if robot not in lt.robots.available():
                raise ValueError(f"tune.robots: unknown robot {robot!r}; known: {', '.join(lt.robots.available())}")
        for key in ("budget", "population", "n_jobs"):
            value = cfg.get(key, 1)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"tune.{key} must be a positive integer, got {value!r}")
        weights = Weights(**{k: float(v) for k, v in dict(cfg.get("weights") or {}).items()})
        return cls(robots, schemes, int(cfg["budget"]), int(cfg["population"]), bool(cfg.get("write_presets", False)),
                   weights, spaces, int(cfg.get("n_jobs", 1)))


class TuningProblem:
    """One robot on the tuning task: plant, the controller's (mismatched) model, the
    reference, disturbance and sensors, all fixed by the seed, so that ``evaluate`` is a
    deterministic function of the gains.

    Parameters
    ----------
    robot_name : str
        A robot preset (the plant).
    cfg : mapping
        The composed ``tune_config`` (task, disturbance, sensing, mismatch, sim, seed).
    """

    def __init__(self, robot_name: str, cfg):
        cfg = _plain(cfg)
        self.robot_name = robot_name
        self.seed = int(cfg.get("seed", 0))
        self.plant = lt.robots.make(robot_name)
        self.model = perturbed_robot(self.plant, mismatch_from_config(cfg.get("mismatch")),
                                     streams(self.seed)["mismatch"])
        self.sensor = sensor_from_config(cfg.get("sensing"))
        self.gravity = str(cfg.get("gravity", "model"))
        self.reference = make_reference(cfg["task"], self.plant.pose_names)
        self.disturbance = disturbance_from_config(cfg["disturbance"])
        self.settings = SimSettings(**dict(cfg["sim"]))

    def ctrl_config(self, scheme: str) -> dict:
        return load_group_yaml("ctrl", scheme)

    def hand_gains(self, scheme: str) -> dict:
        """The scheme's hand-tuned gains for this robot (``conf/ctrl/<scheme>.yaml``)."""
        return dict(lt.control.from_config(self.ctrl_config(scheme), self.model).gains)

    def simulate(self, scheme: str, gains: dict):
        controller = lt.control.from_config(self.ctrl_config(scheme), self.model, **gains)
        return simulate(self.plant, controller, self.reference, self.disturbance, self.settings, sensor=self.sensor,
                        rng=streams(self.seed)["sensing"], gravity=self.gravity)

    def evaluate(self, scheme: str, gains: dict, weights: Weights) -> Score:
        """The objective of ``lt.control.search`` for these gains (the others: hand tuning)."""
        return score_run(self.simulate(scheme, gains), weights)


def _rounded(value):
    if isinstance(value, (list, tuple)):
        return [float(f"{v:.6g}") for v in value]
    if isinstance(value, float):
        return float(f"{value:.6g}")
    return value


def preset_text(scheme: str, gains_by_kind: dict[str, dict], header: str) -> str:
    """A ``conf/ctrl/<scheme>_tuned.yaml`` preset: the scheme's YAML with these gains."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines += ["defaults:", f"  - {scheme}", "  - _self_", f"name: {scheme}_tuned", "gains:"]
    for kind, gains in gains_by_kind.items():
        lines.append(f"  {kind}: {json.dumps({k: _rounded(v) for k, v in gains.items()})}")
    return "\n".join(lines) + "\n"


def _tune_pair(cfg: dict, settings: TuneSettings, robot_name: str, scheme: str, kind: str, seed: int):
    """One robot x scheme search: its history, preset gains and summary row."""
    from lt.stages.run import limit_threads

    limit_threads()
    t0 = time.perf_counter()
    problem = TuningProblem(robot_name, cfg)
    space = settings.spaces[scheme]
    outcome = search_gains(lambda g: problem.evaluate(scheme, g, settings.weights), problem.hand_gains(scheme), space,
                           budget=settings.budget, population=settings.population, rng=streams(seed)["search"])
    history = outcome.history.assign(robot=robot_name, kind=kind, scheme=scheme)
    table = problem.ctrl_config(scheme)["gains"][kind]
    row = {
        "robot": robot_name, "kind": kind, "scheme": scheme,
        "hand_objective_mm": outcome.hand.objective, "tuned_objective_mm": outcome.best.objective,
        "tuned_error_mm": outcome.best.error_mm, "tuned_clipped_fraction": outcome.best.clipped_fraction,
        "tuned_force_noise_n": outcome.best.force_noise_n, "tuned_status": outcome.best.status,
        "log10_multipliers": dict(zip(space.names, map(float, outcome.best_z))),
        # Exact, so that they reproduce the objective; the presets round to 6 digits.
        "gains": outcome.best_gains,
        "evaluations": len(outcome.history), "wall_time_s": time.perf_counter() - t0,
    }
    print(f"{robot_name:>14} {scheme:>5}  hand {outcome.hand.objective:10.4g} mm  "
          f"tuned {outcome.best.objective:10.4g} mm  ({len(outcome.history)} simulations, "
          f"{time.perf_counter() - t0:.1f} s)", flush=True)
    return history, {**table, **outcome.best_gains}, row


def run_tune(cfg) -> dict:
    """Tune every robot x scheme of a composed ``tune_config`` and write the outputs.

    Returns the summary also written to ``summary.json``. A bad ``tune`` section raises
    ValueError naming the key before any simulation.
    """
    started = time.perf_counter()
    settings = TuneSettings.from_config(cfg["tune"])
    kinds = {name: lt.robots.make(name).kind for name in settings.robots}
    if len(set(kinds.values())) != len(kinds):
        raise ValueError(f"tune.robots: one preset per robot kind (the presets hold gains per kind), got {kinds}")
    if settings.write_presets and set(kinds.values()) != set(lt.robots.KINDS):
        raise ValueError(f"tune.write_presets needs every robot kind {sorted(lt.robots.KINDS)} in tune.robots, "
                         f"got {sorted(kinds.values())}")
    out_dir = Path(str(cfg["results_dir"])) / "tune"
    seed = int(cfg.get("seed", 0))
    plain = _plain(cfg)
    pairs = [(robot_name, scheme) for robot_name in settings.robots for scheme in settings.schemes]
    # Every search is seeded alike and independent of the others: the pairs' order and the
    # number of workers change nothing but the wall time.
    if settings.n_jobs > 1 and len(pairs) > 1:
        from joblib import Parallel, delayed

        outcomes = Parallel(n_jobs=min(settings.n_jobs, len(pairs)))(
            delayed(_tune_pair)(plain, settings, r, s, kinds[r], seed) for r, s in pairs)
    else:
        outcomes = [_tune_pair(plain, settings, r, s, kinds[r], seed) for r, s in pairs]
    histories, summary_rows = [], []
    presets: dict[str, dict[str, dict]] = {scheme: {} for scheme in settings.schemes}
    for (robot_name, scheme), (history, preset, row) in zip(pairs, outcomes):
        histories.append(history)
        presets[scheme][kinds[robot_name]] = preset
        summary_rows.append(row)

    frame = pd.concat(histories, ignore_index=True)
    lead = ["robot", "kind", "scheme", "evaluation"]
    frame = frame[lead + [c for c in frame.columns if c not in lead]]
    buf = frame.to_parquet(index=False)
    write_bytes_atomic(out_dir / "history.parquet", buf)
    header_common = (f"written by lt-tune: differential evolution, seed {seed}, {settings.budget} simulations "
                     f"per robot, population {settings.population}, on task {cfg['task']['name']!r} with "
                     f"disturbance {cfg['disturbance']['name']!r}, sensing {cfg['sensing']['name']!r}, "
                     f"mismatch {cfg['mismatch']['name']!r}.")
    written = [out_dir / "history.parquet"]
    for scheme, by_kind in presets.items():
        scores = "; ".join(f"{r['robot']}: hand {r['hand_objective_mm']:.4g} mm -> tuned "
                           f"{r['tuned_objective_mm']:.4g} mm" for r in summary_rows if r["scheme"] == scheme)
        text = preset_text(scheme, by_kind, f"{scheme}_tuned: {header_common}\nObjective (lt/control/search.py) "
                                            f"on the tuning task: {scores}.")
        path = out_dir / f"{scheme}_tuned.yaml"
        write_bytes_atomic(path, text.encode())
        written.append(path)
        if settings.write_presets:
            copy = conf_dir() / "ctrl" / path.name
            write_bytes_atomic(copy, text.encode())
            written.append(copy)
    config_text = OmegaConf.to_yaml(cfg, resolve=True) if isinstance(cfg, DictConfig) else json.dumps(cfg, indent=2)
    write_bytes_atomic(out_dir / "config.yaml", config_text.encode())
    summary = {"seed": seed, "budget": settings.budget, "population": settings.population, "runs": summary_rows,
               "wall_time_s": time.perf_counter() - started, "outputs": [str(p) for p in written]}
    write_bytes_atomic(out_dir / "summary.json", json.dumps(summary, indent=2, default=float).encode())
    return summary


@hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="tune_config")
def _hydra_main(cfg: DictConfig) -> None:
    run_tune(cfg)


def main() -> None:
    """Console entry point of ``lt-tune``."""
    register_schemas()
    _hydra_main()


if __name__ == "__main__":
    main()
