"""The closed loop, the metrics and the runner: known answers, failure as data,
reproducibility and step convergence."""

import numpy as np
import pytest

import lt.control
import lt.robots
from lt.config import compose
from lt.metrics import axis_metrics, iae, overshoot, rmse, run_metrics, settling_time, step_like
from lt.sim import SimSettings, simulate
from lt.sim.experiment import SkippedExperiment, build, run_experiment
from lt.tasks.references import Reference


def _step_reference(robot, target, duration=1.0, dt=1e-3):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    x = np.broadcast_to(np.asarray(target, float), (t.size, robot.n_dof)).copy()
    z = np.zeros_like(x)
    return Reference(t=t, names=robot.pose_names, x_d=x, xdot_d=z, xddot_d=z, task="step")


def _rk4_reference(f, t, z, dt):
    """Classical RK4 in plain Python: the oracle the compiled loop is checked against."""
    k1 = f(t, z)
    k2 = f(t + dt / 2, z + dt / 2 * k1)
    k3 = f(t + dt / 2, z + dt / 2 * k2)
    k4 = f(t + dt, z + dt * k3)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def compose_cfg(*overrides):
    return compose(overrides)


@pytest.fixture(scope="module")
def wrist():
    return lt.robots.make("3sps")


# -- the loop ---------------------------------------------------------------------------


def test_computed_torque_loop_is_a_critically_damped_double_integrator(wrist):
    """With the exact model, CTC turns the plant into e'' + 2 w e' + w^2 e = 0."""
    ctrl = lt.control.make("ctc", wrist)
    w = np.sqrt(ctrl.gains["kp"][0])
    target = wrist.home_pose + np.array([0.02, 0.05, -0.04])
    res = simulate(wrist, ctrl, _step_reference(wrist, target), settings=SimSettings(measurement="pose"))
    assert res.status == "ok"
    e0 = target - wrist.home_pose
    closed = target - e0 * ((1 + w * res.t) * np.exp(-w * res.t))[:, None]
    # A zero-order hold at 1 kHz delays the loop by half a sample: O(w dt) of the step.
    assert np.abs(res.x - closed).max() < 0.02 * np.abs(e0).max()


def test_compiled_loop_matches_the_python_controller_and_integrator(wrist):
    ctrl = lt.control.make("pid", wrist)
    target = wrist.home_pose + np.array([0.05, 0.1, 0.1])
    ref = _step_reference(wrist, target, duration=0.3)
    res = simulate(wrist, ctrl, ref, settings=SimSettings(measurement="pose"))
    ctrl.reset()
    z = np.concatenate([wrist.home_pose, np.zeros(3)])
    for k in range(len(res.t) - 1):
        u = ctrl(res.t[k], z[:3], z[3:], target, np.zeros(3), np.zeros(3))
        tau = ctrl.actuator_forces(z[:3], u).tau
        z = _rk4_reference(lambda _t, y: np.concatenate([y[3:], wrist.forward_dynamics(y[:3], y[3:], tau)]), 0.0, z,
                           1e-3)
    np.testing.assert_allclose(res.x[-1], z[:3], atol=1e-10)


def test_fk_measurement_sees_the_true_pose(wrist):
    ctrl = lt.control.make("smc", wrist)
    res = simulate(wrist, ctrl, _step_reference(wrist, wrist.home_pose + 0.1, duration=0.5))
    assert res.status == "ok"
    np.testing.assert_allclose(res.x_measured, res.x, atol=1e-9)
    assert np.median(res.fk_iterations) <= 3


def test_an_unstable_gain_diverges_as_data(wrist):
    ctrl = lt.control.make("pid", wrist, kp=1e5, kd=0.0, ki=0.0)
    # With the physical limits on, this run ends at the joint cones first (status limit).
    res = simulate(wrist, ctrl, _step_reference(wrist, wrist.home_pose + 0.05, duration=2.0),
                   settings=SimSettings(limits="ignore"))
    assert res.status in ("diverged", "singular", "fk_failed")
    assert res.stop_time < 2.0
    assert res.x.shape == (2001, 3) and res.tau.shape == (2001, 3)
    assert np.all(np.isnan(res.x[~res.valid]))
    m = run_metrics(res, transient=0.0)
    assert np.isfinite(m["rmse_phi"]) and np.isnan(m["settling_time_phi"])


def test_reaching_a_singular_pose_ends_the_run(wrist):
    # Drive the default wrist onto its singular locus phi = psi = 0.
    ctrl = lt.control.make("ctc", wrist)
    res = simulate(wrist, ctrl, _step_reference(wrist, [0.01, 0.0, 0.0], duration=2.0))
    assert res.status == "singular"
    assert "cond(J)" in res.message


