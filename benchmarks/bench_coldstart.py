"""A new user's first minutes: install, first result, first sweep, from empty caches.

    python benchmarks/bench_coldstart.py [--repeats 1]

Every cache lt keeps lives under ``$LT_CACHE_DIR`` (compiled kernels, the FK warm-start
networks, the welding arm's SMR paths); each measurement below starts from an empty one.

1. Install to first result: a fresh venv (it sees this environment's packages through
   a ``.pth`` file, so no download is timed), ``pip install --no-deps .``, then the
   README's ``lt-run`` (the default experiment, 20 s simulated), from an empty cache.
   The same first run pinned to one core (``taskset``) compiles its loop serially: the
   reference for the two-core compile (``lt.sim.ahead``).
2. The same ``lt-run`` again, warm: the reference the cold start is compared with.
3. A cold 4-run sweep on 2 workers (``robot=3sps,6pus ctrl=pid,smc``): lt's sweeper
   compiles each robot x controller once, in the workers, before launching.
4. The compile time of each robot x controller specialisation alone, each in a fresh
   process from an empty cache (so shared kernels are counted in each).

Prints Markdown tables with the machine line; medians of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
import venv
from pathlib import Path

from common import machine

REPO = Path(__file__).resolve().parent.parent
COMBOS = [("3sps", "pid"), ("3sps", "smc"), ("3sps", "fpd"), ("3sps", "fsmc"), ("3sps", "ctc"),
          ("6pus", "pid"), ("6pus", "smc"), ("6pus", "fpd"), ("6pus", "fsmc"), ("6pus", "ctc")]


def timed(cmd, env, cwd) -> tuple[float, subprocess.CompletedProcess]:
    start = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{proc.stderr[-3000:]}")
    return time.perf_counter() - start, proc


def fresh_venv(folder: Path) -> Path:
    venv.create(folder, with_pip=False)
    py = folder / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    Path(site, "outer_environment.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return py


def rows_of(results: Path) -> list[dict]:
    import pandas as pd

    frame = pd.read_parquet(results / "runs")
    return frame[["robot", "ctrl", "status", "compile_s", "wall_time_s", "rtf", "total_time_s"]].to_dict("records")


def cold_start(work: Path) -> dict:
    cache = work / "cache"
    env = {**os.environ, "LT_CACHE_DIR": str(cache)}
    env.pop("PYTHONPATH", None)
    py = fresh_venv(work / "venv")
    t_install, _ = timed([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", str(REPO)],
                         env, work)
    lt_run = str(py.parent / "lt-run")
    t_first, _ = timed([lt_run, f"results_dir={work / 'first'}"], env, work)
    first = rows_of(work / "first")[0]
    t_one_core = float("nan")
    if shutil.which("taskset"):  # the same first run with one core: the loop compiles serially
        shutil.rmtree(cache)
        t_one_core, _ = timed(["taskset", "-c", "0", lt_run, f"results_dir={work / 'one_core'}"], env, work)
    t_warm, _ = timed([lt_run, f"results_dir={work / 'warm'}"], env, work)
    shutil.rmtree(cache)
    t_sweep, proc = timed([lt_run, "-m", "robot=3sps,6pus", "ctrl=pid,smc", f"results_dir={work / 'sweep'}",
                           "hydra.launcher.n_jobs=2"], env, work)
    sweep = rows_of(work / "sweep")
    return {"install": t_install, "first": t_first, "first_row": first, "one_core": t_one_core, "warm": t_warm,
            "sweep": t_sweep,
            "sweep_rows": sweep}


def compile_alone(work: Path, robot: str, ctrl: str) -> float:
    cache = work / f"cache_{robot}_{ctrl}"
    env = {**os.environ, "LT_CACHE_DIR": str(cache), "PYTHONPATH": str(REPO)}
    code = ("import json, sys; from lt.config import compose; from lt.stages.run import job_config, _compile_one; "
            f"print(_compile_one(job_config(compose(['robot={robot}', 'ctrl={ctrl}', 'results_dir=x'])), 5))")
    _, proc = timed([sys.executable, "-c", code], env, work)
    shutil.rmtree(cache, ignore_errors=True)
    return float(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--skip-kernels", action="store_true", help="skip table 2 (one process per combination)")
    args = ap.parse_args()
    print(machine())
    runs = []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory(prefix="lt-cold-") as tmp:
            runs.append(cold_start(Path(tmp)))
    med = {k: statistics.median(r[k] for r in runs) for k in ("install", "first", "one_core", "warm", "sweep")}
    first = runs[-1]["first_row"]
    print(f"\n| step (empty caches, median of {args.repeats}) | wall (s) |")
    print("|---|---|")
    print(f"| `pip install --no-deps .` into a fresh venv | {med['install']:.1f} |")
    print(f"| first `lt-run` (the default: 3sps pid regulation_scaled, 20 s simulated) | {med['first']:.1f} |")
    print(f"| install to first result | {med['install'] + med['first']:.1f} |")
    print(f"| the first `lt-run` on one core (`taskset -c 0`: the loop compiles serially) | {med['one_core']:.1f} |")
    print(f"| two-core/one-core ratio of the first `lt-run` | {med['first'] / med['one_core']:.2f} |")
    print(f"| the same `lt-run`, warm caches (reference) | {med['warm']:.1f} |")
    print(f"| cold/warm ratio of `lt-run` | {med['first'] / med['warm']:.2f} |")
    print(f"| cold 4-run sweep, 2 workers (robot=3sps,6pus ctrl=pid,smc) | {med['sweep']:.1f} |")
    print(f"\nFirst run's row: compile_s {first['compile_s']:.1f}, wall_time_s {first['wall_time_s']:.3f}, "
          f"rtf {first['rtf']:.0f}, total_time_s {first['total_time_s']:.1f}")
    print("\n| sweep run | status | compile_s in the job | rtf |")
    print("|---|---|---|---|")
    for row in runs[-1]["sweep_rows"]:
        print(f"| {row['robot']} {row['ctrl']} | {row['status']} | {row['compile_s']:.2f} | {row['rtf']:.0f} |")
    if args.skip_kernels:
        return
    print("\n| specialisation (robot x ctrl), alone from an empty cache | compile (s) |")
    print("|---|---|")
    with tempfile.TemporaryDirectory(prefix="lt-kernels-") as tmp:
        for robot, ctrl in COMBOS:
            print(f"| {robot} {ctrl} | {compile_alone(Path(tmp), robot, ctrl):.1f} |", flush=True)


if __name__ == "__main__":
    main()
