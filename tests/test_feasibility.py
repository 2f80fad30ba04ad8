"""Tests of lt.tasks.feasibility: every reference sample against every workspace check."""

from __future__ import annotations

import dataclasses
import json
import math
from functools import cache

import numpy as np
import pytest

import lt.robots
from lt.config import load_group_yaml
from lt.tasks import references as ref
from lt.tasks.feasibility import SINGULARITY_CHECK, Feasibility, check_feasibility

ROBOTS = ["3sps", "3sps_offset60", "6pus"]


@cache
def _robot(name):
    return lt.robots.make(name)


@cache
def _task_reference(task, robot_name, duration=None):
    cfg = load_group_yaml("task", task)
    if duration is not None:
        cfg["duration"] = duration
    return ref.make_reference(cfg, _robot(robot_name).pose_names)


def _hand_reference(robot, t, x):
    """A Reference through the poses x (n, n_dof) at times t, rates left at 0."""
    z = np.zeros_like(x)
    return ref.Reference(t=t, names=robot.pose_names, x_d=x, xdot_d=z, xddot_d=z, task="by_hand")


# ------------------------------------------------------------------ the paper's tasks

# Measured: (first_check, first_time in s, other checks failing at that sample).
PAPER_REGULATION = {
    "3sps": ("joint_cones", 0.0, ()),
    "3sps_offset60": ("joint_cones", 0.0, ()),
    "6pus": ("joint_cones", 0.0, ("euler_limits", SINGULARITY_CHECK)),
}


@pytest.mark.parametrize("robot_name", ROBOTS)
def test_paper_regulation_is_infeasible(robot_name):
    f = check_feasibility(_robot(robot_name), _task_reference("regulation", robot_name, 2.0))
    check, time, also = PAPER_REGULATION[robot_name]
    assert not f.feasible
    assert (f.first_check, f.first_time) == (check, time)
    assert f.checks_at_first_time == (check,) + also
    # The 1 rad phi step is outside from the first sample to the last.
    assert f.fraction_inside == 0.0 and f.failing_samples[check] == f.n_samples


def test_paper_tracking_starts_on_the_3sps_singularity():
    robot = _robot("3sps")
    r = _task_reference("tracking", "3sps", 2.0)
    strict = check_feasibility(robot, r)
    assert (strict.first_check, strict.first_time) == (SINGULARITY_CHECK, 0.0)
    assert strict.singular_start and strict.singular_first_time == 0.0
    # Tolerating the singular start shows what comes next: the joint cones at 0.34 s.
    allowed = check_feasibility(robot, r, allow_singular_start=True)
    assert not allowed.feasible and allowed.first_check == "joint_cones"
    assert allowed.first_time == pytest.approx(0.337, abs=0.01)
    assert allowed.singular_first_time == 0.0 and allowed.failing_samples[SINGULARITY_CHECK] > 0


def test_paper_tracking_leaves_the_6pus_euler_limits_when_psi_passes_0_3():
    f = check_feasibility(_robot("6pus"), _task_reference("tracking", "6pus", 2.0))
    assert f.first_check == "euler_limits"
    assert f.first_time == pytest.approx(0.1, abs=2e-3)  # psi = 3 t reaches 0.3 rad


@pytest.mark.parametrize("task", ["regulation_scaled", "tracking_scaled"])
@pytest.mark.parametrize("robot_name", ROBOTS)
def test_scaled_tasks_are_feasible(task, robot_name):
    robot = _robot(robot_name)
    r = _task_reference(task, robot_name)
    f = check_feasibility(robot, r)
    assert f.feasible, f.message
    assert f.first_check == "" and math.isnan(f.first_time)
    if robot_name == "3sps":
        # Only the start on the home singularity, and briefly (the ramp leaves it).
        assert f.singular_start and f.singular_first_time == 0.0
        assert f.failing_samples[SINGULARITY_CHECK] * r.t[1] < 0.05
        assert all(n == 0 for c, n in f.failing_samples.items() if c != SINGULARITY_CHECK)
    else:
        assert f.fraction_inside == 1.0 and math.isnan(f.singular_first_time)


@pytest.mark.parametrize("robot_name", ["3sps_offset60", "6pus"])
def test_paper_literal_scaled_is_feasible(robot_name):
    cfg = dict(load_group_yaml("task", "paper_literal"), scaled=True)
    f = check_feasibility(_robot(robot_name), ref.make_reference(cfg, _robot(robot_name).pose_names))
    assert f.feasible, f.message


