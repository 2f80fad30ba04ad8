"""The GA design stage: the GA on a known optimum, reproducibility, bounds, the real
objective, config errors, the Hydra entry point and its outputs."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import lt.robots
from lt.config import conf_dir, load_group_yaml
from lt.optimize import (
    DesignSpace,
    Objective,
    OptimizeSettings,
    evaluate_batch,
    plot_workspaces,
)
from lt.optimize.ga import Bounds, GAConfig, run_ga
from lt.stages.optimize import run_optimize

REPO = Path(__file__).resolve().parent.parent

# Small but real: a 9-point Euler grid costs about 5 ms per design.
FAST = ["optimize.population=8", "optimize.generations=3", "optimize.grid=9", "optimize.report_grid=11",
        "optimize.n_jobs=1", "optimize.progress=never"]


def _compose(overrides):
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return compose(config_name="optimize_config", overrides=overrides)


def _settings(overrides=()):
    cfg = _compose(list(overrides))
    return OptimizeSettings.from_config(OmegaConf.to_container(cfg.optimize, resolve=True))


# -- the GA on its own ------------------------------------------------------------------
CENTER = np.array([0.3, -1.2, 2.0, 0.7, -2.1])


def _sphere(dim):
    return lambda X: -np.sum((X - CENTER[:dim]) ** 2, axis=1)


@pytest.mark.parametrize(
    "dim,crossover", [(3, "blx"), (4, "sbx"), (5, "blx")], ids=["3d-blx", "4d-sbx", "5d-blx"]
)
def test_ga_finds_the_optimum_of_a_shifted_sphere(dim, crossover):
    bounds = Bounds(tuple(f"x{i}" for i in range(dim)), (-3.0,) * dim, (3.0,) * dim)
    result = run_ga(_sphere(dim), bounds, GAConfig(population=40, generations=60, seed=1, crossover=crossover))
    # 0.05 is under 1 % of the bound span of 6
    np.testing.assert_allclose(result.best_x, CENTER[:dim], atol=0.05)
    assert result.best_fitness > -1e-2
    assert result.n_evaluations == GAConfig(population=40, generations=60).n_evaluations


def test_ga_with_elitism_never_loses_its_best():
    bounds = Bounds(("a", "b", "c"), (-3.0,) * 3, (3.0,) * 3)
    result = run_ga(_sphere(3), bounds, GAConfig(population=10, generations=20, seed=0, elitism=1))
    best = result.fitness.max(axis=1)
    assert np.all(np.diff(best) >= 0)


def _rastrigin(X):
    return -np.sum(X**2 - 3 * np.cos(2 * np.pi * X) + 3, axis=1)


@pytest.mark.parametrize("seed", [0, 7], ids=["seed0", "seed7"])
def test_ga_is_reproducible_for_a_seed(seed):
    bounds = Bounds(("a", "b", "c"), (-2.0,) * 3, (2.0,) * 3)
    cfg = GAConfig(population=12, generations=10, seed=seed)
    first, second = run_ga(_rastrigin, bounds, cfg), run_ga(_rastrigin, bounds, cfg)
    np.testing.assert_array_equal(first.populations, second.populations)
    np.testing.assert_array_equal(first.best_x, second.best_x)
    other = run_ga(_rastrigin, bounds, GAConfig(population=12, generations=10, seed=seed + 1))
    assert not np.array_equal(first.best_x, other.best_x)


@pytest.mark.parametrize("crossover", ["blx", "sbx"], ids=["blx", "sbx"])
def test_every_individual_of_every_generation_is_inside_the_bounds(crossover):
    bounds = Bounds(("a", "b", "c", "d"), (0.0, -1.0, 10.0, -5.0), (0.1, 1.0, 20.0, -4.0))
    # Optimum far outside the box on every axis: the operators push against the walls.
    far = np.array([5.0, -9.0, 99.0, 7.0])
    cfg = GAConfig(population=16, generations=25, seed=3, crossover=crossover, blx_alpha=1.5, mutation_sigma=0.5)
    result = run_ga(lambda X: -np.sum((X - far) ** 2, axis=1), bounds, cfg)
    flat = result.populations.reshape(-1, 4)
    assert bounds.contains(flat).all()
    # and the walls are reached, so the test would see an escape
    np.testing.assert_allclose(result.best_x, [0.1, -1.0, 20.0, -4.0], atol=0.02)


@pytest.mark.parametrize(
    "kwargs,field",
    [({"population": 1}, "population"), ({"elitism": 8}, "elitism"), ({"mutation_rate": 1.5}, "mutation_rate"),
     ({"crossover": "uniform"}, "crossover")],
    ids=["population", "elitism", "mutation-rate", "crossover"],
)
def test_ga_config_rejects_bad_values_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GAConfig(population=kwargs.pop("population", 8), **kwargs)


# -- the design objective --------------------------------------------------------------
@pytest.fixture(scope="module")
def wrist_objective():
    settings = _settings(FAST)
    space = settings.space
    reference = space.build(space.preset_values()).workspace(n=settings.grid).volume
    return Objective(space, settings.grid, reference, settings.penalty)


def test_the_conventional_design_scores_one(wrist_objective):
    ev = wrist_objective(wrist_objective.space.desired)
    assert ev.status == "ok"
    assert ev.volume_ratio == pytest.approx(1.0)
    assert ev.distance == 0.0
    assert ev.fitness == pytest.approx(1.0)


@pytest.mark.parametrize(
    "design,base_change,status",
    [((0.20, 0.10, 0.25), {"d_min": 0.5}, "invalid_params"),
     ((0.15, 0.15, 0.18), {}, "home_outside_workspace"),
     ((0.30, 0.05, 0.18), {}, "empty_workspace")],
    ids=["params-rejected", "home-legs-too-short", "no-workspace"],
)
def test_a_degenerate_design_gets_the_penalty_not_an_exception(wrist_objective, design, base_change, status):
    space = wrist_objective.space
    # d_min above d_max makes the parameter dataclass refuse every design
    space = DesignSpace("3sps", {**space.base_config, **base_change}, space.specs)
    objective = Objective(space, wrist_objective.grid, wrist_objective.reference_volume, wrist_objective.penalty)
    ev = objective(np.array(design))
    assert ev.status == status, ev.message
    assert ev.fitness == objective.penalty
    assert ev.volume == 0.0
    assert ev.fitness < -space.weights.sum()


def test_a_singular_home_pose_gets_the_penalty(wrist_objective):
    # The paper's radial-leg layout is singular at phi = psi = 0 for every omega.
    base = {**wrist_objective.space.base_config, "home_pose": [0.0, 0.0, 0.0]}
    space = DesignSpace("3sps", base, wrist_objective.space.specs)
    objective = Objective(space, wrist_objective.grid, wrist_objective.reference_volume)
    ev = objective(space.desired)
    assert ev.status == "home_singular"
    assert ev.fitness == objective.penalty


def test_the_ga_on_the_real_objective_beats_the_default_within_the_closeness_penalty(wrist_objective):
    space = wrist_objective.space
    evals = {}

    def fitness(X):
        out = evaluate_batch(wrist_objective, X)
        evals.update({x.tobytes(): ev for x, ev in zip(X, out)})
        return np.array([ev.fitness for ev in out])

    result = run_ga(fitness, space.bounds, GAConfig(population=8, generations=4, seed=0),
                    initial=space.desired[None])
    default = wrist_objective(space.desired)
    best = evals[result.best_x.tobytes()]
    assert best.status == "ok"
    assert best.fitness >= default.fitness
    assert best.volume >= default.volume
    # the closeness term is accounted: fitness is the volume ratio minus the distance
    assert best.fitness == pytest.approx(best.volume_ratio - space.distance(result.best_x))
    assert best.volume_ratio >= 1.0 + best.distance - 1e-12


def test_parallel_evaluation_matches_serial(wrist_objective):
    X = np.random.default_rng(0).uniform(wrist_objective.space.bounds.lower, wrist_objective.space.bounds.upper,
                                         size=(6, 3))
    assert evaluate_batch(wrist_objective, X, n_jobs=2) == evaluate_batch(wrist_objective, X, n_jobs=1)


# -- config errors ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "override,key",
    [
        ("optimize.parameters.r_b.lower=0.4", "optimize.parameters.r_b.lower"),
        ("optimize.population=1", "optimize.population"),
        ("optimize.parameters.h.weight=-1", "optimize.parameters.h.weight"),
        ("+optimize.parameters.r_q={lower:0.1,upper:0.2,desired:0.15}", "optimize.parameters.r_q"),
        ("optimize.grid=1", "optimize.grid"),
        ("optimize.robot=hexapod", "optimize.robot"),
        ("optimize.penalty=-1", "optimize.penalty"),
    ],
    ids=["lower-above-upper", "population", "negative-weight", "unknown-parameter", "grid", "robot", "penalty"],
)
def test_a_bad_config_raises_naming_the_key(override, key, tmp_path):
    cfg = _compose([f"results_dir={tmp_path}", override])
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        run_optimize(cfg)
    assert not (tmp_path / "optimize").exists()  # rejected before any work


# -- the stage ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def wrist_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("optimize")
    summary = run_optimize(_compose([f"results_dir={out}", *FAST]))
    return out / "optimize" / "3sps", summary


def test_run_optimize_writes_the_history_table(wrist_run):
    folder, summary = wrist_run
    history = pd.read_parquet(folder / "ga_history.parquet")
    expected = {"generation", "best_fitness", "mean_fitness", "worst_fitness", "best_volume", "r_b", "r_p", "h"}
    assert expected <= set(history.columns)
    assert list(history.generation) == [0, 1, 2, 3]
    assert (history.best_fitness >= history.mean_fitness - 1e-12).all()
    assert (history.mean_fitness >= history.worst_fitness - 1e-12).all()
    assert summary["optimized_volume"] >= summary["conventional_volume"]
    assert not list(folder.glob("*.tmp"))


def test_the_written_preset_builds_the_optimised_robot(wrist_run):
    folder, summary = wrist_run
    node = OmegaConf.load(folder / "3sps_optimized.yaml")
    assert list(node.defaults) == ["3sps", "_self_"]
    assert node.name == "3sps_optimized"
    own = OmegaConf.to_container(node)
    own.pop("defaults")
    merged = OmegaConf.to_container(OmegaConf.merge(load_group_yaml("robot", "3sps"), own))
    robot = lt.robots.from_config(merged)
    for name, value in summary["optimized"].items():
        assert getattr(robot.params, name) == pytest.approx(value)
    assert robot.workspace(n=11).volume > 0
    # write_preset is false by default: nothing goes to conf/
    assert not any(str(conf_dir()) in path for path in summary["outputs"])


def test_the_workspace_points_and_figure_are_written(wrist_run):
    folder, _ = wrist_run
    points = pd.read_parquet(folder / "workspaces.parquet")
    assert set(points.design) == {"conventional", "optimized"}
    assert {"omega", "phi", "psi"} <= set(points.columns)
    assert (folder / "workspaces.png").stat().st_size > 0
    conv = points[points.design == "conventional"][["omega", "phi", "psi"]].to_numpy()
    opt = points[points.design == "optimized"][["omega", "phi", "psi"]].to_numpy()
    fig = plot_workspaces(conv, opt)
    assert len(fig.axes) == 2
    assert [ax.name for ax in fig.axes] == ["3d", "3d"]


def test_the_same_seed_gives_the_same_design_through_the_stage(wrist_run, tmp_path):
    _, summary = wrist_run
    again = run_optimize(_compose([f"results_dir={tmp_path}", *FAST[:-2], "optimize.n_jobs=2",
                                   "optimize.progress=never"]))
    assert again["optimized"] == summary["optimized"]


def test_the_6pus_runs_through_the_same_stage(tmp_path):
    summary = run_optimize(_compose([
        "optimize=6pus", f"results_dir={tmp_path}", "optimize.population=6", "optimize.generations=2",
        "optimize.grid=7", "optimize.report_grid=9", "optimize.n_jobs=1", "optimize.progress=never",
    ]))
    assert summary["volume_unit"] == "m^3"
    assert summary["optimized_volume"] > 0
    node = OmegaConf.load(tmp_path / "optimize" / "6pus" / "6pus_optimized.yaml")
    assert list(node.defaults) == ["6pus", "_self_"]
    assert set(summary["optimized"]) == {"base_radius", "platform_radius", "rod_length"}


def test_the_pipeline_script_runs(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run(
        [sys.executable, str(REPO / "pipelines" / "optimize.py"), f"results_dir={tmp_path}", *FAST],
        check=False, capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "optimized_volume" in proc.stdout
    assert (tmp_path / "optimize" / "3sps" / "ga_history.parquet").is_file()


def test_write_preset_copies_the_preset_into_the_robot_group(tmp_path, monkeypatch):
    import lt.stages.optimize as stage

    fake_conf = tmp_path / "conf"
    (fake_conf / "robot").mkdir(parents=True)
    # Only the copy's target is redirected; the configs themselves still come from conf/.
    monkeypatch.setattr(stage, "conf_dir", lambda: fake_conf)
    cfg = _compose([f"results_dir={tmp_path / 'results'}", *FAST, "optimize.generations=1",
                    "optimize.write_preset=true"])
    stage.run_optimize(cfg)
    copy = fake_conf / "robot" / "3sps_optimized.yaml"
    original = tmp_path / "results" / "optimize" / "3sps" / "3sps_optimized.yaml"
    assert copy.read_text() == original.read_text()


def test_the_joint_layout_is_a_design_variable_of_the_wrist():
    settings = _settings(["+optimize.parameters.platform_offset_deg={lower:0,upper:60,desired:0,weight:0.5}"])
    space = settings.space
    assert space.names[-1] == "platform_offset_deg"
    assert space.preset_values()[-1] == pytest.approx(0.0)
    x = np.append(space.desired[:-1], 30.0)
    robot = space.build(x)
    np.testing.assert_allclose(robot.params.platform_angles_deg,
                               np.add(robot.params.base_angles_deg, 30.0) % 360.0)
    from lt.optimize import preset_mapping

    preset = preset_mapping(space, x)
    assert preset["platform_angles_deg"] == pytest.approx([120.0, 240.0, 0.0])
    assert "platform_offset_deg" not in preset


def test_shipped_optimised_preset_has_the_larger_workspace():
    """conf/robot/3sps_optimized.yaml (lt-optimize optimize.write_preset=true) runs with lt-run."""
    import lt.robots

    assert "3sps_optimized" in lt.robots.available()
    conventional = lt.robots.make("3sps").workspace(n=21).volume
    optimised = lt.robots.make("3sps_optimized").workspace(n=21).volume
    assert optimised > 1.5 * conventional
