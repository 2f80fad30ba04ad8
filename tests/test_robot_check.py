"""lt.robots.check_robot: every preset passes, broken models fail the check that names
their fault, and a new mechanism (the test-only gimbal) passes and runs in closed loop."""

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

import lt.control
import lt.robots
from gimbal import Gimbal, GimbalParams
from lt.robots import RobotCheckError, check_robot
from lt.robots.sps3 import SPS3
from lt.sim import simulate
from lt.tasks.references import Reference

DATA = Path(__file__).resolve().parent / "data"


@pytest.mark.parametrize("name", lt.robots.available())
def test_every_robot_preset_passes_check_robot(name):
    robot = lt.robots.make(name)
    report = check_robot(robot)
    assert list(report) == list(lt.robots.CHECKS)
    assert len(robot.workspace_checks()) == 5
    assert not robot._failed_checks(robot.home_pose[None]).any(), "home must be inside the workspace"


#: Mass models beyond the presets: what the folded twin tests of test_sps3 / test_pus6 covered.
VARIANTS = {
    "3sps-offset-com": ("3sps", {"com_offset": (0.01, -0.02, 0.03)}, ()),
    "3sps-paper": ("3sps", {"dynamics": "paper", "com_offset": (0.01, -0.02, 0.03)}, ("energy_conservation",)),
    "6pus-offset-com": ("6pus", {"com_offset": (0.01, -0.015, 0.02), "platform_inertia": [
        [2.4e-2, 1e-3, -2e-3], [1e-3, 1.4e-2, 5e-4], [-2e-3, 5e-4, 1.5e-2]]}, ()),
    "6pus-slider-mass": ("6pus", {"slider_mass": 0.614}, ()),
}


@pytest.mark.parametrize("name, overrides, skip", VARIANTS.values(), ids=VARIANTS.keys())
def test_mass_model_variants_pass_check_robot(name, overrides, skip):
    report = check_robot(lt.robots.make(name, **overrides), seed=3, skip=skip)
    assert set(report) == set(lt.robots.CHECKS) - set(skip)


class _FlippedJacobian(SPS3):
    """The 3-SPS-1S with the sign of its Jacobian wrong."""

    def jacobian(self, x):
        return -super().jacobian(x)


def test_a_wrong_jacobian_sign_fails_the_jacobian_check():
    robot = _FlippedJacobian(lt.robots.make("3sps").params)
    with pytest.raises(RobotCheckError, match="'jacobian' failed") as err:
        check_robot(robot)
    assert err.value.check == "jacobian"


def test_the_printed_wrist_dynamics_fail_energy_conservation():
    with pytest.raises(RobotCheckError) as err:
        check_robot(lt.robots.make("3sps", dynamics="paper"))
    assert err.value.check == "energy_conservation"


def test_unknown_check_names_are_refused():
    with pytest.raises(ValueError, match="unknown check"):
        check_robot(lt.robots.make("3sps"), skip=("jacobain",))


@pytest.fixture
def gimbal(monkeypatch):
    # The one registry line a new robot needs.
    monkeypatch.setitem(lt.robots.KINDS, "gimbal", (Gimbal, GimbalParams))
    return lt.robots.from_config(OmegaConf.to_container(OmegaConf.load(DATA / "gimbal.yaml")))


def test_the_gimbal_passes_check_robot(gimbal):
    assert list(check_robot(gimbal)) == list(lt.robots.CHECKS)


def test_the_gimbal_regulates_under_pid(gimbal):
    """PID from lt.control in the compiled loop of lt.sim, with gains for kind 'gimbal'."""
    ctrl = lt.control.from_config(
        {"scheme": "pid", "gains": {"gimbal": {"kp": 4.0, "ki": 20.0, "kd": 0.4, "derivative_filter_s": 0.002}}}, gimbal)
    target = gimbal.home_pose + np.array([0.3, -0.2])
    t = np.arange(3001) * 1e-3
    x_d = np.broadcast_to(target, (t.size, 2)).copy()
    z = np.zeros_like(x_d)
    result = simulate(gimbal, ctrl, Reference(t=t, names=gimbal.pose_names, x_d=x_d, xdot_d=z, xddot_d=z, task="step"))
    assert result.status == "ok"
    assert np.abs(result.x[0] - target).min() > 0.1
    np.testing.assert_allclose(result.x[-1], target, atol=2e-3)
    assert np.all(np.abs(result.tau[:-1]) <= gimbal.force_limit + 1e-12)
