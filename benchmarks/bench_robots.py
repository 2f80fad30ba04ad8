"""Speed and accuracy of the robot models: inverse kinematics, forward kinematics and
forward dynamics, for every registered robot. Prints one Markdown table.

    python benchmarks/bench_robots.py [--repeats 5] [--robots 3sps,6pus]

Each time is the median of ``--repeats`` runs, measured after a warm-up call (so numba
compilation is excluded). References are measured in the same run: a NumPy einsum
inverse kinematics, and SciPy's ``optimize.root`` (MINPACK hybrd) for forward kinematics.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import root

import lt.robots
from lt.robots import kernels
from common import machine, median_time


def per_call_us(fn, calls: int, repeats: int) -> float:
    def loop():
        for _ in range(calls):
            fn()

    return median_time(loop, repeats) / calls * 1e6


def fk_stats(robot, x, q, **kwargs) -> dict:
    res = robot.solve_forward_kinematics(q, **kwargs)
    right = res.converged & (np.abs(res.x - x).max(axis=-1) < 1e-8)
    return {
        "success": right.mean(),
        "converged": res.converged.mean(),
        "median_it": np.median(res.iterations),
        "max_it": res.iterations.max(),
        "max_residual": res.residual[res.converged].max() if res.converged.any() else np.nan,
    }


def scipy_fk(robot, q, x0):
    sol = root(lambda x: robot.inverse_kinematics(x) - q, x0, jac=robot.jacobian, method="hybr", tol=1e-13)
    return sol.x


def bench(robot, repeats: int) -> list[tuple[str, str, str, str]]:
    rows = []
    name = robot.params.name
    n_ik = 1_000_000
    x_big = np.ascontiguousarray(np.tile(robot.sample_workspace(1000, seed=1), (n_ik // 1000, 1)))
    t_ik = median_time(lambda: robot.inverse_kinematics(x_big), repeats)
    ref = "—"
    if hasattr(robot, "leg_vectors"):
        t_ref = median_time(lambda: np.linalg.norm(robot.leg_vectors(x_big)[1], axis=-1), repeats)
        ref = f"NumPy einsum: {n_ik / t_ref:.3g} poses/s ({t_ref / t_ik:.1f}x slower)"
    rows.append((name, "IK, vectorised (1e6 poses)", f"{n_ik / t_ik:.3g} poses/s", ref))

    for label, n, seed in (("validation set", 100, 42), ("workspace", 10_000, 7)):
        x = robot.sample_workspace(n, seed=seed)
        q = robot.inverse_kinematics(x)
        warm = fk_stats(robot, x, q, branch=robot.branch_of(x))
        blind = fk_stats(robot, x, q)
        cold = fk_stats(robot, x, q, guess=robot.home_pose)
        for tag, s in (("warm start, branch known", warm), ("warm start, branch unknown", blind),
                       ("cold start from home", cold)):
            rows.append((
                name,
                f"FK {label} ({n} poses), {tag}",
                f"success {100 * s['success']:.2f} %, NR iterations median {s['median_it']:.0f} / max {s['max_it']}",
                f"max residual {s['max_residual']:.1e} m",
            ))

    x = robot.sample_workspace(200, seed=3)
    q = robot.inverse_kinematics(x)
    br = robot.branch_of(x)
    k = iter(range(10**9))

    def one_warm():
        i = next(k) % len(q)
        robot.solve_forward_kinematics(q[i], branch=br[i])

    def one_prev():
        i = next(k) % len(q)
        robot.solve_forward_kinematics(q[i], guess=x[i] + 0.01)

    def one_scipy():
        i = next(k) % len(q)
        scipy_fk(robot, q[i], robot.warm_start.predict(q[i][None], br[i])[0])

    t_warm = per_call_us(one_warm, 200, repeats)
    t_scipy = per_call_us(one_scipy, 200, repeats)
    rows.append((name, "FK one solve, warm start (network + NR)", f"{t_warm:.1f} µs",
                 f"scipy.optimize.root from the same start: {t_scipy:.0f} µs ({t_scipy / t_warm:.1f}x slower)"))
    rows.append((name, "FK one solve from the previous pose (+0.01 rad)", f"{per_call_us(one_prev, 200, repeats):.1f} µs", ""))

    xd = np.full(robot.n_dof, 0.3)
    tau = np.ones(robot.n_act)
    x0 = x[0]
    t_fd = per_call_us(lambda: robot.forward_dynamics(x0, xd, tau), 2000, repeats)
    model = robot.model
    t_kernel = per_call_us(lambda: kernels.dynamics_one(model, x0, xd), 2000, repeats)
    X = np.ascontiguousarray(np.tile(x, (50, 1)))
    Xd = np.full_like(X, 0.3)
    T = np.ones((X.shape[0], robot.n_act))
    t_batch = median_time(lambda: robot.forward_dynamics(X, Xd, T), repeats) / X.shape[0] * 1e6
    model = getattr(robot.params, "dynamics", "lagrange")
    rows.append((name, f"forward_dynamics ({model}), one call", f"{t_fd:.1f} µs",
                 f"compiled kernel alone {t_kernel:.2f} µs (M, h, J) from Python; batch of {X.shape[0]}: {t_batch:.2f} µs/pose"))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--robots", default=",".join(sorted(lt.robots.KINDS)))
    args = parser.parse_args()
    rows = []
    for name in args.robots.split(","):
        rows += bench(lt.robots.make(name), args.repeats)
    print(f"Machine: {machine()}. Median of {args.repeats} runs.\n")
    print("| robot | measurement | result | reference / detail |")
    print("|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
