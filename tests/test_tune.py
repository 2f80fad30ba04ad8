"""The fair tuning stage: it beats the hand tuning on its own objective for every robot x
scheme, with a small budget, and the same seed gives the same gains."""

import json

import numpy as np
import pandas as pd
import pytest

import lt.control
import lt.robots
from lt.config import compose
from lt.control.search import SearchSpace, Weights, scaled_gains, score_run, search_gains, spaces_from_config
from lt.seeds import streams
from lt.stages.tune import TuneSettings, TuningProblem, run_tune

ROBOTS = ("3sps", "6pus")
SCHEMES = ("pid", "smc", "fpd", "fsmc", "ctc")
# The CI budget: two generations of a population of 5 on a 3 s tuning task.
SMALL = ["tune.budget=10", "tune.population=5", "task.duration=3.0"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune")
    cfg = compose([*SMALL, f"results_dir={out}"], config_name="tune_config")
    return cfg, out, run_tune(cfg)


@pytest.fixture(scope="module")
def problems(small_run):
    cfg = small_run[0]
    return {robot: TuningProblem(robot, cfg) for robot in ROBOTS}


@pytest.mark.slow
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("robot", ROBOTS)
def test_tuning_beats_the_hand_tuning_on_its_objective(small_run, problems, robot, scheme):
    cfg, _, summary = small_run
    weights = TuneSettings.from_config(cfg.tune).weights
    row = next(r for r in summary["runs"] if r["robot"] == robot and r["scheme"] == scheme)
    problem = problems[robot]
    # Both scores recomputed here, independently of the search's own bookkeeping.
    hand = problem.evaluate(scheme, problem.hand_gains(scheme), weights)
    tuned = problem.evaluate(scheme, row["gains"], weights)
    assert tuned.objective < hand.objective
    assert tuned.objective == pytest.approx(row["tuned_objective_mm"], rel=1e-3)
    assert row["evaluations"] == 10


@pytest.mark.slow
def test_outputs_are_presets_and_a_history(small_run):
    cfg, out, summary = small_run
    history = pd.read_parquet(out / "tune" / "history.parquet")
    assert len(history) == len(ROBOTS) * len(SCHEMES) * 10
    assert set(history.scheme) == set(SCHEMES) and set(history.robot) == set(ROBOTS)
    for scheme in SCHEMES:
        text = (out / "tune" / f"{scheme}_tuned.yaml").read_text()
        assert f"name: {scheme}_tuned" in text and f"  - {scheme}" in text
    assert json.loads((out / "tune" / "summary.json").read_text())["budget"] == 10


@pytest.mark.slow
def test_same_seed_gives_the_same_gains(small_run, tmp_path):
    # The module's run searched its pairs on two workers; this one, alone, in this process.
    cfg, _, summary = small_run
    assert cfg.tune.n_jobs == 2
    again = run_tune(compose([*SMALL, f"results_dir={tmp_path}", "tune.robots=[3sps]", "tune.schemes=[fpd]",
                              "tune.n_jobs=1"], config_name="tune_config"))
    first = next(r for r in summary["runs"] if r["robot"] == "3sps" and r["scheme"] == "fpd")
    assert again["runs"][0]["gains"] == first["gains"]
    other = run_tune(compose([*SMALL, f"results_dir={tmp_path}", "tune.robots=[3sps]", "tune.schemes=[fpd]",
                              "seed=1"], config_name="tune_config"))
    assert other["runs"][0]["log10_multipliers"] != first["log10_multipliers"]


# -- the search on a function with a known minimum ------------------------------------------


def test_search_finds_a_known_minimum_within_its_budget():
    """On J(z) = |z - z*|^2 (no simulation) the search gets close to z* and never exceeds
    the budget; its first evaluation is the hand tuning z = 0."""
    from lt.control.search import Score

    space = SearchSpace("pid", ("kp", "kd"), (-1.0, -1.0), (3.0, 2.0))
    target = np.array([1.3, -0.4])
    hand = {"kp": [2.0, 4.0], "kd": 0.5}

    def evaluate(gains):
        z = np.log10([gains["kp"][0] / 2.0, gains["kd"] / 0.5])
        return Score(float(np.sum((z - target) ** 2)), 0.0, 0.0, 0.0, "ok", 1.0)

    out = search_gains(evaluate, hand, space, budget=400, population=10, rng=streams(0)["search"])
    assert len(out.history) == 400
    np.testing.assert_allclose(out.history.loc[0, ["z_kp", "z_kd"]].to_numpy(float), 0.0, atol=1e-12)
    np.testing.assert_allclose(out.best_z, target, atol=0.05)
    np.testing.assert_allclose(out.best_gains["kp"], np.array([2.0, 4.0]) * 10**out.best_z[0])


def test_scaled_gains_keep_the_axis_ratios():
    space = SearchSpace("pid", ("kp",), (-1.0,), (1.0,))
    np.testing.assert_allclose(scaled_gains({"kp": [1.0, 3.0]}, space, [0.5])["kp"], np.array([1.0, 3.0]) * 10**0.5)
    with pytest.raises(ValueError, match="no gain 'kq'"):
        scaled_gains({"kp": 1.0}, SearchSpace("pid", ("kq",), (-1.0,), (1.0,)), [0.0])


def test_a_failed_run_scores_worse_than_any_finished_one_and_better_the_longer_it_lasted():
    from types import SimpleNamespace

    def fake(status, stop):
        t = np.linspace(0, 4, 401)
        return SimpleNamespace(status=status, stop_time=stop, duration=4.0, t=t, valid=t <= stop,
                               clipped=np.zeros(401, bool))

    w = Weights()
    early, late = score_run(fake("diverged", 0.5), w), score_run(fake("diverged", 3.5), w)
    assert early.objective > late.objective > w.failure_mm


@pytest.mark.parametrize(
    "override, message",
    [
        pytest.param("tune.budget=0", "tune.budget", id="budget"),
        pytest.param("tune.n_jobs=0", "tune.n_jobs", id="n_jobs"),
        pytest.param("tune.schemes=[pdi]", "unknown scheme 'pdi'", id="scheme"),
        pytest.param("tune.robots=[3sps,3sps_offset60]", "one preset per robot kind", id="same-kind"),
        pytest.param("tune.space.pid.kp=[0.5,2.0]", "tune.space.pid.kp", id="box-excludes-hand"),
        pytest.param("tune.weights.saturation_mm=-1", "tune.weights.saturation_mm", id="weight"),
    ],
)
def test_bad_tune_config_names_the_key(tmp_path, override, message):
    with pytest.raises(ValueError, match=message):
        run_tune(compose([override, f"results_dir={tmp_path}"], config_name="tune_config"))


def test_every_scheme_has_a_box_over_its_own_gains():
    spaces = spaces_from_config(compose([], config_name="tune_config").tune.space)
    for scheme in SCHEMES:
        for robot in ROBOTS:
            gains = lt.control.make(scheme, lt.robots.make(robot)).gains
            assert set(spaces[scheme].names) <= set(gains), (scheme, robot)
