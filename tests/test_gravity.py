"""The shared gravity treatment: closed-form loads and a gravity-free law model."""

import numpy as np
import pytest

import lt.robots
from lt.control.gravity import feedforward, law_model


@pytest.fixture(scope="module")
def pus():
    return lt.robots.make("6pus")


def test_feedforward_holds_the_6pus_platform_weight(pus):
    x_d = np.tile(pus.home_pose, (4, 1))
    ff = feedforward(pus, x_d, "feedforward")
    # Level platform: the z force is m g and, with the centre of mass on the z axis, no moment.
    np.testing.assert_allclose(ff[:, 2], pus.params.platform_mass * 9.81, rtol=1e-12)
    np.testing.assert_allclose(ff[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-12)


def test_feedforward_torque_of_an_offset_wrist_head():
    """A 3-SPS-1S head of mass m with its centre of mass e = (0, 0, c) above P: at omega = 0
    its height is c cos(phi) whatever psi, V = m g c cos(phi), and the generalised force
    that holds it is h = dV/dphi = -m g c sin(phi)."""
    m, c = 2.5, 0.01
    wrist = lt.robots.make("3sps", com_offset=(0.0, 0.0, c), platform_mass=m)
    phi = np.array([0.1, 0.2, 0.3])
    x_d = np.column_stack([np.zeros(3), phi, np.full(3, 0.5)])
    ff = feedforward(wrist, x_d, "feedforward")
    np.testing.assert_allclose(ff[:, 1], -m * 9.81 * c * np.sin(phi), rtol=1e-9)


@pytest.mark.parametrize("mode", ["model", "none"])
def test_other_modes_give_no_feedforward(pus, mode):
    assert not feedforward(pus, np.tile(pus.home_pose, (3, 1)), mode).any()


def test_law_model_is_gravity_free_except_in_model_mode(pus):
    x, z = pus.home_pose, np.zeros(6)
    assert law_model(pus, "model") is pus
    free = law_model(pus, "feedforward")
    np.testing.assert_allclose(free.bias_force(x, z), 0.0, atol=1e-12)
    np.testing.assert_allclose(free.mass_matrix(x), pus.mass_matrix(x))


def test_unknown_mode_is_refused(pus):
    with pytest.raises(ValueError, match="gravity must be one of"):
        law_model(pus, "cancel")
