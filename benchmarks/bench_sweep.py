"""Closed-loop speed and sweep throughput. Prints one Markdown table.

    python benchmarks/bench_sweep.py [--repeats 3] [--skip-sweep | --sweep-only [--sweep-repeats 1]]

1. The real-time factor of every robot x controller closed loop, 20 s at 1 kHz (RK4
   plant, FK measurement), compiled (``lt.sim.simulate``), against the same loop written
   in Python (``lt.control`` + a Python RK4 + ``robot.forward_dynamics``) measured on 1 s
   in the same run. Medians of ``--repeats`` runs after a warm-up.
2. The cost of realistic sensing: the same compiled loops with ``sensing: realistic``
   (encoder counts and noise, rates from the observer) and ``sensing: ideal``, alternated
   run by run, and their ratio (``--sensing-only`` prints this table alone).
3. ``lt-run experiment=paper`` into a fresh results directory on 2 joblib workers and
   on 1, alternated, after one untimed sweep that compiles what a new version of the
   code has not compiled yet, and the speed-up. Each sweep takes minutes: ``--sweep-repeats``
   (default ``--repeats``) sets how many of each, ``--sweep-only`` prints this table alone.
   Its reference is the machine's own ceiling, measured beside every pair of sweeps: the
   speed-up of two processes over one on a pure-Python loop that shares nothing. On a VM
   whose two vCPUs are not two free cores, that ceiling is well below 2.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import lt.control
import lt.robots
from lt.config import load_group_yaml
from lt.sim import simulate
from lt.sim.sensing import sensor_from_config
from lt.tasks.references import make_reference
from common import machine, parallel_ceiling

REPO = Path(__file__).resolve().parent.parent
TASKS = {"3sps": "regulation_scaled", "6pus": "circle"}


def rk4_step(f, t, z, dt):
    """Classical RK4 of zdot = f(t, z) in plain Python."""
    k1 = f(t, z)
    k2 = f(t + dt / 2, z + dt / 2 * k1)
    k3 = f(t + dt / 2, z + dt / 2 * k2)
    k4 = f(t + dt, z + dt * k3)
    return z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def python_loop_rtf(robot, ctrl, ref, seconds: float = 1.0) -> float:
    """The same closed loop in plain Python (true-pose measurement), as the reference."""
    d = robot.n_dof
    z = np.concatenate([robot.home_pose, np.zeros(d)])
    dt = ctrl.sample_time
    ctrl.reset()
    n = int(round(seconds / dt))
    x_d, xd_d, xdd_d = ref.evaluate(np.arange(n) * dt)
    started = time.perf_counter()
    for k in range(n):
        u = ctrl(k * dt, z[:d], z[d:], x_d[k], xd_d[k], xdd_d[k])
        tau = ctrl.actuator_forces(z[:d], u).tau
        z = rk4_step(lambda _t, y: np.concatenate([y[d:], robot.forward_dynamics(y[:d], y[d:], tau)]), k * dt, z, dt)
    return seconds / (time.perf_counter() - started)


def cases():
    """(robot name, robot, controller, reference) of every robot x scheme on its task."""
    for name in ("3sps", "6pus"):
        robot = lt.robots.make(name)
        ref = make_reference(load_group_yaml("task", TASKS[name]), robot.pose_names)
        for scheme in lt.control.available():
            yield name, robot, lt.control.make(scheme, robot), ref


def closed_loop_rows(repeats: int) -> list[tuple]:
    rows = []
    for name, robot, ctrl, ref in cases():
        simulate(robot, ctrl, ref)
        results = [simulate(robot, ctrl, ref) for _ in range(repeats)]
        rtf = statistics.median(r.real_time_factor for r in results)
        wall = statistics.median(r.wall_time_s for r in results)
        py = python_loop_rtf(robot, ctrl, ref)
        rows.append((name, ctrl.scheme, TASKS[name], results[0].status, f"{rtf:.0f}", f"{wall * 1e3:.0f} ms",
                     f"{py:.1f}", f"{rtf / py:.0f}x"))
    return rows


def sensing_rows(repeats: int) -> list[tuple]:
    """RTF with realistic and with ideal sensing, alternated so that drift hits both alike."""
    realistic = sensor_from_config(load_group_yaml("sensing", "realistic"))
    ideal = sensor_from_config(load_group_yaml("sensing", "ideal"))
    rows = []
    for name, robot, ctrl, ref in cases():
        rtf = {"realistic": [], "ideal": []}
        for i in range(repeats + 1):
            for label, sensor in (("realistic", realistic), ("ideal", ideal)):
                result = simulate(robot, ctrl, ref, sensor=sensor, rng=np.random.default_rng(0))
                if i:  # the first round compiles
                    rtf[label].append(result.real_time_factor)
        real, perfect = statistics.median(rtf["realistic"]), statistics.median(rtf["ideal"])
        rows.append((name, ctrl.scheme, f"{real:.0f}", f"{perfect:.0f}", f"{real / perfect:.2f}"))
    return rows


def sweep_seconds(n_jobs: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        # This checkout's code, whatever version of lt is installed.
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
        subprocess.run(
            [sys.executable, str(REPO / "pipelines" / "run.py"), "experiment=paper", f"results_dir={tmp}/paper",
             f"hydra.launcher.n_jobs={n_jobs}"],
            check=True, cwd=tmp, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        return time.perf_counter() - started


def print_sensing(repeats: int) -> None:
    print("| robot | controller | RTF realistic sensing | RTF ideal sensing | realistic / ideal |")
    print("|---|---|---|---|---|")
    for row in sensing_rows(repeats):
        print("| " + " | ".join(row) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--sensing-only", action="store_true", help="only the realistic-against-ideal sensing table")
    parser.add_argument("--sweep-only", action="store_true", help="only the paper-grid sweep table")
    parser.add_argument("--sweep-repeats", type=int, default=None, help="sweeps of each size (default --repeats)")
    args = parser.parse_args()
    counted = f"{args.sweep_repeats or args.repeats} sweeps of each size" if args.sweep_only else f"{args.repeats} runs"
    print(f"Machine: {machine()}. Medians of {counted} after a warm-up.\n")
    if args.sensing_only:
        print_sensing(args.repeats)
        return
    if args.sweep_only:
        print_sweep(args.sweep_repeats or args.repeats)
        return
    print("| robot | controller | task | status | RTF compiled (20 s at 1 kHz) | wall | RTF Python loop | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for row in closed_loop_rows(args.repeats):
        print("| " + " | ".join(row) + " |")
    print()
    print_sensing(args.repeats)
    if not args.skip_sweep:
        print()
        print_sweep(args.sweep_repeats or args.repeats)


def print_sweep(repeats: int) -> None:
    """Table 3: the paper grid on 2 workers and on 1, alternated so that a drift in the
    machine's speed falls on both, and the machine's 2-process ceiling beside them."""
    two, one, ceiling = [], [], []
    # Untimed: the first sweep of a new version of the code compiles its kernels, which a
    # steady-state speed-up leaves out (bench_coldstart.py times a first run).
    sweep_seconds(2)
    for _ in range(repeats):
        ceiling.append(parallel_ceiling())
        two.append(sweep_seconds(2))
        one.append(sweep_seconds(1))
        ceiling.append(parallel_ceiling())
    two_s, one_s = statistics.median(two), statistics.median(one)
    c_one, c_two = statistics.median(c[0] for c in ceiling), statistics.median(c[1] for c in ceiling)
    print(f"| median of {repeats} | 2 workers | 1 worker | speed-up | x the machine's ceiling |")
    print("|---|---|---|---|---|")
    print(f"| lt-run experiment=paper (fresh results dir) | {two_s:.1f} s | {one_s:.1f} s | {one_s / two_s:.2f}x "
          f"| {(one_s / two_s) / (c_one / c_two):.2f} |")
    print(f"| reference: two pure-Python loops, 2 processes against 1 ({len(ceiling)} measurements) "
          f"| {c_two:.2f} s | {c_one:.2f} s | {c_one / c_two:.2f}x | 1.00 |")


if __name__ == "__main__":
    main()
