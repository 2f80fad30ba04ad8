"""Controllers: one contract suite over every registered scheme and robot, then each
law against its defining equation or a closed-form closed-loop response."""

import numpy as np
import pytest

import lt.control
import lt.robots
from lt.config import conf_dir
from lt.control.fuzzy import evaluate
from lt.integrate import NO_DISTURBANCE, rk4

ROBOTS = sorted(lt.robots.KINDS)
SCHEMES = lt.control.available()
POSE = {"3sps": [0.01, 0.5, 0.5], "6pus": None}


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return lt.robots.make(request.param)


def _pose(robot):
    p = POSE.get(robot.kind)
    return robot.home_pose if p is None else np.array(p)


def _inputs(robot, k):
    rng = np.random.default_rng(k)
    x = _pose(robot) + rng.normal(scale=0.01, size=robot.n_dof)
    return x, rng.normal(scale=0.1, size=robot.n_dof), x + 0.05, np.zeros(robot.n_dof), np.zeros(robot.n_dof)


def _run(ctrl, robot, steps=20):
    out = []
    for k in range(steps):
        x, xd, x_d, xd_d, xdd_d = _inputs(robot, k)
        out.append(ctrl(k * ctrl.sample_time, x, xd, x_d, xd_d, xdd_d))
    return np.array(out)


def test_every_scheme_has_a_config():
    assert set(SCHEMES) == {"pid", "smc", "fpd", "fsmc", "ctc"}


# -- the contract every controller satisfies -----------------------------------------


@pytest.mark.parametrize("name", SCHEMES)
def test_output_shape_and_finiteness(robot, name):
    u = _run(lt.control.make(name, robot), robot)
    assert u.shape == (20, robot.n_dof)
    assert np.all(np.isfinite(u))


@pytest.mark.parametrize("name", SCHEMES)
def test_reset_leaves_no_trace(robot, name):
    ctrl = lt.control.make(name, robot)
    first = _run(ctrl, robot)
    ctrl.reset()
    assert not ctrl.state.memory.any() and not ctrl.state.u.any() and ctrl.samples == 0
    np.testing.assert_array_equal(_run(ctrl, robot), first)


@pytest.mark.parametrize("name", SCHEMES)
def test_deterministic(robot, name):
    np.testing.assert_array_equal(_run(lt.control.make(name, robot), robot), _run(lt.control.make(name, robot), robot))


@pytest.mark.parametrize("name", SCHEMES)
def test_force_clipping_is_respected_and_recorded(robot, name):
    ctrl = lt.control.make(name, robot)
    x = _pose(robot)
    out = ctrl.actuator_forces(x, np.full(robot.n_dof, 1e6))
    assert out.clipped and not out.singular
    assert np.all(np.abs(out.tau) <= robot.force_limit + 1e-12)
    # A sample of the controller step clips and counts; 1 mN is far below any law's output here.
    weak = robot.replace(force_limit=1e-3)
    sampled = lt.control.make(name, weak)
    sampled(0.0, x, np.zeros(robot.n_dof), x + 0.05, np.zeros(robot.n_dof), np.zeros(robot.n_dof))
    assert sampled.clipped_samples == 1 and np.all(np.abs(sampled.state.tau) <= 1e-3 + 1e-15)
    small = ctrl.actuator_forces(x, np.full(robot.n_dof, 1e-3))
    assert not small.clipped
    np.testing.assert_allclose(robot.jacobian(x).T @ small.tau, np.full(robot.n_dof, 1e-3), atol=1e-12)


@pytest.mark.parametrize("name", SCHEMES)
def test_zero_order_hold_between_samples(robot, name):
    ctrl = lt.control.make(name, robot, rate_hz=100.0)
    x, xd, x_d, xd_d, xdd_d = _inputs(robot, 0)
    u0 = ctrl(0.0, x, xd, x_d, xd_d, xdd_d)
    held = ctrl(0.004, x + 0.1, xd, x_d, xd_d, xdd_d)
    np.testing.assert_array_equal(held, u0)
    new = ctrl(0.01, x + 0.1, xd, x_d, xd_d, xdd_d)
    assert not np.allclose(new, u0)
    assert ctrl.samples == 2


