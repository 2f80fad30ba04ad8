"""The fast Mamdani engine against scikit-fuzzy, and the rule files against the paper.

scikit-fuzzy's ``skfuzzy.control`` is the reference: the same system is built there from
the same membership functions, universe and rules. Its array-input mode gives the
reference for many points in one call; one test checks it against scalar ``compute()``.
"""

from __future__ import annotations

import io
import itertools
from pathlib import Path

import numpy as np
import pytest
import skfuzzy as fuzz
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numba import njit
from skfuzzy import control as ctrl
from skfuzzy.control.exceptions import EmptyMembershipError

from lt.control.fuzzy import (
    RuleBase,
    evaluate,
    evaluate_one,
    firing_strengths,
    load_rule_base,
)
from lt.control.fuzzy_inference import evaluate_into, scratch_size
from lt.control.laws import FUZZY_SCRATCH
from lt.report.figures import plot_rule_base

# skfuzzy 0.5 calls np.maximum with three positional arguments on every compute.
pytestmark = pytest.mark.filterwarnings(
    "ignore:Passing more than 2 positional arguments:DeprecationWarning"
)

RULES_DIR = Path(__file__).resolve().parents[1] / "conf" / "ctrl" / "rules"
NAMES = ["fpd_3sps", "fpd_6pus", "fsmc_3sps", "fsmc_6pus"]

# The tables as the paper prints them (PAPER_NOTES, section "Controllers").
PAPER_TABLES = {
    "fpd_3sps": "NB: NB NB NB NS ZE | NS: NB NB NS ZE PS | ZE: NB NS ZE PS PB "
    "| PS: NS ZE PS PB PB | PB: ZE PS PB PB PB",
    "fpd_6pus": "NB: NB NB NB NS ZE | NS: NB NS NS ZE PS | ZE: NB NS ZE PB PB "
    "| PS: NS ZE PS PS PB | PB: ZE PS PB PB PB",
    "fsmc_3sps": "NB: PB | NM: PM | NS: PS | ZE: ZE | PS: NS | PM: NM | PB: NB",
    "fsmc_6pus": "NB: PB | NM: PM | NS: PB | ZE: ZE | PS: NB | PM: NM | PB: NB",
}


# ---------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------


def rule_base(name: str) -> RuleBase:
    return load_rule_base(RULES_DIR / f"{name}.yaml")


def raw_spec(name: str) -> dict:
    with open(RULES_DIR / f"{name}.yaml", encoding="utf-8") as stream:
        return yaml.safe_load(stream)


def skfuzzy_system(rb: RuleBase, lenient: bool = True):
    """The same rule base built with skfuzzy.control; returns (simulation, inputs, output)."""
    universe = rb.universe

    def terms(variable, fuzzy_var, used=None):
        for mf in variable.mfs:
            if used is not None and mf.label not in used:
                continue
            make = fuzz.trimf if mf.shape == "triangle" else fuzz.trapmf
            fuzzy_var[mf.label] = make(universe, list(mf.params))
        return fuzzy_var

    antecedents = [terms(v, ctrl.Antecedent(universe, v.name)) for v in rb.inputs]
    # Output sets no rule concludes (NS and PS of the 6-PUS F-SMC) are left out: they
    # never contribute, and skfuzzy 0.5's array mode fails on a term without a rule.
    consequent = terms(
        rb.output,
        ctrl.Consequent(universe, rb.output.name, defuzzify_method="centroid"),
        used=set(rb.rules),
    )
    rules = []
    for cell, label in zip(np.ndindex(*rb.table_shape), rb.rules):
        condition = antecedents[0][rb.inputs[0].labels[cell[0]]]
        for antecedent, variable, k in zip(antecedents[1:], rb.inputs[1:], cell[1:]):
            condition = condition & antecedent[variable.labels[k]]
        rules.append(ctrl.Rule(condition, consequent[label]))
    simulation = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), lenient=lenient)
    return simulation, antecedents, consequent


def skfuzzy_outputs(rb: RuleBase, points: np.ndarray) -> np.ndarray:
    """Reference outputs for points of shape (n, n_inputs), in one array-mode compute."""
    simulation, antecedents, consequent = skfuzzy_system(rb)
    for antecedent, column in zip(antecedents, points.T):
        simulation.input[antecedent.label] = column.copy()
    simulation.compute()
    return np.asarray(simulation.output[consequent.label], dtype=float)


