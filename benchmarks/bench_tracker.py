"""Speed of the tracker verdict's parts, and of the whole experiment. Prints Markdown tables.

    python benchmarks/bench_tracker.py [--repeats 3] [--skip-experiment]

1. Per robot, the parts of one verdict job with the default settings
   (``conf/tracker/default.yaml``): the MPE Monte Carlo of the robot instrument
   (50 x 200 points through sensors, Newton FK, detector and ADM) and of the commercial
   one, the arm calibration (LM) and the detection limit (200 draws). The reference in
   the same run is one ``robot.inverse_kinematics`` call on the same number of poses,
   so the ratio says how many IK-equivalents one point costs. Medians of ``--repeats``.
2. ``lt-run experiment=tracker`` (both robots x five controllers, 2 joblib workers) into
   a fresh results directory, wall time against the issue's 5-minute budget.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import lt.robots
from lt.config import load_group_yaml
from lt.tasks.serial_arm import arm_from_config
from lt.tracker.accuracy import measure_mpe
from lt.tracker.arm_job import calibrate_arm, detection_limits
from lt.tracker.instrument import CommercialInstrument, RobotInstrument
from lt.tracker.settings import tracker_from_config
from common import machine, median_time

REPO = Path(__file__).resolve().parent.parent


def parts_table(repeats: int) -> str:
    settings = tracker_from_config(load_group_yaml("tracker", "default"))
    base = tuple(load_group_yaml("task", "tracker_lock")["tracker_origin"])
    arm = arm_from_config(None)
    n = settings.accuracy.n_points * settings.accuracy.n_geometries
    lines = ["| robot | part | median s | IK calls of n points (ratio) |", "|---|---|---|---|"]
    for name in ("3sps", "6pus"):
        robot = lt.robots.make(name)
        inst = RobotInstrument(robot, base, settings.sensors, settings.geometry, settings.detector, settings.adm)
        com = CommercialInstrument(inst, settings.commercial_noise)
        x = np.tile(robot.home_pose, (n, 1))
        t_ik = median_time(lambda: robot.inverse_kinematics(x), repeats)
        mpe = measure_mpe(inst, inst, settings.accuracy, np.random.default_rng(0))
        parts = {
            f"MPE robot ({n} points)": lambda: measure_mpe(inst, inst, settings.accuracy, np.random.default_rng(0)),
            f"MPE commercial ({n} points)": lambda: measure_mpe(com, inst, settings.accuracy, np.random.default_rng(0)),
            "calibration robot (LM)": lambda: calibrate_arm(inst, inst, arm, settings.calibration,
                                                           np.random.default_rng(0), mpe),
            "detection robot": lambda: detection_limits(inst, inst, arm, settings.calibration,
                                                        np.random.default_rng(0), mpe),
            "detection commercial": lambda: detection_limits(com, inst, arm, settings.calibration,
                                                             np.random.default_rng(0)),
        }
        lines.append(f"| {name} | reference: inverse_kinematics of {n} poses | {t_ik:.4f} | 1 |")
        for label, fn in parts.items():
            t = median_time(fn, repeats)
            lines.append(f"| {name} | {label} | {t:.3f} | {t / t_ik:.0f} |")
    return "\n".join(lines)


def experiment_table() -> str:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        subprocess.run([sys.executable, str(REPO / "pipelines" / "run.py"), "experiment=tracker",
                        f"results_dir={tmp}"], check=True, env=env, cwd=REPO, capture_output=True)
        wall = time.perf_counter() - started
        done = len(list(Path(tmp, "verdict").glob("*.parquet")))
    return "\n".join([
        "| experiment | jobs written | wall s | budget s | fraction of budget |", "|---|---|---|---|---|",
        f"| lt-run experiment=tracker (2 workers) | {done} | {wall:.1f} | 300 | {wall / 300:.2f} |",
    ])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-experiment", action="store_true")
    args = ap.parse_args()
    print(machine())
    print()
    print(parts_table(args.repeats))
    if not args.skip_experiment:
        print()
        print(experiment_table())


if __name__ == "__main__":
    main()