@pytest.mark.parametrize("name", ["pid", "smc", "fpd", "fsmc", "ctc"])
def test_halving_the_plant_step_changes_rmse_by_under_one_percent(wrist, name):
    ref = _step_reference(wrist, wrist.home_pose + np.array([0.0, 0.3, 0.2]), duration=3.0)
    ctrl = lt.control.make(name, wrist)
    coarse = simulate(wrist, ctrl, ref, settings=SimSettings(plant_substeps=1))
    fine = simulate(wrist, ctrl, ref, settings=SimSettings(plant_substeps=2))
    a, b = run_metrics(coarse, 0.0), run_metrics(fine, 0.0)
    for axis in ("phi", "psi"):
        assert a[f"rmse_{axis}"] == pytest.approx(b[f"rmse_{axis}"], rel=0.01)


# -- metrics on hand-made signals ------------------------------------------------------


def test_metrics_of_a_first_order_step():
    t = np.linspace(0, 10, 10001)
    x = (1 - np.exp(-t))[:, None]
    x_d = np.ones_like(x)
    e = x_d - x
    # Sample mean against the integral: an O(dt) difference, dt = 1e-3.
    np.testing.assert_allclose(rmse(e), np.sqrt((1 - np.exp(-20)) / 20), rtol=1e-3)
    np.testing.assert_allclose(iae(t, e), 1 - np.exp(-10), rtol=1e-6)
    # exp(-t) = 0.02 at t = ln 50.
    np.testing.assert_allclose(settling_time(t, e, np.ones(1)), np.log(50), atol=2e-3)
    np.testing.assert_allclose(overshoot(x, np.ones(1), np.ones(1)), 0.0)


def test_mean_error_after_is_the_steady_offset():
    """A sag of 2 mm plus a 1 mm sinusoid: the mean keeps the sag, the RMS mixes both."""
    t = np.linspace(0, 10, 10001)
    x_d = np.zeros((t.size, 1))
    x = -0.002 + 0.001 * np.sin(2 * np.pi * t)[:, None]
    out = axis_metrics(t, x, x_d, transient=5.0, finished=True)
    np.testing.assert_allclose(out["mean_error_after"], [0.002], atol=1e-7)
    np.testing.assert_allclose(out["rmse_after"], [np.sqrt(0.002**2 + 0.001**2 / 2)], rtol=1e-3)


def test_overshoot_of_a_damped_oscillation():
    t = np.linspace(0, 20, 20001)
    zeta, wn = 0.3, 2.0
    wd = wn * np.sqrt(1 - zeta**2)
    x = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    expected = 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    np.testing.assert_allclose(overshoot(x[:, None], np.ones(1), np.ones(1)), expected, rtol=1e-4)


def test_overshoot_is_nan_on_a_sinusoid_and_finite_on_a_step():
    """Columns: a unit step, a ramp to a 0.25 plateau, a 0.5 sin(pi t) sinusoid."""
    t = np.linspace(0, 20, 20001)
    zeta, wn = 0.3, 2.0
    wd = wn * np.sqrt(1 - zeta**2)
    response = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    x_d = np.column_stack([np.ones_like(t), 0.25 * np.clip(t, 0, 1), 0.5 * np.sin(np.pi * t)])
    x = np.column_stack([response, 0.25 * np.clip(t - 0.1, 0, 1), 0.5 * np.sin(np.pi * (t - 0.1))])
    out = axis_metrics(t, x, x_d, transient=5.0, finished=True)["overshoot"]
    np.testing.assert_allclose(out[0], 100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)), rtol=1e-4)
    assert out[1] == pytest.approx(0.0, abs=1e-9)
    assert np.isnan(out[2])


@pytest.mark.parametrize(
    "x_d, expected",
    [
        pytest.param([0.0, 0.5, 1.0, 1.0], True, id="ramp-to-hold"),
        pytest.param([1.0, 1.0, 1.0, 1.0], True, id="step-at-t0"),
        pytest.param([0.0, 0.5, 1.0, 1.5], False, id="still-moving"),
        pytest.param([0.0, 1.2, 1.0, 1.0], False, id="reverses"),
        pytest.param([-0.5, 0.5, 1.0, 1.0], False, id="starts-backwards"),
        pytest.param([0.0, 0.0, 0.0, 0.0], False, id="not-commanded"),
    ],
)
def test_step_like_references(x_d, expected):
    assert step_like(np.asarray(x_d)[:, None], np.zeros(1))[0] == expected