def probe_points(rb: RuleBase, n: int = 1000, seed: int = 0) -> np.ndarray:
    """n test inputs: breakpoints, the saturated edges, just off breakpoints, then random."""
    rng = np.random.default_rng(seed)
    k = rb.n_inputs
    breaks = sorted({p for v in rb.inputs for mf in v.mfs for p in mf.params})
    special = breaks + [-1.0 - 1e-9, 1.0 + 1e-9, -1.5, 1.5, -10.0, 10.0]
    structured = np.array(list(itertools.product(special, repeat=k)), dtype=float)
    near = np.concatenate([np.array(breaks) + d for d in (-1e-7, 1e-7, -3e-3, 3e-3)])
    near_rows = rng.uniform(-1.0, 1.0, size=(near.size * k, k))
    for i in range(k):
        near_rows[i * near.size : (i + 1) * near.size, i] = near
    rows = np.concatenate([structured, near_rows])[:n]
    fill = rng.uniform(-1.25, 1.25, size=(n - rows.shape[0], k))
    return np.concatenate([rows, fill])


def core_midpoint(mf) -> float:
    a, b, c, d = mf.corners
    return 0.5 * (b + c)


def set_centroid(rb: RuleBase, label: str) -> float:
    """Centroid of one output set at full strength, on the engine's grid."""
    mf = rb.output.mfs[rb.output.index(label)]
    return float(fuzz.centroid(rb.universe, mf.degree(rb.universe)))


def write_spec(spec: dict, path: Path) -> Path:
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def gap_spec(n_inputs: int) -> dict:
    """Two sets per variable with a gap (-0.2, 0.2) between them: rules can all miss."""
    mfs = {
        "N": {"shape": "triangle", "params": [-1.0, -0.6, -0.2]},
        "P": {"shape": "triangle", "params": [0.2, 0.6, 1.0]},
    }
    variable = {"labels": ["N", "P"], "mfs": mfs}
    rules = {"N": "P", "P": "N"} if n_inputs == 1 else {"N": ["P", "P"], "P": ["N", "N"]}
    return {
        "name": f"gap_{n_inputs}",
        "resolution": 201,
        "inputs": [{"name": f"x{i}", **variable} for i in range(n_inputs)],
        "output": {"name": "y", **variable},
        "rules": rules,
    }


# ---------------------------------------------------------------------------------------
# Agreement with scikit-fuzzy
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_matches_skfuzzy_on_1000_points(name):
    rb = rule_base(name)
    points = probe_points(rb, n=1000)
    assert points.shape == (1000, rb.n_inputs)
    assert np.any(np.abs(points) > 1.0), "the probe must include saturated inputs"
    np.testing.assert_allclose(rb.evaluate(points), skfuzzy_outputs(rb, points), rtol=0, atol=1e-12)


def test_skfuzzy_array_mode_equals_scalar_compute():
    rb = rule_base("fpd_3sps")
    points = probe_points(rb, n=12, seed=3)
    simulation, antecedents, consequent = skfuzzy_system(rb)
    scalar = []
    for point in points:
        for antecedent, value in zip(antecedents, point):
            simulation.input[antecedent.label] = float(value)
        simulation.compute()
        scalar.append(simulation.output[consequent.label])
    np.testing.assert_allclose(skfuzzy_outputs(rb, points), scalar, rtol=0, atol=1e-12)


