"""lt's joblib launcher (``hydra_plugins/lt_launcher``): Hydra's launcher, the context pickled once."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

APP = textwrap.dedent("""
    import json, os
    from pathlib import Path

    import hydra
    from hydra.core.hydra_config import HydraConfig

    @hydra.main(version_base="1.3", config_path=".", config_name="app")
    def main(cfg):
        if cfg.x == cfg.fail:
            raise RuntimeError(f"job with x = {cfg.x} fails on purpose")
        job = HydraConfig.get().job
        record = {"x": cfg.x, "twice": cfg.twice, "num": job.num, "overrides": job.override_dirname,
                  "launcher": HydraConfig.get().launcher._target_, "pid": os.getpid(),
                  "main_pid": int(os.environ["APP_MAIN_PID"])}
        Path(cfg.out, f"{cfg.x}.json").write_text(json.dumps(record))

    if __name__ == "__main__":
        os.environ["APP_MAIN_PID"] = str(os.getpid())
        main()
""")

CONFIG = textwrap.dedent("""
    defaults:
      - override hydra/launcher: joblib
      - _self_
    x: 0
    twice: ${x}${x}
    fail: -1
    out: .
    hydra:
      launcher:
        _target_: hydra_plugins.lt_launcher.joblib_launcher.LtJoblibLauncher
        n_jobs: 2
      sweep:
        dir: ${out}/multirun
""")


def _sweep(tmp_path, *overrides):
    app, out = tmp_path / "app", tmp_path / "records"
    app.mkdir()
    out.mkdir()
    (app / "app.py").write_text(APP)
    (app / "app.yaml").write_text(CONFIG)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, str(app / "app.py"), "-m", "x=3,1,4,2", f"out={out}", *overrides],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    records = {int(p.stem): json.loads(p.read_text()) for p in out.glob("*.json")}
    return proc, records


@pytest.mark.parametrize("n_jobs", [2, 1])
def test_every_job_runs_once_with_its_own_config(tmp_path, n_jobs):
    """On 2 workers every job runs in a worker; on 1, joblib runs them in the main process
    and the launcher is Hydra's own."""
    proc, records = _sweep(tmp_path, f"hydra.launcher.n_jobs={n_jobs}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert sorted(records) == [1, 2, 3, 4]
    for num, x in enumerate([3, 1, 4, 2]):
        record = records[x]
        assert record["num"] == num
        assert record["twice"] == f"{x}{x}"
        assert f"x={x}" in record["overrides"].split(",")
        assert record["launcher"] == "hydra_plugins.lt_launcher.joblib_launcher.LtJoblibLauncher"
        assert (record["pid"] != record["main_pid"]) == (n_jobs == 2)


def test_a_failing_job_fails_the_sweep_with_its_error_and_the_others_still_run(tmp_path):
    proc, records = _sweep(tmp_path, "fail=4")
    assert proc.returncode != 0
    assert "job with x = 4 fails on purpose" in proc.stderr
    assert sorted(records) == [1, 2, 3]


SETTLE = textwrap.dedent("""
    import gc, weakref
    from hydra.core.utils import JobReturn, JobStatus
    from hydra_plugins.lt_launcher.joblib_launcher import _settled

    class Node:
        pass

    kept = Node()
    kept.me = kept
    dropped = Node()
    dropped.me = dropped
    gone = weakref.ref(dropped)
    del dropped
    assert gone() is not None and any(o is kept for o in gc.get_objects())
    ret = JobReturn(overrides=["x=1"], cfg={"x": 1}, hydra_cfg={"h": 2}, working_dir="w", task_name="t",
                    status=JobStatus.COMPLETED, _return_value={"row": 5})
    out = _settled(ret)
    assert gone() is None, "the job's cyclic garbage is collected"
    assert not any(o is kept for o in gc.get_objects()), "what survives is frozen"
    assert gc.get_freeze_count() > 0
    assert out.return_value == {"row": 5} and out.overrides == ["x=1"] and out.status == JobStatus.COMPLETED
    assert out.cfg is None and out.hydra_cfg is None
    print("settled")
""")


def test_after_each_job_its_garbage_is_collected_and_what_survives_is_frozen():
    # In a process of its own: freezing would exempt this test process's objects too.
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-c", SETTLE], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "settled", proc.stderr[-3000:]


def _pid_after(seconds: float) -> int:
    import time

    time.sleep(seconds)
    return os.getpid()


def test_work_before_the_launch_leaves_the_pools_workers_for_the_jobs():
    """The sweep's checks run through ``parallel_settings`` of the launcher's config, as the
    launch does: joblib then reuses the same workers. joblib's defaults differ from the
    launcher's (max_nbytes), and a pool made with them is replaced at the launch."""
    from hydra_plugins.hydra_joblib_launcher.config import JobLibLauncherConf
    from joblib import Parallel, delayed
    from omegaconf import OmegaConf

    from hydra_plugins.lt_launcher.joblib_launcher import parallel_settings

    launcher = OmegaConf.to_container(OmegaConf.merge(OmegaConf.structured(JobLibLauncherConf), {"n_jobs": 2}))
    settings = parallel_settings(launcher)
    assert settings["backend"] == "loky" and "_target_" not in settings and settings["max_nbytes"] is None
    # Tasks that last long enough for both workers to take some.
    checks = set(Parallel(**settings)(delayed(_pid_after)(0.2) for _ in range(6)))
    jobs = set(Parallel(**parallel_settings(launcher))(delayed(_pid_after)(0.2) for _ in range(6)))
    assert len(checks) == 2 and jobs == checks
    defaults = set(Parallel(n_jobs=2)(delayed(_pid_after)(0.2) for _ in range(6)))
    assert defaults.isdisjoint(jobs)