def test_settling_is_nan_when_never_settled_or_not_commanded():
    t = np.linspace(0, 1, 11)
    e = np.ones((11, 2))
    out = settling_time(t, e, np.array([1.0, 0.0]))
    assert np.isnan(out).all()


# -- the runner --------------------------------------------------------------------------


def test_same_config_twice_gives_identical_metrics():
    cfg = compose_cfg("ctrl=fpd", "task.duration=1.0", "disturbance=floor_5hz", "results_dir=unused")
    a, b = run_experiment(cfg), run_experiment(cfg)
    for key, value in a.metrics.items():
        if key in ("wall_time_s", "rtf"):
            continue
        assert value == b.metrics[key] or (np.isnan(value) and np.isnan(b.metrics[key])), key


def test_the_beam_miss_follows_each_results_reference():
    """miss_distance keeps an experiment's beam targets for its next result: a result
    with another reference still gets its own targets."""
    import dataclasses

    import lt.sim.experiment as experiment

    exp = build(compose(["task=tracker_lock", "task.duration=0.5"]))
    result = experiment.run_built(exp, feasibility=False).result
    experiment._BEAM_TARGETS.clear()
    moved = dataclasses.replace(result, x_d=result.x_d + 1e-3)
    first = experiment.miss_distance(exp, result)
    on_moved = experiment.miss_distance(exp, moved)
    experiment._BEAM_TARGETS.clear()
    np.testing.assert_array_equal(on_moved, experiment.miss_distance(exp, moved))
    np.testing.assert_array_equal(first, experiment.miss_distance(exp, result))
    assert not np.allclose(first, on_moved)


def test_position_task_on_the_wrist_is_skipped():
    with pytest.raises(SkippedExperiment, match="no position axes"):
        build(compose_cfg("robot=3sps", "task=circle", "results_dir=unused"))


def test_skip_rules_leave_runs_out():
    cfg = compose_cfg("robot=6pus", "task=circle", "disturbance=none", "results_dir=unused",
                      "skip=[{task: [circle], disturbance: none}]")
    with pytest.raises(SkippedExperiment, match="rule"):
        build(cfg)


@pytest.mark.parametrize(
    "override, message",
    [
        ("sim.substeps=2", "substeps"),
        ("sim.plant_substeps=many", "plant_substeps"),
        ("colour=red", "colour"),
    ],
    ids=["unknown-sim-key", "wrong-type", "unknown-top-key"],
)
def test_config_errors_name_the_key(override, message):
    with pytest.raises(Exception, match=message):
        compose_cfg(override, "results_dir=unused")


@pytest.mark.parametrize(
    "override, message",
    [
        ("ctrl.gains={3sps: {lam: -1}}", "lam must be > 0"),
        ("robot.r_b=-0.2", "r_b must be positive"),
        ("task.duration=-1", "duration"),
        ("sim.measurement=camera", "sim.measurement"),
    ],
    ids=["gain", "geometry", "duration", "measurement"],
)
def test_bad_values_fail_before_simulating(override, message):
    cfg = compose_cfg("ctrl=smc", override, "results_dir=unused")
    with pytest.raises(ValueError, match=message):
        build(cfg)


def test_resolved_config_identifies_the_run():
    a = build(compose_cfg("results_dir=a"))
    b = build(compose_cfg("results_dir=b"))
    c = build(compose_cfg("results_dir=a", "ctrl=smc"))
    assert a.run_id == b.run_id, "where results go is not part of the experiment"
    assert a.run_id != c.run_id
    assert build(compose_cfg("results_dir=a", "seed=1")).run_id != a.run_id, "the seed is part of the run"


def _platform_base_acceleration_force(robot, x, a) -> np.ndarray:
    """Q = -(dr_com/dx)^T m a with r_com = p + R e, in numpy (an independent reference);
    the 6-PUS sliders add -J^T (m_s u_i . a). x (..., n_dof), a (3,) m/s^2."""
    from lt.rotations import euler_rate_matrix, rotation_matrix

    kind = robot.kind
    x = np.asarray(x, dtype=float)
    a = np.asarray(a, dtype=float)
    p = robot.params
    m = float(p.platform_mass)
    ang = x[..., -3:]
    Re = np.einsum("...ij,j->...i", rotation_matrix(ang), np.asarray(p.com_offset, dtype=float))
    moment = np.cross(Re, -m * a)
    q_ang = np.einsum("...ji,...j->...i", euler_rate_matrix(ang), moment)
    if kind == "3sps":
        return q_ang
    q = np.concatenate([np.broadcast_to(-m * a, x.shape[:-1] + (3,)), q_ang], axis=-1)
    m_s = float(getattr(p, "slider_mass", 0.0))
    if m_s > 0:
        f = -m_s * (np.asarray(robot.slider_axes) @ a)
        q = q + np.einsum("...ij,i->...j", robot.jacobian(x), f)
    return q