def test_three_input_rule_base_matches_skfuzzy():
    spec = raw_spec("fpd_3sps")
    third = dict(spec["inputs"][1], name="ie")
    spec["inputs"].append(third)
    rows = spec["rules"]
    # A third input that shifts the consequent one label up or down the output scale.
    labels = spec["output"]["labels"]

    def shift(label, by):
        return labels[min(max(labels.index(label) + by, 0), len(labels) - 1)]

    spec["rules"] = {
        e: [[shift(cell, by) for by in (-2, -1, 0, 1, 2)] for cell in row] for e, row in rows.items()
    }
    rb = RuleBase.from_dict(spec)
    assert rb.table_shape == (5, 5, 5)
    points = probe_points(rb, n=200, seed=5)
    np.testing.assert_allclose(rb.evaluate(points), skfuzzy_outputs(rb, points), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_single_point_kernel_equals_batch(name):
    rb = rule_base(name)
    points = probe_points(rb, n=200, seed=1)
    one = np.array([evaluate_one(rb.compiled, p) for p in points])
    np.testing.assert_array_equal(one, rb.evaluate(points))


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_kernel_in_a_reused_scratch_equals_the_kernel(name):
    """evaluate_into leaves nothing in its scratch that the next point reads: a scratch
    reused over every point, one poisoned with NaN, one too short (replaced) and the
    controller's (``FUZZY_SCRATCH``) give evaluate_one's outputs to the bit."""
    rb = rule_base(name)
    points = probe_points(rb, n=200, seed=2)
    n_inputs = points.shape[1]
    expected = np.array([evaluate_one(rb.compiled, p) for p in points])
    assert scratch_size(rb.compiled, n_inputs) <= FUZZY_SCRATCH
    for scratch in (np.full(scratch_size(rb.compiled, n_inputs), np.nan), np.empty(3), np.zeros(FUZZY_SCRATCH)):
        got = np.array([evaluate_into(rb.compiled, p, scratch) for p in points])
        np.testing.assert_array_equal(got, expected)


def test_kernel_runs_inside_a_numba_loop():
    @njit
    def closed_loop(compiled, steps):
        # A toy first-order plant driven by the fuzzy output, as a simulation would be.
        errors = np.empty(steps + 1)
        errors[0] = 0.8
        x = np.empty(2)
        previous = errors[0]
        for k in range(steps):
            x[0] = errors[k]
            x[1] = (errors[k] - previous) * 10.0
            previous = errors[k]
            errors[k + 1] = errors[k] - 0.2 * evaluate_one(compiled, x)
        return errors

    rb = rule_base("fpd_3sps")
    compiled_run = closed_loop(rb.compiled, 200)
    python_run = [0.8]
    previous = 0.8
    for _ in range(200):
        error = python_run[-1]
        u = rb.evaluate([[error, (error - previous) * 10.0]])[0]
        previous = error
        python_run.append(error - 0.2 * u)
    np.testing.assert_array_equal(compiled_run, python_run)
    assert abs(compiled_run[-1]) < 0.5 * abs(compiled_run[0])


# ---------------------------------------------------------------------------------------
# The rule files say what the paper says
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_rule_file_encodes_the_paper_table(name):
    rb = rule_base(name)
    rows = (row.split(":") for row in PAPER_TABLES[name].split("|"))
    expected = {first.strip(): rest.split() for first, rest in rows}
    if rb.n_inputs == 1:
        actual = {label: [rb.consequent(label)] for label in rb.inputs[0].labels}
    else:
        actual = {
            e: [rb.consequent(e, de) for de in rb.inputs[1].labels] for e in rb.inputs[0].labels
        }
    assert actual == expected


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_output_at_set_cores_is_the_consequent_centroid(name):
    # At the core of one set per input exactly one rule fires, fully: the output is the
    # centroid of that rule's consequent. This reads the whole table back from the engine.
    rb = rule_base(name)
    cores = [[core_midpoint(mf) for mf in v.mfs] for v in rb.inputs]
    points = np.array(list(itertools.product(*cores)))
    expected = [set_centroid(rb, label) for label in rb.rules]
    np.testing.assert_allclose(rb.evaluate(points), expected, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------
# Symmetries the tables imply
# ---------------------------------------------------------------------------------------


def test_table1_surface_is_odd():
    rb = rule_base("fpd_3sps")
    points = np.random.default_rng(7).uniform(-1.2, 1.2, size=(2000, 2))
    np.testing.assert_allclose(rb.evaluate(-points), -rb.evaluate(points), rtol=0, atol=1e-12)
    assert abs(rb.evaluate([[0.0, 0.0]])[0]) < 1e-12


def test_table2_is_not_odd_where_its_ze_row_breaks_symmetry():
    # Row ZE of Table 2 reads NB NS ZE PB PB: (ZE, PS) -> PB but (ZE, NS) -> NS.
    rb = rule_base("fpd_6pus")
    up, down = rb.evaluate([[0.0, 0.3], [0.0, -0.3]])
    assert up == pytest.approx(set_centroid(rb, "PB"), abs=1e-12)
    assert down == pytest.approx(set_centroid(rb, "NS"), abs=1e-12)
    assert up + down > 0.3


@pytest.mark.parametrize("name", ["fsmc_3sps", "fsmc_6pus"], ids=["3sps", "6pus"])
def test_fsmc_curve_is_odd(name):
    rb = rule_base(name)
    s = np.linspace(-1.3, 1.3, 1301)[:, None]
    np.testing.assert_allclose(rb.evaluate(-s), -rb.evaluate(s), rtol=0, atol=1e-12)


def test_fsmc_3sps_curve_is_decreasing():
    rb = rule_base("fsmc_3sps")
    w = rb.evaluate(np.linspace(-1.0, 1.0, 2001)[:, None])
    assert np.all(np.diff(w) <= 1e-12)
    assert w[0] > 0.5 > -0.5 > w[-1]


def test_fsmc_6pus_pushes_hardest_on_small_sliding_values():
    # NS -> PB: at the core of NS the output equals the one at the NB shoulder, more than at NM.
    rb = rule_base("fsmc_6pus")
    at_nb, at_nm, at_ns = rb.evaluate([[-1.0], [-0.5], [-0.25]])
    assert at_ns == pytest.approx(at_nb, abs=1e-12)
    assert at_ns > at_nm


# ---------------------------------------------------------------------------------------
# Saturation, NaN and the no-fire rule
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_inputs_beyond_the_universe_saturate(name):
    rb = rule_base(name)
    points = probe_points(rb, n=300, seed=2) * 3.0
    np.testing.assert_array_equal(rb.evaluate(points), rb.evaluate(np.clip(points, -1.0, 1.0)))


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (2,), elements=st.floats(-1e6, 1e6)))
def test_output_stays_in_the_universe_and_saturates(x):
    rb = rule_base("fpd_6pus")
    value = evaluate_one(rb.compiled, x)
    assert -1.0 <= value <= 1.0
    assert value == evaluate_one(rb.compiled, np.clip(x, -1.0, 1.0))


