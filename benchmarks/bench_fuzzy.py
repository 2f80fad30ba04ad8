"""Time the fast Mamdani engine against scikit-fuzzy on the F-PD rule base.

Run from the repository root::

    python -m benchmarks.bench_fuzzy [--rules conf/ctrl/rules/fpd_3sps.yaml] [--repeats 5]

Prints one markdown table: the machine, then microseconds per inference (median of the
repeats) for scikit-fuzzy's ``ControlSystemSimulation.compute()`` with new inputs, the
compiled single-point kernel (inside a numba loop, and called from Python), and the batch
``evaluate`` per point for n = 10,000 and n = 3, with each one's speed-up over
scikit-fuzzy measured in the same run. scikit-fuzzy is the reference here and in the
tests only; ``lt`` never uses it.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np
import skfuzzy as fuzz
from numba import njit
from skfuzzy import control as ctrl

from lt.control.fuzzy import RuleBase, evaluate_one, load_rule_base

DEFAULT_RULES = Path(__file__).resolve().parents[1] / "conf" / "ctrl" / "rules" / "fpd_3sps.yaml"


def skfuzzy_simulation(rb: RuleBase):
    """The rule base rebuilt in skfuzzy.control: (simulation, antecedents, consequent)."""
    universe = rb.universe

    def terms(variable, fuzzy_var):
        for mf in variable.mfs:
            make = fuzz.trimf if mf.shape == "triangle" else fuzz.trapmf
            fuzzy_var[mf.label] = make(universe, list(mf.params))
        return fuzzy_var

    antecedents = [terms(v, ctrl.Antecedent(universe, v.name)) for v in rb.inputs]
    consequent = terms(
        rb.output, ctrl.Consequent(universe, rb.output.name, defuzzify_method="centroid")
    )
    rules = []
    for cell, label in zip(np.ndindex(*rb.table_shape), rb.rules):
        condition = antecedents[0][rb.inputs[0].labels[cell[0]]]
        for antecedent, variable, k in zip(antecedents[1:], rb.inputs[1:], cell[1:]):
            condition = condition & antecedent[variable.labels[k]]
        rules.append(ctrl.Rule(condition, consequent[label]))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules)), antecedents, consequent


@njit(cache=True)
def _kernel_loop(compiled, points):
    total = 0.0
    for n in range(points.shape[0]):
        total += evaluate_one(compiled, points[n])
    return total


def median_us(run: Callable[[], None], inferences: int, repeats: int) -> float:
    """Median over ``repeats`` of the wall time of ``run()`` per inference, in us."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append((time.perf_counter() - start) / inferences * 1e6)
    return statistics.median(times)


def measure(rb: RuleBase, repeats: int, seed: int = 0) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    compiled = rb.compiled
    big = rng.uniform(-1.0, 1.0, size=(10_000, rb.n_inputs))
    small = np.ascontiguousarray(big[:3])
    n_sk = 20
    sk_points = rng.uniform(-1.0, 1.0, size=(repeats * n_sk, rb.n_inputs))
    simulation, antecedents, consequent = skfuzzy_simulation(rb)

    # Compile (or load from the numba cache) before timing anything.
    rb.evaluate(small)
    _kernel_loop(compiled, small)

    batches = iter(np.split(sk_points, repeats))

    def skfuzzy_new_inputs():
        # Fresh points every repeat: skfuzzy's cache only helps repeated inputs.
        for point in next(batches):
            for antecedent, value in zip(antecedents, point):
                simulation.input[antecedent.label] = float(value)
            simulation.compute()
            simulation.output[consequent.label]

    def kernel_from_python():
        for n in range(big.shape[0]):
            evaluate_one(compiled, big[n])

    def small_batches():
        for _ in range(2_000):
            rb.evaluate(small)

    return {
        "skfuzzy": median_us(skfuzzy_new_inputs, n_sk, repeats),
        "kernel_loop": median_us(lambda: _kernel_loop(compiled, big), big.shape[0], repeats),
        "kernel_python": median_us(kernel_from_python, big.shape[0], repeats),
        "batch_10000": median_us(lambda: rb.evaluate(big), big.shape[0], repeats),
        "batch_3": median_us(small_batches, 2_000 * small.shape[0], repeats),
    }


def table(rb: RuleBase, timings: dict[str, float], repeats: int) -> str:
    reference = timings["skfuzzy"]
    rows = [
        ("platform", platform.platform(), ""),
        ("processor", platform.processor() or platform.machine(), ""),
        ("CPU count", str(os.cpu_count()), ""),
        ("python / numpy / numba / scikit-fuzzy",
         f"{platform.python_version()} / {np.__version__} / {numba.__version__} / {fuzz.__version__}", ""),
        ("rule base", f"{rb.name}: {len(rb.rules)} rules, resolution {rb.resolution}", ""),
        ("timing", f"median of {repeats} repeats, us per inference", "speed-up vs skfuzzy"),
    ]
    labels = {
        "skfuzzy": "skfuzzy ControlSystemSimulation.compute(), new inputs",
        "kernel_loop": "evaluate_one, numba kernel inside a numba loop",
        "kernel_python": "evaluate_one, called from Python per point",
        "batch_10000": "evaluate, batch n=10,000, per point",
        "batch_3": "evaluate, batch n=3, per point",
    }
    for key, label in labels.items():
        us = timings[key]
        rows.append((label, f"{us:.3g}" if us < 100 else f"{us:,.0f}", f"{reference / us:,.0f}x"))
    lines = ["| item | value | speed-up vs skfuzzy |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rules", type=Path, default=DEFAULT_RULES, help="rule base YAML")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the median is reported")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be at least 1, got {args.repeats}")
    rb = load_rule_base(args.rules)
    print(table(rb, measure(rb, args.repeats), args.repeats))


if __name__ == "__main__":
    main()