def test_scaled_amplitudes_keep_a_margin_on_the_6pus():
    # The 6-PUS limits the scaled tasks (Euler limits 0.3 rad): 10 % more stays inside,
    # the paper's amplitudes do not.
    cfg = dict(load_group_yaml("task", "regulation_scaled"), duration=2.0)
    bigger = dict(cfg, scaled_phi_scale=1.1 * cfg["scaled_phi_scale"],
                  scaled_psi_amplitude=1.1 * cfg["scaled_psi_amplitude"])
    robot = _robot("6pus")
    assert check_feasibility(robot, ref.make_reference(bigger, robot.pose_names)).feasible
    over = dict(cfg, scaled_psi_amplitude=0.35)
    f = check_feasibility(robot, ref.make_reference(over, robot.pose_names))
    assert f.first_check == "euler_limits"


# -------------------------------------------------------------- references by hand


def test_a_pose_beyond_the_euler_limits_is_flagged_when_it_comes():
    robot = _robot("3sps_offset60")
    t = np.arange(2001) * 1e-3
    x = np.tile([0.01, 0.1, 0.3], (t.size, 1))
    x[t >= 1.0, 1] = 1.45  # beyond euler_upper phi = 1.4 rad
    f = check_feasibility(robot, _hand_reference(robot, t, x))
    assert not f.feasible
    assert f.first_check == "euler_limits" and f.first_time == pytest.approx(1.0)
    assert f.failing_samples["euler_limits"] == 1001  # t = 1.000 .. 2.000 s
    assert f.fraction_inside == pytest.approx(1000 / 2001)


def test_a_sweep_into_a_leg_collision_is_flagged_at_the_first_colliding_sample():
    robot = _robot("3sps_offset60")
    t = np.arange(2001) * 1e-3
    x = np.stack([np.full(t.size, 0.01), np.full(t.size, 0.1), t], -1)  # psi = t rad
    f = check_feasibility(robot, _hand_reference(robot, t, x))
    expected = t[np.argmax(~robot.check_collisions(x))]
    assert 1.5 < expected < 1.9  # the legs cross at psi of about 1.7 rad
    assert (f.first_check, f.first_time) == ("collisions", expected)


def test_a_6pus_position_out_of_the_stroke_is_flagged():
    robot = _robot("6pus")
    t = np.arange(1001) * 1e-3
    x = np.zeros((t.size, 6))  # relative to home
    x[t >= 0.5, 2] = 0.2  # 20 cm up: the rods cannot reach
    f = check_feasibility(robot, _hand_reference(robot, t, x))
    assert (f.first_check, f.first_time) == ("stroke", 0.5)
    # Without the home offset the platform would sit on the base: outside from t = 0.
    g = check_feasibility(robot, _hand_reference(robot, t, x), relative_positions=False)
    assert g.first_time == 0.0


@pytest.mark.parametrize("task", ["circle", "swing3d", "letter_m"])
def test_safe_6pus_position_tasks_pass(task):
    f = check_feasibility(_robot("6pus"), _task_reference(task, "6pus", 8.0))
    assert f.feasible, f.message
    assert f.fraction_inside == 1.0


def test_returning_to_a_singularity_is_never_tolerated():
    robot = _robot("3sps")
    t = np.arange(2001) * 1e-3
    psi = 0.3 * np.minimum(t, 2.0 - t)  # out to 0.3 rad and back to 0 at t = 2 s
    x = np.stack([np.full(t.size, 0.01), np.full(t.size, 0.2), psi], -1)
    f = check_feasibility(robot, _hand_reference(robot, t, x), allow_singular_start=True)
    assert f.singular_start and f.singular_first_time == 0.0
    assert not f.feasible and f.first_check == SINGULARITY_CHECK and f.first_time > 1.9


def test_the_reference_names_its_singular_start_policy():
    robot = _robot("3sps")
    t = np.arange(101) * 1e-3
    x = np.stack([np.full(t.size, 0.01), np.zeros(t.size), 0.5 * t], -1)
    z = np.zeros_like(x)
    strict = ref.Reference(t=t, names=robot.pose_names, x_d=x, xdot_d=z, xddot_d=z)
    lenient = ref.Reference(t=t, names=robot.pose_names, x_d=x, xdot_d=z, xddot_d=z, allow_singular_start=True)
    assert not check_feasibility(robot, strict).feasible
    assert check_feasibility(robot, lenient).feasible
    assert not check_feasibility(robot, lenient, allow_singular_start=False).feasible


# ---------------------------------------------------------------- the check itself


class _CountingRobot:
    """A robot whose checks count their calls and the samples they were given."""

    def __init__(self, robot):
        self.robot, self.calls = robot, []
        self.pose_names, self.home_pose, self.kind = robot.pose_names, robot.home_pose, robot.kind

    def workspace_checks(self):
        def wrap(name, fn):
            def check(x):
                self.calls.append((name, x.shape[0]))
                return fn(x)

            return check

        return {name: wrap(name, fn) for name, fn in self.robot.workspace_checks().items()}