def test_nan_input_gives_nan_output():
    rb = rule_base("fpd_3sps")
    out = rb.evaluate([[np.nan, 0.0], [0.1, 0.2]])
    assert np.isnan(out[0]) and np.isfinite(out[1])
    assert np.all(np.isnan(rb.firing_strengths([[0.0, np.nan]])))


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_shipped_rule_bases_always_fire(name):
    # Overlapping sets whose degrees sum to one and a full table: some rule fires with
    # strength >= 1/2 everywhere, so the no-fire branch is unreachable for these files.
    rb = rule_base(name)
    axis = np.linspace(-1.0, 1.0, 401 if rb.n_inputs == 1 else 201)
    points = np.array(list(itertools.product(axis, repeat=rb.n_inputs)))
    assert rb.firing_strengths(points).max(axis=1).min() >= 0.5 - 1e-12


@pytest.mark.parametrize(
    "point",
    [(0.0,), (0.15,), (-0.2,), (0.2,)],
    ids=["centre", "inside-gap", "left-edge-of-gap", "right-edge-of-gap"],
)
def test_no_rule_firing_gives_zero_one_input(point):
    rb = RuleBase.from_dict(gap_spec(1))
    assert np.all(rb.firing_strengths([point]) == 0.0)
    assert rb.evaluate([point])[0] == 0.0
    assert evaluate_one(rb.compiled, np.array(point)) == 0.0


@pytest.mark.parametrize(
    "point",
    [(0.0, 0.0), (0.6, 0.1), (-0.1, -0.6)],
    ids=["both-in-gap", "first-fires-second-in-gap", "first-in-gap-second-fires"],
)
def test_no_rule_firing_gives_zero_two_inputs(point):
    rb = RuleBase.from_dict(gap_spec(2))
    assert np.all(rb.firing_strengths([point]) == 0.0)
    assert rb.evaluate([point])[0] == 0.0


def test_skfuzzy_raises_where_the_engine_returns_zero():
    # Lenient (the default), skfuzzy 0.5 just leaves the output out; strict, it raises.
    rb = RuleBase.from_dict(gap_spec(1))
    simulation, (antecedent,), _ = skfuzzy_system(rb, lenient=False)
    simulation.input[antecedent.label] = 0.0
    with pytest.raises(EmptyMembershipError):
        simulation.compute()


