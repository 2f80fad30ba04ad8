"""The verdict stage end to end on one job (lt.tracker.verdict)."""

import math

import pandas as pd
import pytest

from lt.config import compose
from lt.tracker.verdict import VERDICT_COLUMNS, run_verdict, verdict_path


@pytest.mark.slow
def test_one_verdict_job_writes_the_schema_table(tmp_path):
    cfg = compose(["experiment=tracker", "robot=6pus", "ctrl=ctc", f"results_dir={tmp_path}",
                   "task.duration=8.0", "metrics.transient_s=3.0", "tracker.calibration.n_detection_draws=50",
                   "tracker.accuracy.n_geometries=5"])
    run_verdict(cfg)
    path = verdict_path(tmp_path, "6pus", "ctc")
    frame = pd.read_parquet(path)
    assert set(VERDICT_COLUMNS) <= set(frame.columns)
    assert sorted(frame["instrument"]) == ["commercial", "robot"]
    robot = frame.set_index("instrument").loc["robot"]
    commercial = frame.set_index("instrument").loc["commercial"]
    assert robot["status"] == "ok"
    assert 0.0 <= robot["lock_fraction"] <= 1.0
    assert math.isnan(commercial["lock_fraction"])
    # Calibration with the reference instrument must bring the drifted arm close.
    assert commercial["arm_error_after_max_mm"] < 0.1 * commercial["arm_error_before_max_mm"]
    assert robot["limiting_factor"] in ("sensing", "servo", "geometry", "none")
    assert robot["feasible"]
    # lt-run's job function hands the config to the verdict, which finds it complete.
    from lt.stages.run import run

    mtime = path.stat().st_mtime_ns
    assert run(cfg) == {"status": "verdict", "rows": 2}
    assert path.stat().st_mtime_ns == mtime


@pytest.mark.parametrize(
    "args, expected",
    [((0.5, 0.99, 0.01, 0.2, 1e-5, 1e-4), "servo"),
     ((float("nan"), 0.99, 0.01, 0.2, 1e-5, 1e-4), "servo"),
     ((1.0, 0.99, 0.01, 0.2, 1e-5, 1e-4), "none"),
     ((1.0, 0.99, 0.5, 0.2, 1e-5, 1e-4), "geometry"),
     ((1.0, 0.99, 0.5, 0.2, 1e-4, 1e-5), "sensing")],
    ids=["no-lock", "nan-lock", "job-done", "geometry", "sensing"],
)
def test_limiting_factor(args, expected):
    from lt.tracker.verdict import limiting_factor

    assert limiting_factor(*args) == expected