@pytest.mark.parametrize(
    "name, overrides",
    [("3sps", {"com_offset": (0.01, -0.02, 0.03)}), ("6pus", {}), ("6pus", {"slider_mass": 0.614})],
    ids=["wrist-offset-com", "6pus", "6pus-sliders"],
)
def test_loop_base_motion_force_matches_a_numpy_reference(name, overrides):
    from lt.robots import kernels

    robot = lt.robots.make(name, **overrides)
    x = robot.home_pose + 0.02
    a = np.array([0.1, -0.2, 0.3])
    Q = kernels.base_force_one(robot.model, 0.0, x, robot.jacobian(x), a)
    np.testing.assert_allclose(Q, _platform_base_acceleration_force(robot, x, a), rtol=1e-9, atol=1e-12)
    assert np.abs(Q).max() > 0


def test_balanced_wrist_ignores_base_motion(wrist):
    from lt.config import load_group_yaml
    from lt.tasks.disturbance import disturbance_from_config

    ref = _step_reference(wrist, wrist.home_pose + np.array([0.0, 0.1, 0.1]), duration=0.5)
    shaken = disturbance_from_config({**load_group_yaml("disturbance", "base_motion"), "amplitude": 5.0})
    calm = simulate(wrist, lt.control.make("pid", wrist), ref)
    moved = simulate(wrist, lt.control.make("pid", wrist), ref, shaken)
    np.testing.assert_allclose(moved.x, calm.x, atol=1e-12)
    heavy = wrist.replace(com_offset=(0.0, 0.0, 0.05))
    off = simulate(heavy, lt.control.make("pid", heavy), ref, shaken)
    assert np.abs(off.x - simulate(heavy, lt.control.make("pid", heavy), ref).x).max() > 1e-6


def test_sweeper_compiles_each_kernel_choice_once_grouped_by_robot_and_controller():
    import itertools

    from hydra_plugins.lt_sweeper.covering_sweeper import covering_jobs, kernel_jobs

    jobs = [[f"robot={r}", f"ctrl={c}", f"disturbance={d}", f"task={t}"]
            for r, c, d, t in itertools.product(["3sps", "6pus"], ["pid", "smc", "fpd"], ["none", "floor_5hz"],
                                                ["regulation", "tracking"])]
    groups = kernel_jobs(jobs)
    assert len(groups) == 6, "one group per robot x controller"
    for group in groups:
        assert len({tuple(j[:2]) for j in group}) == 1
        assert sorted(j[2] for j in group) == ["disturbance=floor_5hz", "disturbance=none"]
    covering = covering_jobs(jobs)
    assert set().union(*map(set, covering)) == set().union(*map(set, jobs))
    assert len(covering) == 3, "as many composed jobs as the largest swept key has values"


def test_covering_jobs_compose_each_choice_once_and_take_the_batches_from_them():
    import itertools

    from hydra_plugins.lt_sweeper.covering_sweeper import covering_jobs

    jobs = [[f"robot={r}", f"ctrl={c}", f"robustness.batch={b}"]
            for r, c, b in itertools.product(["3sps", "6pus"], ["pid", "smc", "fpd", "fsmc", "ctc"], range(10))]
    covering = covering_jobs(jobs)
    assert set().union(*map(set, covering)) == set().union(*map(set, jobs))
    # The batch index is substituted into a composed config: 5 compositions cover the
    # 2 robots and 5 controllers, and every batch index comes from one of them.
    assert len({tuple(job[:2]) for job in covering}) == 5
    assert sorted({job[2] for job in covering}) == sorted({job[2] for job in jobs})


def test_an_unregistered_robot_record_runs_no_other_robots_code(wrist):
    from typing import NamedTuple

    from numba.core.errors import TypingError

    from lt.robots import kernels

    class GimbalModel(NamedTuple):
        base_joints: np.ndarray

    stranger = lt.robots.make("3sps")
    stranger.__dict__["model"] = GimbalModel(wrist.base_joints)
    ref = _step_reference(wrist, wrist.home_pose, duration=0.01)
    with pytest.raises(ValueError, match="GimbalModel has no compiled kernels"):
        simulate(stranger, lt.control.make("pid", wrist), ref)
    with pytest.raises(TypingError, match="no robot kernels registered for GimbalModel"):
        kernels.ik_batch(stranger.model, np.zeros((1, 3)))