def coarse_spec() -> dict:
    """An 11-point grid and uneven sets whose edges cross mid-cell at most cuts: there the
    sampled aggregate is a chord, far (about 1e-2) from the exact max of the sets."""
    inputs = {
        "N": {"shape": "trapezoid", "params": [-1.0, -1.0, -0.4, 0.2]},
        "Z": {"shape": "triangle", "params": [-0.6, 0.0, 0.4]},
        "P": {"shape": "trapezoid", "params": [-0.2, 0.6, 1.0, 1.0]},
    }
    outputs = {
        "N": {"shape": "trapezoid", "params": [-1.0, -1.0, -0.8, 0.2]},
        "Z": {"shape": "triangle", "params": [-0.6, -0.2, 0.6]},
        "P": {"shape": "triangle", "params": [-0.4, 0.8, 1.0]},
    }
    return {
        "name": "coarse",
        "resolution": 11,
        "inputs": [{"name": f"x{i}", "labels": ["N", "Z", "P"], "mfs": inputs} for i in range(2)],
        "output": {"name": "y", "labels": ["N", "Z", "P"], "mfs": outputs},
        "rules": {"N": ["N", "Z", "P"], "Z": ["Z", "P", "N"], "P": ["P", "N", "Z"]},
    }


def test_coarse_grid_centroid_is_scikit_fuzzys_chords_not_the_exact_sets():
    rb = RuleBase.from_dict(coarse_spec())
    points = probe_points(rb, n=2000, seed=3)
    engine = rb.evaluate(points)
    np.testing.assert_allclose(engine, skfuzzy_outputs(rb, points), rtol=0, atol=1e-12)
    # The centroid of the exact aggregate, on a grid fine enough to resolve its kinks,
    # differs: the chords over the crossing cells are what scikit-fuzzy integrates.
    fine = np.linspace(-1.0, 1.0, 20001)
    strengths = rb.firing_strengths(points)
    outputs = [rb.output.mfs[rb.output.index(label)] for label in rb.rules]
    exact = np.empty(len(points))
    for n, row in enumerate(strengths):
        aggregate = np.max([np.minimum(w, mf.degree(fine)) for w, mf in zip(row, outputs)], axis=0)
        exact[n] = np.sum(fine * aggregate) / np.sum(aggregate)
    assert np.max(np.abs(engine - exact)) > 1e-3


