"""Microseconds per controller call, for every scheme on each robot. Prints one table.

    python benchmarks/bench_control.py [--repeats 5]

Three costs per scheme: the compiled law alone called from compiled code, the whole
controller step (``lt.control.step.controller_step``: hold, the model for SMC, F-SMC and
CTC, law, tau = J^-T u, clipping) from compiled code, what the simulation loop pays, and
the Python ``Controller.__call__``, which calls that step. The fuzzy engine's speed against scikit-fuzzy is in ``bench_fuzzy.py``.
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
from lt.control.laws import control_law
from lt.control.step import controller_step
from lt.robots import kernels


@njit(cache=True)
def _law_loop(n, ctrl, model, state, x, xd, xr):
    acc = 0.0
    d = x.shape[0]
    M = np.zeros((d, d))
    h = np.zeros(d)
    z = np.zeros(d)
    u = np.empty(d)
    work = state.work
    for k in range(n):
        xk = x + 1e-6 * (k % 7)
        control_law(ctrl.gains, state.memory, 1e-3, k * 1e-3, xk, xd, xr, z, z, M, h, work, u)
        acc += u[0]
    return acc


@njit(cache=True)
def _step_loop(n, ctrl, model, state, x, xd, xr):
    acc = 0.0
    z = np.zeros(x.shape[0])
    m = ctrl.force_limit.shape[0]
    for k in range(n):
        xk = x + 1e-6 * (k % 7)
        J = kernels.system(model, xk, np.zeros(m))[1]
        controller_step(ctrl, model, state, k * ctrl.sample_time, xk, xd, xr, z, z, J, z)
        acc += state.tau[0]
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
    print("| robot | scheme | law, compiled (µs) | controller step (hold, model, law, tau = J^-T u, clip), compiled (µs) | Controller.__call__ from Python (µs) |")
    print("|---|---|---|---|---|")
    for name in sorted(lt.robots.KINDS):
        robot = lt.robots.make(name)
        x = robot.home_pose + 0.01
        xd = np.full(robot.n_dof, 0.05)
        xr = x + 0.02
        z = np.zeros(robot.n_dof)
        for scheme in lt.control.available():
            c = lt.control.make(scheme, robot)

            def law(n, loop, c=c):
                c.reset()
                return loop(n, c.record, robot.model, c.state, x, xd, xr)

            law_only = median_us(lambda n: law(n, _law_loop), 100_000, args.repeats)
            full = median_us(lambda n: law(n, _step_loop), 100_000, args.repeats)
            c.reset()
            k = iter(range(10**9))
            py = median_us(lambda n: [c(next(k) * 1e-3, x, xd, xr, z, z) for _ in range(n)], 2000, args.repeats)
            print(f"| {name} | {scheme} | {law_only:.2f} | {full:.2f} | {py:.1f} |")


if __name__ == "__main__":
    main()