def test_one_vectorised_call_per_check_and_no_side_effects():
    robot = _CountingRobot(_robot("6pus"))
    r = _task_reference("regulation_scaled", "6pus", 2.0)
    before = r.x_d.copy()
    f = check_feasibility(robot, r)
    assert sorted(robot.calls) == sorted((name, r.t.size) for name in f.check_names)
    np.testing.assert_array_equal(r.x_d, before)
    again = check_feasibility(_robot("6pus"), r)
    assert again.to_dict() == dict(f.to_dict(), robot="6pus")


def test_record_form_is_json():
    f = check_feasibility(_robot("3sps"), _task_reference("tracking_scaled", "3sps", 2.0))
    d = json.loads(json.dumps(f.to_dict()))
    assert d["feasible"] and d["first_time"] is None and d["singular_first_time"] == 0.0
    assert d["robot"] == "3sps" and d["task"] == "tracking_scaled"
    assert set(d["failing_samples"]) == set(_robot("3sps").workspace_checks())
    assert "feasible" in f.message


def test_reference_for_another_robot_is_refused():
    r = _task_reference("regulation_scaled", "3sps", 2.0)
    with pytest.raises(ValueError, match="reference.names"):
        check_feasibility(_robot("6pus"), r)


def _feasibility(**over):
    kw = {"feasible": False, "first_time": 0.5, "first_check": "stroke", "checks_at_first_time": ("stroke",),
          "fraction_inside": 0.5, "failing_samples": {"stroke": 3}, "first_failure_times": {"stroke": 0.5},
          "singular_first_time": math.nan, "singular_start": False, "allow_singular_start": False,
          "n_samples": 6}
    kw.update(over)
    return Feasibility(**kw)


BAD = [
    ("fraction", {"fraction_inside": 1.5}, "feasibility.fraction_inside"),
    ("n_samples", {"n_samples": 0}, "feasibility.n_samples"),
    ("first_check", {"first_check": "magic"}, "feasibility.first_check"),
    ("feasible_with_check", {"feasible": True}, "feasibility.first_check"),
    ("times", {"first_failure_times": {"other": 0.1}}, "feasibility.first_failure_times"),
    ("counts", {"failing_samples": {"stroke": "many"}}, "feasibility.failing_samples"),
    ("allow", {}, "allow_singular_start"),
]


@pytest.mark.parametrize("over, key", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_parameters_raise_naming_the_key(over, key):
    with pytest.raises(ValueError, match=key):
        if key == "allow_singular_start":
            check_feasibility(_robot("3sps"), _task_reference("regulation_scaled", "3sps", 2.0),
                              allow_singular_start="yes")
        else:
            _feasibility(**over)


def test_a_sweeps_jobs_share_the_feasibility_of_one_robot_and_reference(monkeypatch):
    """``lt.sim.experiment.feasibility_record`` computes each robot x reference once: jobs
    that differ in the controller reuse it, and any change to the robot or the reference
    samples computes it again, with its own result."""
    from collections import OrderedDict

    import lt.tasks.feasibility as feasibility
    from lt.config import compose
    from lt.sim import experiment

    calls = []

    def counted(robot, reference, **kwargs):
        calls.append(repr(robot))
        return check_feasibility(robot, reference, **kwargs)

    monkeypatch.setattr(feasibility, "check_feasibility", counted)
    monkeypatch.setattr(experiment, "_FEASIBILITY", OrderedDict())

    def built(*overrides):
        return experiment.build(compose(["robot=6pus", "task.duration=0.5", *overrides]))

    scaled_pid, scaled_smc = built("ctrl=pid", "task=regulation_scaled"), built("ctrl=smc", "task=regulation_scaled")
    first = experiment.feasibility_record(scaled_pid)
    assert experiment.feasibility_record(scaled_smc) == first and len(calls) == 1
    assert first["feasible"] is True
    paper = built("ctrl=pid", "task=regulation")
    leaves = experiment.feasibility_record(paper)
    assert len(calls) == 2 and leaves["feasible"] is False and leaves["infeasible_check"]
    expected = check_feasibility(paper.robot, paper.reference)
    assert leaves["infeasible_time"] == expected.first_time and leaves["infeasible_check"] == expected.first_check
    # The same reference on a robot with narrower Euler limits (the task's psi reaches
    # 0.25 rad): computed again, and infeasible.
    narrow = dataclasses.replace(scaled_pid, robot=scaled_pid.robot.replace(euler_upper=(0.2, 0.2, 0.2)))
    strict = experiment.feasibility_record(narrow)
    assert len(calls) == 3 and strict["feasible"] is False and strict["infeasible_check"] == "euler_limits"
    # One reference sample moved: computed again.
    ref_x = scaled_pid.reference.x_d.copy()
    ref_x[-1, 0] += 1.0
    shifted = dataclasses.replace(scaled_pid, reference=dataclasses.replace(scaled_pid.reference, x_d=ref_x))
    experiment.feasibility_record(shifted)
    assert len(calls) == 4
    assert experiment.feasibility_record(scaled_smc) == first and len(calls) == 4
