"""This checkout against another one (e.g. an older commit), measured in the same run.

    git worktree add /tmp/lt_old <commit>     # or: git archive <commit> | tar -x -C /tmp/lt_old
    python benchmarks/bench_versions.py --other /tmp/lt_old [--repeats 3]

Prints two tables. Both checkouts run in subprocesses, alternated, through the public
API only (``lt.robots.make``, ``lt.control.make``, ``make_reference``, ``simulate``).

1. Compiling: a fresh process with empty numba caches (``NUMBA_CACHE_DIR`` and
   ``LT_CACHE_DIR`` point at a new folder; the trained FK warm starts are copied in)
   runs one short 3-SPS-1S PID experiment: import, first call (compiling) and total
   wall time. A second process on the same folder shows what loading from the cache costs.
2. Real-time factor of every robot x controller closed loop, 20 s at 1 kHz (the tasks
   of ``bench_sweep.py``), median of ``--repeats`` runs after a warm-up, in ``--rounds``
   alternations; each checkout uses its usual caches (``$LT_CACHE_DIR``, numba's). The
   physical-limit checks are off where a checkout has them, since older ones do not.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from common import machine

REPO = Path(__file__).resolve().parent.parent

FIRST_RUN = r"""
import json, sys, time
t0 = time.perf_counter()
import lt.control, lt.robots
from lt.config import load_group_yaml
from lt.sim import simulate
from lt.tasks.references import make_reference
t1 = time.perf_counter()
robot = lt.robots.make("3sps")
ctrl = lt.control.make("pid", robot)
ref = make_reference(dict(load_group_yaml("task", "regulation_scaled"), duration=0.5), robot.pose_names)
t2 = time.perf_counter()
simulate(robot, ctrl, ref)
t3 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_simulate": t3 - t2, "total": t3 - t0}))
"""

RTF = r"""
import dataclasses, json, statistics, sys
import lt.control, lt.robots
from lt.config import load_group_yaml
from lt.sim import SimSettings, simulate
from lt.tasks.references import make_reference
repeats = int(sys.argv[1])
# Like for like: a checkout whose loop can check the physical limits runs with them off.
settings = SimSettings(limits="ignore") if "limits" in {f.name for f in dataclasses.fields(SimSettings)} else SimSettings()
out = {}
for name, task in (("3sps", "regulation_scaled"), ("6pus", "circle")):
    robot = lt.robots.make(name)
    ref = make_reference(load_group_yaml("task", task), robot.pose_names)
    for scheme in ("pid", "smc", "fpd", "fsmc", "ctc"):
        ctrl = lt.control.make(scheme, robot)
        simulate(robot, ctrl, ref, settings=settings)
        runs = [simulate(robot, ctrl, ref, settings=settings) for _ in range(repeats)]
        out[f"{name} {scheme}"] = [statistics.median(r.real_time_factor for r in runs), runs[0].status]
print(json.dumps(out))
"""


def _run(checkout: Path, code: str, env: dict, *args) -> dict:
    proc = subprocess.run([sys.executable, "-c", code, *map(str, args)], cwd=checkout, env=env, capture_output=True,
                          text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{checkout}: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _env(checkout: Path, cache: Path) -> dict:
    return {**os.environ, "PYTHONPATH": str(checkout), "NUMBA_CACHE_DIR": str(cache / "numba_default"),
            "LT_CACHE_DIR": str(cache)}


def compile_rows(checkouts: dict, fk_cache: Path | None) -> list[tuple]:
    rows = []
    for label, checkout in checkouts.items():
        with tempfile.TemporaryDirectory() as tmp:
            cache = Path(tmp)
            if fk_cache is not None and fk_cache.is_dir():
                shutil.copytree(fk_cache, cache / "fk")
            cold = _run(checkout, FIRST_RUN, _env(checkout, cache))
            warm = _run(checkout, FIRST_RUN, _env(checkout, cache))
        rows.append((label, f"{cold['first_simulate']:.1f} s", f"{cold['total']:.1f} s",
                     f"{warm['first_simulate']:.2f} s", f"{warm['total']:.1f} s"))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--other", type=Path, required=True, help="the other checkout's root")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=2, help="alternations of the two checkouts for the RTF")
    parser.add_argument("--fk-cache", type=Path, default=Path(os.environ.get("LT_CACHE_DIR", REPO / ".lt_cache")) / "fk",
                        help="trained FK warm starts to copy into the fresh caches")
    parser.add_argument("--skip-compile", action="store_true")
    args = parser.parse_args()
    checkouts = {"this": REPO, "other": args.other.resolve()}
    print(f"Machine: {machine()}. this = {REPO}, other = {checkouts['other']}.\n")
    if not args.skip_compile:
        print("| checkout | first simulate, empty cache (compile) | process total | first simulate, cached | "
              "process total, cached |")
        print("|---|---|---|---|---|")
        for row in compile_rows(checkouts, args.fk_cache):
            print("| " + " | ".join(row) + " |")
        print()
    samples: dict = {label: {} for label in checkouts}
    for _ in range(args.rounds):
        for label, checkout in checkouts.items():
            env = {**os.environ, "PYTHONPATH": str(checkout)}
            for key, (rtf, status) in _run(checkout, RTF, env, args.repeats).items():
                samples[label].setdefault(key, []).append((rtf, status))
    print("| robot controller | RTF this | RTF other | this / other | status this / other |")
    print("|---|---|---|---|---|")
    for key in samples["this"]:
        new = statistics.median(r for r, _ in samples["this"][key])
        old = statistics.median(r for r, _ in samples["other"][key])
        print(f"| {key} | {new:.0f} | {old:.0f} | {new / old:.2f} | "
              f"{samples['this'][key][0][1]} / {samples['other'][key][0][1]} |")


if __name__ == "__main__":
    main()
