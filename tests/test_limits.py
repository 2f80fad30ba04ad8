"""Physical limits are results: a run that reaches one stops with status `limit`."""

import numpy as np
import pytest

import lt.robots
from lt.config import compose
from lt.sim.experiment import run_experiment
from lt.sim.limits import first_limit


@pytest.fixture(scope="module")
def wrist():
    return lt.robots.make("3sps")


def test_printed_regulation_on_the_wrist_stops_at_t0_by_default():
    out = run_experiment(compose(["robot=3sps", "ctrl=pid", "task=regulation", "task.duration=1.0",
                                  "results_dir=unused"]), feasibility=False)
    assert out.result.status == "limit"
    assert out.result.stop_time == 0.0
    assert out.row["limit_source"] == "reference" and out.row["limit_check"] == "joint_cones"
    assert "not comparable" in out.result.message and "t = 0.000" in out.result.message
    assert np.all(np.isnan(out.result.x[1:]))


def test_limits_ignore_runs_the_printed_regulation_as_before():
    out = run_experiment(compose(["robot=3sps", "ctrl=pid", "task=regulation", "task.duration=0.3",
                                  "sim.limits=ignore", "results_dir=unused"]), feasibility=False)
    assert out.result.status != "limit"
    assert out.row["limit_check"] == ""


def test_a_feasible_task_is_not_stopped():
    out = run_experiment(compose(["robot=6pus", "ctrl=ctc", "task=regulation_scaled", "task.duration=0.5",
                                  "results_dir=unused"]), feasibility=False)
    assert out.result.status == "ok"


@pytest.mark.parametrize("name", ["3sps", "6pus"])
def test_the_robot_reaching_a_cone_stops_at_its_first_failing_sample(name):
    """Reference at home throughout; the 'true' pose tilts phi past the joint cones."""
    robot = lt.robots.make(name)
    n = 401
    t = np.arange(n) * 1e-3
    x_d = np.broadcast_to(robot.home_pose, (n, robot.n_dof)).copy()
    x = x_d.copy()
    phi = robot.pose_names.index("phi")
    x[:, phi] = np.linspace(0.0, 1.2, n)
    cones = robot.workspace_checks()["joint_cones"](x)
    assert cones[0] and not cones[-1]
    hit = first_limit(robot, t, x_d, x)
    fails = ~np.all([robot.workspace_checks()[c](x) for c in robot.physical_checks], axis=0)
    assert hit.source == "robot" and hit.index == int(np.argmax(fails))
    assert hit.time == pytest.approx(t[hit.index])
    assert hit.check in robot.physical_checks


@pytest.mark.parametrize("name, ctrl", [("3sps", "smc"), ("6pus", "fsmc")])
def test_the_loop_stops_where_the_stored_poses_first_fail(name, ctrl):
    """The loop checks each sample as it runs; a run with the limits ignored, checked
    afterwards, fails first at the same sample, and every sample up to it is the same."""
    overrides = [f"robot={name}", f"ctrl={ctrl}", "task=tracking_scaled", "disturbance=floor_5hz",
                 "task.duration=2.0", "results_dir=unused"]
    stopped = run_experiment(compose(overrides), feasibility=False).result
    free = run_experiment(compose(overrides + ["sim.limits=ignore"]), feasibility=False).result
    robot = lt.robots.make(name)
    hit = first_limit(robot, free.t, free.x_d, free.x)
    assert hit is not None and stopped.status == "limit"
    assert stopped.stop_time == free.t[hit.index]
    assert (stopped.extras["limit_check"], stopped.extras["limit_source"]) == (hit.check, hit.source)
    k = hit.index
    for field in ("x", "xdot", "x_measured", "u", "tau", "q", "condition"):
        np.testing.assert_array_equal(getattr(stopped, field)[: k + 1], getattr(free, field)[: k + 1], err_msg=field)
        assert np.all(np.isnan(getattr(stopped, field)[k + 1:])), field
    assert not stopped.clipped[k + 1:].any() and not stopped.fk_iterations[k + 1:].any()


def test_nan_rows_after_a_stop_are_not_checked(wrist):
    t = np.arange(3) * 1e-3
    x = np.array([wrist.home_pose, [np.nan] * 3, [np.nan] * 3])
    assert first_limit(wrist, t, x, x) is None


def test_bad_limits_value_names_the_key():
    with pytest.raises(ValueError, match="sim.limits"):
        run_experiment(compose(["sim.limits=warn", "results_dir=unused"]))
