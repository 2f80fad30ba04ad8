"""Microseconds per controller call, for every scheme on each robot. Prints one table.

    python benchmarks/bench_control.py [--repeats 5]

Three costs per scheme: the compiled law alone called from compiled code (what the
simulation loop pays), the law plus the actuator stage tau = J^-T u from compiled code,
and the Python ``Controller.__call__`` (which also computes the model for SMC, F-SMC and
CTC). The fuzzy engine's speed against scikit-fuzzy is in ``bench_fuzzy.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np
from numba import njit

import lt.control
import lt.robots
from lt.control.laws import actuator_stage, control_law
from lt.robots import kernels


@njit(cache=True)
def _law_loop(n, scheme, p, state, rules, x, xd, xr, kind, geom, mass, needs_model, limit, with_stage):
    acc = 0.0
    d = x.shape[0]
    M = np.zeros((d, d))
    h = np.zeros(d)
    z = np.zeros(d)
    for k in range(n):
        xk = x + 1e-6 * (k % 7)
        if needs_model:
            M, h, J = kernels.dynamics(kind, xk, xd, geom, mass)
        u = control_law(scheme, p, state, rules, 1e-3, k * 1e-3, xk, xd, xr, z, z, M, h)
        if with_stage:
            J = kernels.system(kind, xk, z, geom)[1]
            tau, clipped, cond = actuator_stage(J, u, limit, 1e4)
            acc += tau[0]
        acc += u[0]
    return acc


def median_us(fn, calls, repeats):
    fn(10)
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn(calls)
        out.append((time.perf_counter() - start) / calls * 1e6)
    return statistics.median(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    print(f"Machine: {platform.system()} {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}. Median of {args.repeats} runs.\n")
    print("| robot | scheme | law, compiled (µs) | law + model + tau = J^-T u, compiled (µs) | Controller.__call__ from Python (µs) |")
    print("|---|---|---|---|---|")
    for name in sorted(lt.robots.KINDS):
        robot = lt.robots.make(name)
        x = robot.home_pose + 0.01
        xd = np.full(robot.n_dof, 0.05)
        xr = x + 0.02
        z = np.zeros(robot.n_dof)
        for scheme in lt.control.available():
            c = lt.control.make(scheme, robot)

            def law(n, stage, c=c):
                return _law_loop(n, c.scheme_id, c.params, c.state, c.rules, x, xd, xr, robot.kind_id, robot.geom,
                                 robot.mass, c.needs_model and stage, c.force_limit, stage)

            law_only = median_us(lambda n: law(n, False), 100_000, args.repeats)
            full = median_us(lambda n: law(n, True), 100_000, args.repeats)
            k = iter(range(10**9))
            py = median_us(lambda n: [c(next(k) * 1e-3, x, xd, xr, z, z) for _ in range(n)], 2000, args.repeats)
            print(f"| {name} | {scheme} | {law_only:.2f} | {full:.2f} | {py:.1f} |")


if __name__ == "__main__":
    main()
