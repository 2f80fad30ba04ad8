"""The controller's model mismatch: seeded, of the stated size, on the stated fields only."""

import dataclasses

import numpy as np
import pytest

import lt.robots
from lt.config import load_group_yaml
from lt.robots.mismatch import PERTURBED_FIELDS, Mismatch, mismatch_from_config, perturbed_robot

DEFAULT = mismatch_from_config(load_group_yaml("mismatch", "default"))
N_DRAWS = 400
# The sample standard deviation of N_DRAWS normal draws has a relative standard error of
# 1 / sqrt(2 N) = 3.5 %: 4.3 of those.
STD_REL = 0.15


@pytest.fixture(scope="module", params=["3sps", "6pus"])
def draws(request):
    robot = lt.robots.make(request.param)
    rng = np.random.default_rng(11)
    return robot, [perturbed_robot(robot, DEFAULT, rng).params for _ in range(N_DRAWS)]


def _field_changes(nominal, drawn, name):
    return np.array([np.subtract(getattr(p, name), getattr(nominal, name)) for p in drawn], dtype=float)


def test_none_returns_the_plant_itself():
    robot = lt.robots.make("3sps")
    assert perturbed_robot(robot, mismatch_from_config(load_group_yaml("mismatch", "none")), None) is robot


def test_same_seed_same_model_and_another_seed_another():
    robot = lt.robots.make("6pus")
    a = perturbed_robot(robot, DEFAULT, np.random.default_rng(5)).params
    b = perturbed_robot(robot, DEFAULT, np.random.default_rng(5)).params
    c = perturbed_robot(robot, DEFAULT, np.random.default_rng(6)).params
    assert a == b
    assert a != c and a != robot.params


def test_only_the_listed_fields_change(draws):
    robot, drawn = draws
    fields = PERTURBED_FIELDS[robot.kind]
    listed = {*fields["mass"], *fields["leg"], fields["inertia"], fields["com"], *fields["lengths"], *fields["angles"]}
    for f in dataclasses.fields(robot.params):
        if f.name not in listed:
            assert getattr(drawn[0], f.name) == getattr(robot.params, f.name), f.name


def test_mass_error_is_lognormal_of_the_stated_spread(draws):
    robot, drawn = draws
    logs = np.log([p.platform_mass / robot.params.platform_mass for p in drawn])
    assert abs(logs.mean()) < 4 * DEFAULT.mass_rel_std / np.sqrt(N_DRAWS)
    assert logs.std() == pytest.approx(DEFAULT.mass_rel_std, rel=STD_REL)


def test_inertia_stays_positive_definite_with_the_stated_spread(draws):
    robot, drawn = draws
    nominal = np.array(robot.params.platform_inertia)
    mats = np.array([p.platform_inertia for p in drawn])
    assert np.all(np.linalg.eigvalsh(mats).min(axis=1) > 0)
    np.testing.assert_allclose(mats, np.swapaxes(mats, 1, 2))
    logs = np.log(np.diagonal(mats, axis1=1, axis2=2) / np.diag(nominal))
    np.testing.assert_allclose(logs.std(axis=0), DEFAULT.inertia_rel_std, rtol=STD_REL)


def test_centre_of_mass_and_geometry_errors_have_the_stated_spread(draws):
    robot, drawn = draws
    fields = PERTURBED_FIELDS[robot.kind]
    com = _field_changes(robot.params, drawn, fields["com"])
    np.testing.assert_allclose(com.std(axis=0), DEFAULT.com_std, rtol=STD_REL)
    for name in fields["lengths"]:
        assert _field_changes(robot.params, drawn, name).std() == pytest.approx(DEFAULT.geometry_std, rel=STD_REL)
    for name, radius in fields["angles"].items():
        arc = np.radians(_field_changes(robot.params, drawn, name)) * getattr(robot.params, radius)
        np.testing.assert_allclose(np.atleast_2d(arc.T).std(axis=1), DEFAULT.geometry_std, rtol=STD_REL)


def test_leg_inertia_error_per_leg():
    robot = lt.robots.make("3sps")
    rng = np.random.default_rng(2)
    logs = np.log([np.divide(perturbed_robot(robot, DEFAULT, rng).params.leg_inertia, robot.params.leg_inertia)
                   for _ in range(N_DRAWS)])
    np.testing.assert_allclose(logs.std(axis=0), DEFAULT.leg_inertia_rel_std, rtol=STD_REL)
    # One draw per leg: the legs' errors are uncorrelated.
    assert abs(np.corrcoef(logs.T)[0, 1]) < 4 / np.sqrt(N_DRAWS)


def test_the_model_robot_computes_different_dynamics():
    robot = lt.robots.make("6pus")
    model = perturbed_robot(robot, DEFAULT, np.random.default_rng(0))
    x = robot.home_pose
    gravity_true = robot.bias_force(x, np.zeros(6))[2]
    gravity_model = model.bias_force(x, np.zeros(6))[2]
    # The weight the model believes in is its own mass times g.
    assert gravity_model == pytest.approx(model.params.platform_mass * 9.81, rel=1e-6)
    assert gravity_model != pytest.approx(gravity_true, rel=1e-6)


@pytest.mark.parametrize(
    "cfg, message",
    [
        pytest.param({"mass_rel_std": -0.1}, "mismatch.mass_rel_std", id="negative"),
        pytest.param({"com_std": "big"}, "mismatch.com_std", id="text"),
        pytest.param({"geometry": 1e-5}, "geometry", id="unknown-key"),
    ],
)
def test_bad_mismatch_config_names_the_key(cfg, message):
    with pytest.raises(ValueError, match=message):
        mismatch_from_config(cfg)


def test_default_is_on_and_none_is_off():
    assert not DEFAULT.none
    assert Mismatch().none