@pytest.mark.parametrize(
    "name, overrides, message",
    [
        ("smc", {"lam": -0.33}, r"ctrl.smc.lam must be > 0"),
        ("smc", {"k": 0.0}, r"ctrl.smc.k must be > 0"),
        ("fsmc", {"boundary_layer": [0.1, 0.1]}, r"ctrl.fsmc.boundary_layer needs 1 or"),
        ("pid", {"kp": "stiff"}, r"ctrl.pid.kp must be numeric"),
        ("pid", {"kp_gain": 1.0}, r"unknown ctrl.pid key 'kp_gain'"),
        ("ctc", {"rate_hz": 0.0}, r"ctrl.ctc.rate_hz must be > 0"),
        ("fpd", {"rules": "fpd_9pus"}, r"unknown rule base 'fpd_9pus'"),
        ("fpd", {"rules": "fsmc_3sps"}, r"F-PD needs a two-input rule base"),
    ],
    ids=["negative-lambda", "zero-k", "axis-count", "non-numeric", "unknown-key", "rate", "unknown-rules",
         "wrong-rules"],
)
def test_bad_settings_name_the_key(name, overrides, message):
    with pytest.raises(ValueError, match=message):
        lt.control.make(name, lt.robots.make("3sps"), **overrides)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda text: text.replace("  PB: [ZE, PS, PB, PB, PB]", "  PB: [ZE, PS, PB, PB]"), "rules"),
        (lambda text: text.replace("  PB: [ZE, PS, PB, PB, PB]", "  PB: [ZE, PS, PB, PB, PX]"), "PX"),
    ],
    ids=["missing-entry", "unknown-label"],
)
def test_bad_rule_tables_name_the_problem(tmp_path, edit, message):
    text = (conf_dir() / "ctrl" / "rules" / "fpd_3sps.yaml").read_text()
    path = tmp_path / "edited.yaml"
    path.write_text(edit(text))
    with pytest.raises(ValueError, match=message):
        lt.control.make("fpd", lt.robots.make("3sps"), rules=str(path))


def test_unknown_controller_lists_the_known_ones():
    with pytest.raises(ValueError, match="known: pid, smc"):
        lt.control.make("lqr", lt.robots.make("3sps"))


def test_singular_pose_refuses_the_step():
    robot = lt.robots.make("3sps")  # singular at phi = psi = 0 for every omega
    out = lt.control.make("pid", robot).actuator_forces([0.3, 0.0, 0.0], np.ones(3))
    assert out.singular and not np.isfinite(out.condition) or out.condition > 1e4
    np.testing.assert_array_equal(out.tau, 0.0)


# -- each law against its equation ----------------------------------------------------


