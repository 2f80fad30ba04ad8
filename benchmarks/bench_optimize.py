"""The GA of ``lt-optimize`` against SciPy's differential evolution on the same objective.

    python benchmarks/bench_optimize.py [--robot 3sps] [--seeds 0,1,2] [--population 32 --generations 30]

Both optimisers maximise the stage's objective (normalised workspace volume minus the
weighted distance from the desired parameters, ``lt.optimize.objective``) with the settings
of ``conf/optimize/<robot>.yaml``, on the same workspace grid, with the same joblib
evaluation (``n_jobs`` workers), the same population size, the desired design in the
initial population, and the same budget of evaluations: the GA spends
P + G (P - elitism); DE gets the largest ``maxiter`` with P (maxiter + 1) within that,
no polishing (it would spend extra evaluations) and ``tol = 0`` so it does not stop
early. Each row is the median over the seeds; "volume (report grid)" re-scans the
best design on the finer report grid. Prints one Markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
from scipy.optimize import differential_evolution
from scipy.stats import qmc

from lt.config import load_group_yaml
from lt.optimize import Objective, OptimizeSettings, evaluate_batch
from lt.optimize.ga import run_ga
from common import machine


class Counted:
    """The batch fitness both optimisers see, counting the designs it evaluates."""

    def __init__(self, objective: Objective, n_jobs: int):
        self.objective, self.n_jobs = objective, n_jobs
        self.calls, self.evaluations = 0, {}

    def __call__(self, X: np.ndarray) -> np.ndarray:
        self.calls += X.shape[0]
        out = evaluate_batch(self.objective, X, self.n_jobs)
        for x, ev in zip(X, out):
            self.evaluations[x.tobytes()] = ev
        return np.array([ev.fitness for ev in out])


def run_ga_once(settings: OptimizeSettings, objective: Objective, seed: int):
    fit = Counted(objective, settings.n_jobs)
    cfg = dataclasses.replace(settings.ga, seed=seed)
    started = time.perf_counter()
    result = run_ga(fit, settings.space.bounds, cfg, initial=settings.space.desired[None])
    wall = time.perf_counter() - started
    return result.best_x, fit.evaluations[result.best_x.tobytes()], fit.calls, wall


def run_de_once(settings: OptimizeSettings, objective: Objective, seed: int, budget: int):
    space, n = settings.space, settings.ga.population
    fit = Counted(objective, settings.n_jobs)
    bounds = space.bounds
    init = qmc.scale(qmc.LatinHypercube(d=bounds.dim, rng=np.random.default_rng(seed)).random(n),
                     bounds.lower, bounds.upper)
    init[0] = space.desired
    maxiter = max(budget // n - 1, 0)
    started = time.perf_counter()
    res = differential_evolution(
        lambda X: -fit(np.ascontiguousarray(np.atleast_2d(X.T))), list(zip(bounds.lower, bounds.upper)),
        maxiter=maxiter, init=init, tol=0.0, atol=0.0, polish=False, vectorized=True, updating="deferred",
        rng=np.random.default_rng(seed),
    )
    wall = time.perf_counter() - started
    best = fit.evaluations.get(np.asarray(res.x, float).tobytes()) or objective(res.x)
    return np.asarray(res.x), best, fit.calls, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="3sps", help="an option of conf/optimize/")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--population", type=int)
    ap.add_argument("--generations", type=int)
    args = ap.parse_args()
    raw = load_group_yaml("optimize", args.robot)
    if args.population:
        raw["population"] = args.population
    if args.generations is not None:
        raw["generations"] = args.generations
    settings = OptimizeSettings.from_config(raw)
    space = settings.space
    conventional = space.build(space.preset_values())
    reference = conventional.workspace(n=settings.grid).volume
    objective = Objective(space, settings.grid, reference, settings.penalty)
    fine0 = conventional.workspace(n=settings.report_grid)
    budget = settings.ga.n_evaluations
    seeds = [int(s) for s in args.seeds.split(",")]
    # Spawn the workers (and load the compiled kernels in them) before timing anything.
    evaluate_batch(objective, np.tile(space.desired, (2 * settings.n_jobs, 1)), settings.n_jobs)

    runners = {"GA (lt.optimize)": lambda s: run_ga_once(settings, objective, s),
               "DE (scipy best1bin)": lambda s: run_de_once(settings, objective, s, budget)}
    # Interleaved, so that load from other processes on a shared machine hits both alike.
    runs: dict[str, list] = {name: [] for name in runners}
    for seed in seeds:
        for name, runner in runners.items():
            runs[name].append(runner(seed))
    rows = {}
    for name, done in runs.items():
        fits = [ev.fitness for _, ev, _, _ in done]
        fine = [space.build(x).workspace(n=settings.report_grid).volume if ev.status == "ok" else 0.0
                for x, ev, _, _ in done]
        rows[name] = {
            "fitness": statistics.median(fits),
            "fitness range": (min(fits), max(fits)),
            "ratio": statistics.median(ev.volume_ratio for _, ev, _, _ in done),
            "distance": statistics.median(ev.distance for _, ev, _, _ in done),
            "fine": statistics.median(fine),
            "evals": statistics.median(c for _, _, c, _ in done),
            "wall": statistics.median(w for _, _, _, w in done),
            "x": done[int(np.argsort(fits)[len(done) // 2])][0],
        }

    unit = fine0.volume_unit
    print(f"## GA vs differential evolution: {args.robot}\n")
    print(f"Machine: {machine()}; {settings.n_jobs} joblib workers.\n")
    print(f"Objective: V/V_0 - weighted distance, {settings.grid}-point grid; V_0 = {reference:.4g} {unit} "
          f"(conventional, {settings.grid}-point grid), {fine0.volume:.4g} {unit} on the "
          f"{settings.report_grid}-point report grid. Population {settings.ga.population}, GA budget {budget} "
          f"evaluations; median over seeds {seeds}.\n")
    names = ", ".join(space.names)
    print(f"| optimiser | best fitness (median) | fitness min..max | V/V_0 | distance | "
          f"volume, report grid ({unit}) | evaluations | wall time (s) | median design ({names}) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        lo, hi = r["fitness range"]
        design = ", ".join(f"{v:.4g}" for v in r["x"])
        print(f"| {name} | {r['fitness']:.4f} | {lo:.4f}..{hi:.4f} | {r['ratio']:.3f} | {r['distance']:.3f} | "
              f"{r['fine']:.4g} | {r['evals']:.0f} | {r['wall']:.1f} | {design} |")
    ga, de = rows.values()

    def verdict(a, b, rel=0.01):
        if abs(a - b) <= rel * max(abs(a), abs(b)):
            return f"tie (within {rel:.1%})"
        return "GA" if a > b else "DE"

    print(f"\nAt the same budget: larger workspace (report grid, median): {verdict(ga['fine'], de['fine'])}; "
          f"higher objective (median): {verdict(ga['fitness'], de['fitness'], rel=0.002)}.")

if __name__ == "__main__":
    main()
