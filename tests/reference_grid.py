"""A reduced grid of the paper's experiments and its metrics, for before/after checks.

Run as a script, it writes ``tests/data/reference_metrics.json`` with the metrics this
checkout computes (``python tests/reference_grid.py``); ``tests/test_reference_grid.py``
compares the current code against that file. The file was written by the code before
the single-loop refactor (commit 6f817d8), so the test holds the refactor to the same
numbers: every ``rmse_*`` and ``settling_time_*`` within 1e-9 relative, same status.
The runs use ideal sensing, no model mismatch and no physical-limit stop
(``sensing=ideal mismatch=none sim.limits=ignore``), which is that code's loop.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE.parent) not in sys.path:
    sys.path.insert(0, str(HERE.parent))

REFERENCE = HERE / "data" / "reference_metrics.json"
ROBOTS = ("3sps", "6pus")
CONTROLLERS = ("pid", "smc", "fpd", "fsmc", "ctc")
TASKS = ("regulation_scaled", "tracking_scaled")
DISTURBANCES = ("none", "floor_5hz")
#: Short runs: long enough for the regulation step to settle under most laws.
DURATION_S = 2.0
TRANSIENT_S = 1.0


def grid() -> list[tuple[str, str, str, str]]:
    """Every (robot, ctrl, task, disturbance) of the reduced grid, plus the 6-PUS circle."""
    runs = [(r, c, t, d) for r in ROBOTS for c in CONTROLLERS for t in TASKS for d in DISTURBANCES]
    runs += [("6pus", c, "circle", "floor_5hz") for c in CONTROLLERS]
    runs += [("3sps", "pid", "regulation_scaled", "base_motion"), ("6pus", "pid", "circle", "base_motion")]
    return runs


def case_id(case) -> str:
    return "-".join(case)


def overrides(case) -> list[str]:
    robot, ctrl, task, disturbance = case
    # Ideal sensors, the exact model and no physical limits: the loop as the reference was taken.
    return [f"robot={robot}", f"ctrl={ctrl}", f"task={task}", f"disturbance={disturbance}",
            f"task.duration={DURATION_S}", f"metrics.transient_s={TRANSIENT_S}", "results_dir=unused",
            "sensing=ideal", "mismatch=none", "sim.limits=ignore"]


def compared_metrics(metrics: dict) -> dict:
    """The metrics the check compares: status, every rmse_* and settling_time_*."""
    return {k: (None if isinstance(v, float) and math.isnan(v) else float(v)) for k, v in sorted(metrics.items())
            if k.startswith(("rmse_", "settling_time_"))}


def measure(case) -> dict:
    from lt.config import compose
    from lt.sim.experiment import run_experiment

    outcome = run_experiment(compose(overrides(case)), feasibility=False)
    return {"status": outcome.result.status, **compared_metrics(outcome.metrics)}


def main() -> None:
    from lt.io import write_bytes_atomic

    out = {case_id(case): measure(case) for case in grid()}
    write_bytes_atomic(REFERENCE, (json.dumps(out, indent=1, sort_keys=True) + "\n").encode())
    print(f"wrote {len(out)} runs to {REFERENCE}")


if __name__ == "__main__":
    main()