def test_pid_matches_its_difference_equation():
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("pid", robot, kp=2.0, ki=3.0, kd=0.5, derivative_filter_s=0.0)
    e = np.array([0.1, -0.2, 0.3])
    ed = np.array([0.05, 0.0, -0.1])
    x = np.zeros(3)
    for k in range(5):
        u = ctrl(k * 1e-3, x, -ed, x + e, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(u, 2.0 * e + 3.0 * 5 * 1e-3 * e + 0.5 * ed, rtol=1e-12)


def test_pid_derivative_filter_is_first_order():
    robot = lt.robots.make("3sps")
    tf = 0.01
    ctrl = lt.control.make("pid", robot, kp=0.0, ki=0.0, kd=1.0, derivative_filter_s=tf)
    ed = np.ones(3)
    for k in range(10):
        u = ctrl(k * 1e-3, np.zeros(3), -ed, np.zeros(3), np.zeros(3), np.zeros(3))
    alpha = 1e-3 / (tf + 1e-3)
    np.testing.assert_allclose(u, 1 - (1 - alpha) ** 10, rtol=1e-12)


def test_pid_anti_windup_holds_the_integral_while_clipped():
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("pid", robot)
    x, e = _pose(robot), np.full(3, 0.2)
    ctrl(0.0, x, np.zeros(3), x + e, np.zeros(3), np.zeros(3))
    held = ctrl.state.memory[:3].copy()
    ctrl.actuator_forces(x, np.full(3, 1e6))  # clipped: the flag is set
    ctrl(1e-3, x, np.zeros(3), x + e, np.zeros(3), np.zeros(3))
    np.testing.assert_array_equal(ctrl.state.memory[:3], held)
    ctrl(2e-3, x, np.zeros(3), x - e, np.zeros(3), np.zeros(3))  # the error unwinds it
    assert np.all(ctrl.state.memory[:3] < held)


def test_fpd_is_the_scaled_rule_surface():
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("fpd", robot)
    x, xd, x_d, xd_d, xdd_d = _inputs(robot, 3)
    g = ctrl.params
    z = np.stack([g.ke * (x_d - x), g.kde * (xd_d - xd)], -1)
    expected = g.ku * evaluate(ctrl.rule_base.compiled, z)
    np.testing.assert_allclose(ctrl(0.0, x, xd, x_d, xd_d, xdd_d), expected, rtol=1e-12)


def test_fsmc_is_smc_plus_the_fuzzy_term():
    robot = lt.robots.make("3sps")
    fsmc, smc = lt.control.make("fsmc", robot), lt.control.make("smc", robot)
    x, xd, x_d, xd_d, xdd_d = _inputs(robot, 4)
    s = (xd_d - xd) + 0.33 * (x_d - x)
    ks, kw = np.array(fsmc.gains["ks"]), np.array(fsmc.gains["kw"])
    w = kw * evaluate(fsmc.rule_base.compiled, (-ks * s)[:, None])
    M, _ = smc.model(x, xd)
    expected = smc(0.0, x, xd, x_d, xd_d, xdd_d) + M @ w  # mass-weighted: w is an acceleration
    np.testing.assert_allclose(fsmc(0.0, x, xd, x_d, xd_d, xdd_d), expected, rtol=1e-12)


def test_smc_paper_disturbance_term_adds_p_times_k_p():
    robot = lt.robots.make("3sps")
    off = lt.control.make("smc", robot)
    on = lt.control.make("smc", robot, paper_disturbance_term=True)
    x, xd, x_d, xd_d, xdd_d = _inputs(robot, 5)
    t = 0.013
    _, h = off.model(x, xd)
    diff = on(t, x, xd, x_d, xd_d, xdd_d) - off(t, x, xd, x_d, xd_d, xdd_d)
    np.testing.assert_allclose(diff, 0.1 * np.sin(2 * np.pi * 5 * t) * h, rtol=1e-10, atol=1e-15)


def test_model_mismatch_scales_the_model():
    robot = lt.robots.make("3sps")
    x, xd = _pose(robot), np.array([0.2, -0.1, 0.3])
    exact, doubled = lt.control.make("ctc", robot), lt.control.make("ctc", robot, model_mismatch=2.0)
    acc = np.array([1.0, 2.0, -1.0])
    u1 = exact(0.0, x, xd, x, xd, acc)
    np.testing.assert_allclose(doubled(0.0, x, xd, x, xd, acc), 2 * u1, rtol=1e-12)
    np.testing.assert_allclose(u1, robot.mass_matrix(x) @ acc + robot.bias_force(x, xd), rtol=1e-12)


def _closed_loop(robot, ctrl, x0, x_target, duration, xdot0=None):
    d = robot.n_dof
    z = np.concatenate([x0, np.zeros(d) if xdot0 is None else xdot0])
    dt = ctrl.sample_time
    traj = [z.copy()]
    for k in range(int(round(duration / dt))):
        u = ctrl(k * dt, z[:d], z[d:], x_target, np.zeros(d), np.zeros(d))
        out = ctrl.actuator_forces(z[:d], u)
        assert not out.singular, f"the test path reached a singular pose at t = {k * dt}"
        x, xd, _ = rk4(robot.model, z[:d].copy(), z[d:].copy(), out.tau, k * dt, dt, NO_DISTURBANCE)
        z = np.concatenate([x, xd])
        traj.append(z.copy())
    return np.array(traj)


def test_ctc_follows_the_critically_damped_closed_form():
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("ctc", robot)
    w = np.sqrt(ctrl.gains["kp"][0])
    x0 = np.array([0.01, 0.5, 0.5])
    target = x0 + np.array([0.02, -0.05, 0.08])
    traj = _closed_loop(robot, ctrl, x0, target, 0.5)
    t = np.arange(len(traj)) * 1e-3
    e0 = target - x0
    expected = target - e0 * ((1 + w * t) * np.exp(-w * t))[:, None]
    # The zero-order hold at 1 kHz delays the loop by half a sample: O(w dt) = 1 %.
    err = np.abs(traj[:, :3] - expected).max()
    assert err < 0.02 * np.abs(e0).max(), err


@pytest.mark.parametrize("name", ["smc", "fsmc"])
def test_sliding_condition_holds_outside_the_boundary_layer(name):
    """s . sdot < 0 on the closed loop wherever every |s_i| exceeds the boundary layer."""
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make(name, robot, boundary_layer=0.02, k=10.0)
    x0 = np.array([0.01, 0.5, 0.5])
    target = x0 + np.array([0.1, -0.1, 0.15])
    # Start moving away from the target, so that reaching the sliding surface takes a while.
    traj = _closed_loop(robot, ctrl, x0, target, 0.25, xdot0=np.array([-1.0, 1.0, -1.2]))
    assert ctrl.clipped_samples == 0
    s = -traj[:, 3:] + ctrl.gains["lam"] * (target - traj[:, :3])
    sdot = np.gradient(s, 1e-3, axis=0)
    outside = np.all(np.abs(s) > ctrl.gains["boundary_layer"], axis=1)
    assert outside.sum() > 50
    assert np.all(np.einsum("ni,ni->n", s, sdot)[outside][1:-1] < 0)


def test_printed_reaching_law_can_chatter_outside_the_boundary_layer():
    """Eq. 18 as printed adds K sat(s) after M: at 1 kHz with the wrist's small inertia the
    axes couple through M^-1 and the sampled loop locks into a limit cycle with |s| well
    outside the boundary layer, where the sliding condition no longer holds."""
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("smc", robot, boundary_layer=0.02, reaching="paper")
    x0 = np.array([0.01, 0.5, 0.5])
    target = x0 + np.array([0.3, -0.3, 0.4])
    traj = _closed_loop(robot, ctrl, x0, target, 0.4, xdot0=np.array([-3.0, 3.0, -4.0]))
    s = -traj[:, 3:] + ctrl.gains["lam"] * (target - traj[:, :3])
    sdot = np.gradient(s, 1e-3, axis=0)
    late = slice(-100, None)
    assert np.abs(s[late]).max() > 5 * ctrl.gains["boundary_layer"]
    outside = np.any(np.abs(s[late]) > 5 * ctrl.gains["boundary_layer"], axis=1)
    assert np.any(np.einsum("ni,ni->n", s[late], sdot[late])[outside] >= 0)


def test_smc_is_the_mass_weighted_closed_form():
    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("smc", robot, k=[1.0, 2.0, 3.0])
    x, xd, x_d, xd_d, xdd_d = _inputs(robot, 6)
    g = ctrl.params
    e, ed = x_d - x, xd_d - xd
    reach = g.k * np.clip((ed + g.lam * e) / g.boundary_layer, -1.0, 1.0)
    M, h = robot.mass_matrix(x), robot.bias_force(x, xd)
    np.testing.assert_allclose(ctrl(0.0, x, xd, x_d, xd_d, xdd_d), M @ (xdd_d + g.lam * ed + reach) + h, rtol=1e-12)


def test_an_unknown_gains_record_fails_at_typing():
    from typing import NamedTuple

    from numba.core.errors import TypingError

    from lt.control.step import controller_step

    class PDGains(NamedTuple):
        kp: np.ndarray

    robot = lt.robots.make("3sps")
    ctrl = lt.control.make("pid", robot)
    x = robot.home_pose
    with pytest.raises(TypingError, match="no control law for gains of type PDGains"):
        controller_step(ctrl.record._replace(gains=PDGains(np.ones(3))), robot.model, ctrl.state, 0.0, x, x, x, x,
                        x, robot.jacobian(x), np.zeros(3))


# -- gain tuning ----------------------------------------------------------------------


@pytest.mark.parametrize("kind", ROBOTS)
def test_shipped_gains_are_what_the_tuning_procedure_gives(kind):
    from lt.config import load_group_yaml
    from lt.control.tuning import load_tuning, tune

    settings = load_tuning()
    tuned = tune(lt.robots.make(kind), settings["robots"][kind], settings["bandwidth_hz"])
    for scheme, gains in tuned.items():
        shipped = load_group_yaml("ctrl", scheme)["gains"][kind]
        for key, value in gains.items():
            np.testing.assert_allclose(shipped[key], value, rtol=1e-5, err_msg=f"{scheme}.{key}: rerun pipelines/tune_gains.py")


@pytest.mark.parametrize("kind", ROBOTS)
def test_fuzzy_pd_can_hold_the_static_load(kind):
    robot = lt.robots.make(kind)
    ctrl = lt.control.make("fpd", robot)
    ku = ctrl.params.ku
    f_max = np.abs(evaluate(ctrl.rule_base.compiled, np.array([[1.0, 1.0]])))[0]
    static = np.abs(robot.bias_force(robot.home_pose, np.zeros(robot.n_dof)))
    assert np.all(ku * f_max >= static)


def test_pid_gains_place_a_triple_pole():
    """kp = 3 w^2 m, ki = w^3 m, kd = 3 w m: s^3 m + kd s^2 + kp s + ki = m (s + w)^3."""
    from lt.control.tuning import load_tuning

    robot = lt.robots.make("3sps")
    settings = load_tuning()
    w = 2 * np.pi * settings["bandwidth_hz"]
    m = np.diag(robot.mass_matrix(settings["robots"]["3sps"]["pose"]))
    g = lt.control.make("pid", robot).gains
    # A triple root is ill-conditioned for np.roots; compare the coefficients instead.
    np.testing.assert_allclose(np.array(g["kd"]) / m, 3 * w, rtol=1e-5)
    np.testing.assert_allclose(np.array(g["kp"]) / m, 3 * w**2, rtol=1e-5)
    np.testing.assert_allclose(np.array(g["ki"]) / m, w**3, rtol=1e-5)