def test_gap_rule_base_still_matches_skfuzzy_where_rules_fire():
    rb = RuleBase.from_dict(gap_spec(2))
    axis = np.array([-0.99, -0.7, -0.5, -0.21, 0.21, 0.33, 0.6, 0.95])
    points = np.array(list(itertools.product(axis, repeat=2)))
    np.testing.assert_allclose(rb.evaluate(points), skfuzzy_outputs(rb, points), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------
# Bad rule files
# ---------------------------------------------------------------------------------------


def _drop_row(spec):
    del spec["rules"]["NS"]


def _null_cell(spec):
    spec["rules"]["ZE"][2] = None


def _row_as_incomplete_mapping(spec):
    spec["rules"]["PS"] = {"NB": "NS", "NS": "ZE", "ZE": "PS", "PS": "PB"}


def _unknown_output_label(spec):
    spec["rules"]["PS"][1] = "XX"


def _unknown_row_label(spec):
    spec["rules"]["QQ"] = ["NB"] * 5


def _unknown_mf_label(spec):
    spec["inputs"][0]["mfs"]["ZZ"] = {"shape": "triangle", "params": [-0.3, 0.0, 0.3]}


def _missing_mf(spec):
    del spec["inputs"][1]["mfs"]["PS"]


def _non_monotone_input(spec):
    spec["inputs"][0]["mfs"]["NS"]["params"] = [-0.3, -0.6, 0.0]


def _non_monotone_output(spec):
    spec["output"]["mfs"]["PB"]["params"] = [0.6, 0.3, 1.0, 1.0]


def _short_row(spec):
    spec["rules"]["PB"] = ["ZE", "PS", "PB", "PB"]


def _table_as_short_list(spec):
    spec["rules"] = [spec["rules"][label] for label in ("NB", "NS", "ZE", "PS")]


def _scalar_row(spec):
    spec["rules"]["NB"] = "NB"


def _nested_too_deep(spec):
    spec["rules"]["ZE"][0] = ["NB", "NB"]


def _wrong_param_count(spec):
    spec["inputs"][1]["mfs"]["ZE"]["params"] = [-0.3, 0.0, 0.0, 0.3]


def _unknown_shape(spec):
    spec["output"]["mfs"]["ZE"]["shape"] = "gaussian"


def _off_grid_breakpoint(spec):
    spec["inputs"][0]["mfs"]["NS"]["params"] = [-0.6, -0.305, 0.0]


def _outside_universe(spec):
    spec["output"]["mfs"]["PB"]["params"] = [0.3, 0.6, 1.0, 1.2]


def _missing_resolution(spec):
    del spec["resolution"]


def _unknown_top_key(spec):
    spec["rule_table"] = spec["rules"]


def _label_read_as_boolean(spec):
    spec["output"]["labels"][2] = True


def _fractional_resolution(spec):
    spec["resolution"] = 200.5


BAD_SPECS = {
    "missing-row": (_drop_row, r"missing entry for e='NS'"),
    "missing-cell-null": (_null_cell, r"e=ZE\]\[de=ZE\]: missing entry"),
    "missing-cell-in-mapping-row": (_row_as_incomplete_mapping, r"missing entry for de='PB'"),
    "unknown-output-label": (_unknown_output_label, r"unknown label 'XX'"),
    "unknown-row-label": (_unknown_row_label, r"unknown label 'QQ' for input 'e'"),
    "unknown-mf-label": (_unknown_mf_label, r"mfs: unknown label 'ZZ'"),
    "missing-mf": (_missing_mf, r"'de'.*missing membership function for label 'PS'"),
    "non-monotone-input-mf": (_non_monotone_input, r"'e'.*'NS'.*monotone"),
    "non-monotone-output-mf": (_non_monotone_output, r"output.*'PB'.*monotone"),
    "short-row": (_short_row, r"rules\[e=PB\]: wrong table shape: expected 5 entries"),
    "too-few-rows": (_table_as_short_list, r"rules: wrong table shape: expected 5 .* got 4"),
    "row-not-a-list": (_scalar_row, r"rules\[e=NB\]: wrong table shape"),
    "cell-not-a-label": (_nested_too_deep, r"rules\[e=ZE\]\[de=NB\]: wrong table shape"),
    "wrong-param-count": (_wrong_param_count, r"'ZE'.*triangle takes 3 params"),
    "unknown-shape": (_unknown_shape, r"'ZE'.*unknown shape 'gaussian'"),
    "off-grid-breakpoint": (_off_grid_breakpoint, r"'NS'.*breakpoint -0.305"),
    "outside-universe": (_outside_universe, r"'PB'.*leave the universe"),
    "missing-key": (_missing_resolution, r"missing key\(s\) \['resolution'\]"),
    "unknown-key": (_unknown_top_key, r"unknown key\(s\) \['rule_table'\]"),
    "label-read-as-boolean": (_label_read_as_boolean, r"label True must be a non-empty string"),
    "fractional-resolution": (_fractional_resolution, r"resolution must be an integer"),
}


@pytest.mark.parametrize(
    ("mutate", "message"), list(BAD_SPECS.values()), ids=list(BAD_SPECS)
)
def test_bad_rule_file_raises_value_error_naming_the_problem(tmp_path, mutate, message):
    spec = raw_spec("fpd_3sps")
    mutate(spec)
    path = write_spec(spec, tmp_path / "bad.yaml")
    with pytest.raises(ValueError, match=message):
        load_rule_base(path)


def test_rule_file_that_is_not_a_mapping_raises(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(ValueError, match="expected a mapping"):
        load_rule_base(path)


@pytest.mark.parametrize(
    "shape", [(2,), (4, 3), (1, 2, 1)], ids=["1-d", "three-columns", "3-d"]
)
def test_evaluate_rejects_wrong_input_shape(shape):
    rb = rule_base("fpd_3sps")
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        evaluate(rb.compiled, np.zeros(shape))


# ---------------------------------------------------------------------------------------
# Editing a rule is editing data
# ---------------------------------------------------------------------------------------


EDITS = {
    "fpd-ZE-ZE-to-PB": (
        "fpd_3sps",
        "  ZE: [NB, NS, ZE, PS, PB]",
        "  ZE: [NB, NS, PB, PS, PB]",
        [0.0, 0.0],  # only the edited rule fires
        [0.1, 0.05],  # the edited rule fires partly
        [0.8, -0.8],  # the edited rule does not fire
        ("ZE", "ZE"),
        "PB",
    ),
    "fsmc-PM-to-PB": (
        "fsmc_3sps",
        "  PM: NM",
        "  PM: PB",
        [0.5],
        [0.4],
        [-0.5],
        ("PM",),
        "PB",
    ),
}


@pytest.mark.parametrize(
    ("name", "old", "new", "core", "partial", "elsewhere", "cell", "label"),
    list(EDITS.values()),
    ids=list(EDITS),
)
def test_editing_a_rule_in_the_yaml_changes_the_output_there(
    tmp_path, name, old, new, core, partial, elsewhere, cell, label
):
    text = (RULES_DIR / f"{name}.yaml").read_text(encoding="utf-8")
    assert text.count(old) == 1
    edited_path = tmp_path / f"{name}.yaml"
    edited_path.write_text(text.replace(old, new), encoding="utf-8")
    original, edited = rule_base(name), load_rule_base(edited_path)
    assert edited.consequent(*cell) == label
    changed = [i for i, (a, b) in enumerate(zip(original.rules, edited.rules)) if a != b]
    assert len(changed) == 1

    before = original.evaluate([core, partial, elsewhere])
    after = edited.evaluate([core, partial, elsewhere])
    assert after[0] == pytest.approx(set_centroid(edited, label), abs=1e-12)
    assert after[1] > before[1] + 1e-3
    assert after[2] == before[2]


# ---------------------------------------------------------------------------------------
# Round trip and report figure
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES, ids=NAMES)
def test_to_dict_round_trips_through_yaml(name):
    rb = rule_base(name)
    again = RuleBase.from_dict(yaml.safe_load(yaml.safe_dump(rb.to_dict())))
    assert again.rules == rb.rules
    assert again.inputs == rb.inputs and again.output == rb.output
    points = probe_points(rb, n=100, seed=4)
    np.testing.assert_array_equal(again.evaluate(points), rb.evaluate(points))


def test_rule_base_composed_by_hydra_equals_the_file():
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(RULES_DIR.parents[1]), version_base="1.3"):
        cfg = compose(config_name=None, overrides=["+ctrl/rules=fpd_6pus"])
    assert RuleBase.from_dict(cfg.ctrl.rules) == rule_base("fpd_6pus")


