"""Realistic sensing and model mismatch in the loop, by default, and seeds that fix both.

That ``sensing=ideal mismatch=none`` reproduces the perfect-sensing, perfect-model loop is
``tests/test_reference_grid.py``: the metrics of the code before sensors and mismatch existed.
"""

import math

import pytest

from lt.config import compose
from lt.sim.experiment import build, run_experiment


def _run(*overrides):
    return run_experiment(compose([*overrides, "results_dir=unused"]), feasibility=False)


def test_computed_torque_no_longer_tracks_to_numerical_noise_by_default():
    """Perfect sensing and model: CTC regulates to about 1e-7 rad. With the default encoders
    and model mismatch its after-transient error lies above the sensor's floor, one
    encoder count mapped to the pose."""
    common = ["robot=3sps", "ctrl=ctc", "task=regulation_scaled", "task.duration=4.0", "metrics.transient_s=2.0"]
    ideal = _run(*common, "sensing=ideal", "mismatch=none")
    real = _run(*common)
    assert ideal.result.status == real.result.status == "ok"
    axes = ("omega", "phi", "psi")
    assert max(ideal.metrics[f"rmse_after_{a}"] for a in axes) < 1e-6
    exp = real.experiment
    floor = exp.sensor.position_resolution(exp.robot.jacobian(real.result.x_d[-1]))
    for i, a in enumerate(axes):
        assert real.metrics[f"rmse_after_{a}"] > floor[i], a


def _same(a, b):
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def test_the_seed_draws_the_noise_and_the_mismatch():
    common = ["robot=6pus", "ctrl=pid", "task=circle", "task.duration=0.5", "disturbance=floor_5hz"]
    a, b, c = _run(*common), _run(*common), _run(*common, "seed=1")
    timing = ("wall_time_s", "rtf")
    assert all(_same(v, b.metrics[k]) for k, v in a.metrics.items() if k not in timing)
    assert a.experiment.model.params != c.experiment.model.params
    assert a.metrics["rmse_x"] != c.metrics["rmse_x"]
    # Only the noise: the same drawn model, another sensor stream changes the result too.
    d = _run(*common, "mismatch=none")
    e = _run(*common, "mismatch=none", "seed=1")
    assert d.metrics["rmse_x"] != e.metrics["rmse_x"]


def test_the_controller_is_built_on_the_mismatched_model_and_the_plant_stays_nominal():
    exp = build(compose(["robot=6pus", "ctrl=ctc", "results_dir=unused"]))
    nominal = build(compose(["robot=6pus", "ctrl=ctc", "mismatch=none", "results_dir=unused"]))
    assert exp.robot.params == nominal.robot.params
    assert exp.model is not exp.robot and exp.model.params != exp.robot.params
    assert nominal.model is nominal.robot


@pytest.mark.parametrize("ctrl", ["fpd", "ctc"])
def test_gravity_feedforward_lifts_the_6pus_sag(ctrl):
    """Holding the 6-PUS at home with no gravity term (gravity: none) a PD-like law sags
    (F-PD by about 57 mm, CTC by g / kp = 62 mm); the shared feedforward holds the weight
    (ideal sensors, exact model)."""
    common = ["robot=6pus", f"ctrl={ctrl}", "task=regulation_scaled", "task.scaled_phi_scale=0.0",
              "task.scaled_psi_amplitude=0.0", "task.duration=3.0", "sensing=ideal", "mismatch=none"]
    sag = abs(_run(*common, "gravity=none").result.x[-1, 2] - _run(*common).result.x_d[-1, 2])
    held = _run(*common, "gravity=feedforward")
    assert held.result.status == "ok"
    assert abs(held.result.x[-1, 2] - held.result.x_d[-1, 2]) < 0.1 * sag