def test_compiled_arrays_are_built_once_and_read_only():
    rb = rule_base("fpd_3sps")
    assert rb.compiled is rb.compiled
    assert all(not array.flags.writeable for array in rb.compiled)
    assert rb.compiled.rule_sets.shape == (25, 2)
    assert rb.compiled.output_corners.shape == (5, 4)
    assert rb.compiled.universe.shape == (201,)


@pytest.mark.parametrize(
    ("name", "n_axes"),
    [("fpd_3sps", 2), ("fpd_6pus", 2), ("fsmc_3sps", 1), ("fsmc_6pus", 1)],
    ids=NAMES,
)
def test_plot_rule_base_returns_a_figure(name, n_axes):
    from matplotlib.figure import Figure

    fig = plot_rule_base(rule_base(name), points=41)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == n_axes  # a surface has its colour bar
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    assert buffer.getvalue()[:4] == b"\x89PNG"


def test_plot_rule_base_rejects_three_inputs():
    spec = gap_spec(2)
    spec["inputs"].append(dict(spec["inputs"][0], name="x2"))
    spec["rules"] = {"N": {"N": ["P", "P"], "P": ["P", "N"]}, "P": [["N", "N"], ["N", "N"]]}
    rb = RuleBase.from_dict(spec)
    with pytest.raises(ValueError, match="1 or 2 inputs"):
        plot_rule_base(rb)


def test_firing_strengths_shape_and_module_function():
    rb = rule_base("fpd_3sps")
    strengths = firing_strengths(rb.compiled, [[0.0, 0.0], [0.15, -0.45]])
    assert strengths.shape == (2, 25)
    # (0.15, -0.45): e is ZE and PS by halves, de is NB and NS by halves.
    assert np.count_nonzero(strengths[1]) == 4
    assert strengths[1].max() == pytest.approx(0.5)
