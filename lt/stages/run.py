"""``lt-run``: the experiment sweep, a thin Hydra main around ``run(cfg)``.

Each job is one experiment (``lt.sim.experiment.run_experiment``). Its results go to
``<results_dir>/runs`` and ``<results_dir>/timeseries`` under the run's content hash,
outside Hydra's job folders, so a sweep started again skips what is complete.
A config with a ``robustness`` section (``experiment=robustness``) makes each job a batch
of uncertain-world draws instead (``lt.robust.batch.run_job``).
"""

from __future__ import annotations

import atexit
import hashlib
import json
import logging
import os
import signal
import sys
import time
from pathlib import Path

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from lt import store
from lt.config import conf_dir
from lt.io import write_bytes_atomic
from lt.schema import register_schemas

__all__ = ["run", "main", "finished", "prepare", "summary_line", "check_results_dir", "ConfigCheck", "start_progress", "job_config", "precompile", "sweep_marker",
           "progress_line"]

log = logging.getLogger("lt.run")


def limit_threads() -> None:
    # Parallel jobs must not each start a full BLAS thread pool on a 2-core machine.
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass


def check_results_dir(path) -> Path:
    """``results_dir`` as a Path, or ValueError when it cannot hold results (a file)."""
    results = Path(str(path))
    for parent in (results, *results.parents):
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"results_dir {str(results)!r}: {str(parent)!r} is a file, not a folder")
            break
    return results


def job_config(cfg: DictConfig) -> dict:
    """A composed config as its job sees it: resolved, without Hydra's own section."""
    config = OmegaConf.to_container(cfg, resolve=False)
    config.pop("hydra", None)
    return OmegaConf.to_container(OmegaConf.create(config), resolve=True)


_PREBUILT: dict[str, object] = {}


def _key(config: dict) -> str:
    return json.dumps(config, sort_keys=True, default=str)


def prepare(config: dict):
    """Check a job's config before Hydra creates any folder for it; the experiment it builds.

    Raises ValueError naming the key for a bad config; returns None for a combination the
    sweep skips.
    """
    from lt.sim.experiment import SkippedExperiment, build

    check_results_dir(config.get("results_dir", "results"))
    study = config.get("robustness") is not None
    if study:
        from lt.robust.batch import RobustnessSettings, build_cell, check_study

        RobustnessSettings.from_config(config["robustness"], int(config.get("seed", 0)))
    try:
        exp = build_cell(config) if study else build(config)
    except SkippedExperiment:
        return None
    if study:
        check_study(exp)
    return exp


def _compile_one(config: dict, samples: int) -> float:
    """Build ``config`` and simulate ``samples`` controller samples of it: the seconds compiling."""
    from lt.jit_cache import compile_timer
    from lt.sim.experiment import run_built

    limit_threads()
    short = json.loads(json.dumps(config))
    rate = float(short["ctrl"].get("rate_hz", 1000.0))
    short["task"]["duration"] = samples / rate
    # A few samples of one run compile what a study's draws run; the study's own checks
    # (its transient within the task) are for its full-length config.
    short.pop("robustness", None)
    with compile_timer() as compiled:
        exp = prepare(short)
        if exp is not None:
            run_built(exp)
    return compiled.seconds


#: Config sections that cannot change which kernels a run compiles.
_NOT_KERNEL_KEYS = ("task", "results_dir", "seed", "store", "metrics", "skip", "hydra", "robustness", "tracker",
                    "verdict")


def _marker(config: dict) -> Path:
    """The file that says ``config``'s kernels are compiled for the present kernel sources."""
    from lt.jit_cache import kernel_cache_dir

    kept = {k: v for k, v in config.items() if k not in _NOT_KERNEL_KEYS}
    digest = hashlib.sha256(json.dumps(kept, sort_keys=True, default=str).encode()).hexdigest()[:16]
    return kernel_cache_dir() / "precompiled" / digest


def sweep_marker(override_groups) -> Path:
    """The file that says every kernel of a sweep's jobs is compiled for these sources.

    ``override_groups`` are the jobs' override lists (``kernel_jobs``); their overrides of
    the sections that cannot change a kernel (``_NOT_KERNEL_KEYS``, such as
    ``results_dir``) are left out. The digest also covers the sources and every config
    file under ``conf/`` (``store.source_hash``), so an edit there or to a kernel asks for
    the configs again. With this file present, a sweep need not compose its kernel jobs
    only to find each one's marker (``_marker``) present. A marker that is wrong (a
    config outside ``conf/`` edited, say) costs time only: a job compiles any kernel it
    does not find in the cache.
    """
    from lt.jit_cache import kernel_cache_dir

    def kernel_relevant(override: str) -> bool:
        key = override.split("=", 1)[0].lstrip("+~")
        return key.split(".", 1)[0] not in _NOT_KERNEL_KEYS

    kept = [[sorted(o for o in job if kernel_relevant(o)) for job in group] for group in override_groups]
    digest = hashlib.sha256(json.dumps([store.source_hash(), kept]).encode()).hexdigest()[:16]
    return kernel_cache_dir() / "precompiled" / f"sweep-{digest}"


def _compile_group(configs: list[dict], samples: int) -> list[float]:
    seconds = []
    for config in configs:
        seconds.append(_compile_one(config, samples))
        write_bytes_atomic(_marker(config), b"")
    return seconds


def precompile(groups: list[list[dict]], parallel: dict | None = None, samples: int = 5) -> list[list[float]]:
    """Compile the kernels each config's runs need, one group of configs per worker of a pool.

    Run before a sweep's jobs are launched on a pool of the same size, it leaves every
    kernel compiled once (and cached), instead of once in every worker that meets it.
    The configs of a group are compiled one after the other, so the kernels they share
    are compiled once; a config compiled by an earlier sweep (a marker file under the
    kernel cache) is left out. ``parallel`` holds ``joblib.Parallel``'s arguments (the
    launcher's, so that the launch reuses the pool's workers); None compiles here.
    Returns the compile seconds of each config compiled.
    """
    from joblib import Parallel, delayed, effective_n_jobs

    # A configuration compiled before, for these kernel sources, is not compiled again.
    groups = [[c for c in g if not _marker(c).is_file()] for g in groups]
    groups = [g for g in groups if g]
    if not groups:
        return []
    log.info("compiling the kernels of %d configurations in %d groups on %s", sum(map(len, groups)), len(groups),
             f"{effective_n_jobs(parallel.get('n_jobs'))} workers" if parallel else "1 worker")
    if parallel is None or len(groups) == 1:
        # Compiled here, where a cold loop may use a second core.
        from lt.sim.ahead import spare_core

        with spare_core():
            return [_compile_group(g, samples) for g in groups]
    return Parallel(**parallel)(delayed(_compile_group)(g, samples) for g in groups)


def fail(message: str) -> None:
    """End ``lt-run`` with a one-line error and exit status 2."""
    sys.stderr.write(f"lt-run: error: {message}\n")
    sys.stderr.flush()
    raise SystemExit(2)


class ConfigCheck(Callback):
    """Checks the config before Hydra makes its output folders: a bad config leaves nothing.

    A single run is built here (and reused by ``run``); a sweep's jobs are checked by
    lt's sweeper, which composes one job per swept value before launching.
    """

    def on_run_start(self, config: DictConfig, **kwargs) -> None:
        try:
            plain = job_config(config)
            exp = prepare(plain)
        except ValueError as why:
            fail(str(why))
        if exp is not None:
            _PREBUILT[_key(plain)] = exp

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        try:
            check_results_dir(config.results_dir)
        except ValueError as why:
            fail(str(why))


def run(cfg: DictConfig) -> dict:
    """Run (or skip, if complete) one experiment and store it; returns its ``runs`` row.

    A senseless combination is skipped with a log line and returns ``{"status": "skipped"}``.
    """
    from lt.sim.experiment import SkippedExperiment, build, run_built

    limit_threads()
    if cfg.get("verdict"):
        from lt.tracker.verdict import run_verdict

        rows = run_verdict(cfg)
        _progress(cfg, "verdict")
        return {"status": "verdict", "rows": len(rows)}
    if cfg.get("robustness") is not None:
        return _run_robustness(cfg)
    config = _plain_config(cfg)
    try:
        exp = _PREBUILT.pop(_key(config), None) or build(config)
    except SkippedExperiment as why:
        log.info("skip: %s", why)
        _progress(cfg, "skipped")
        return {"status": "skipped", "reason": str(why)}
    results = Path(cfg.results_dir)
    if store.is_complete(results, exp.run_id) and not cfg.store.overwrite:
        log.info("done already: %s (%s)", exp.run_id, _label(exp))
        _progress(cfg, "cached")
        return store.load_runs_row(results, exp.run_id)
    outcome = run_built(exp)
    ts = outcome.result.to_frame(every=int(cfg.store.every))
    store.write_run(results, exp.run_id, outcome.row, ts)
    _fault_hook(results)
    row = outcome.row
    log.info("%s", summary_line(exp, row))
    _progress(cfg, row["status"])
    return {"run_id": exp.run_id, **row}


def _run_robustness(cfg: DictConfig) -> dict:
    """A robustness job (``experiment=robustness``): batches of draws, ``lt.robust.batch``."""
    from lt.robust.batch import run_job
    from lt.sim.experiment import SkippedExperiment

    try:
        summary = run_job(cfg)
    except SkippedExperiment as why:
        log.info("skip: %s", why)
        _progress(cfg, "skipped")
        return {"status": "skipped", "reason": str(why)}
    log.info("robustness %s %s batches %s: %d/%d successes", summary["robot"], summary["ctrl"], summary["batches"],
             summary["successes"], summary["draws"])
    _progress(cfg, "ok")
    return summary


def _plain_config(cfg) -> dict:
    return OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)


def _sig(value: float) -> str:
    """A number to 3 significant figures."""
    return "nan" if not np.isfinite(value) else f"{value:.3g}"


def summary_line(exp, row: dict) -> str:
    """The log line of a finished run: status first, errors in mrad or mm, to 3 figures."""
    errors = []
    for name in exp.robot.pose_names:
        value = row.get(f"rmse_after_{name}", np.nan)
        errors.append(f"{name} {_sig(1e3 * value)}")
    units = "mrad/mm" if any(n in ("x", "y", "z") for n in exp.robot.pose_names) else "mrad"
    return (f"{row['status']}: {_label(exp)} [{exp.run_id}]: RMS error after the transient ({units}) "
            f"{', '.join(errors)}; miss {_sig(row.get('miss_rms_mm', np.nan))} mm; "
            f"rtf {_sig(row['rtf'])}, compile {_sig(row.get('compile_s', np.nan))} s")


#: Fault injection for the resume test: with ``LT_KILL_AFTER_RUNS=n`` in the environment, a
#: job that finds n or more runs stored after writing its own kills its whole process group
#: with SIGKILL, a crash in the middle of a sweep at a known point.
KILL_AFTER_RUNS = "LT_KILL_AFTER_RUNS"


def _fault_hook(results: Path) -> None:
    limit = os.environ.get(KILL_AFTER_RUNS)
    if limit and len(list((results / "runs").glob("*.parquet"))) >= int(limit):
        os.killpg(os.getpgid(0), signal.SIGKILL)


def _label(exp) -> str:
    return f"{exp.robot_name} {exp.controller.scheme} {exp.task.name} {exp.config['disturbance'].get('name')}"


def _sweep_file() -> Path | None:
    try:
        hc = HydraConfig.get()
    except ValueError:
        return None
    if hc.mode is None or str(hc.mode) != "RunMode.MULTIRUN":
        return None
    return Path(hc.sweep.dir) / "progress.json"


def start_progress(sweep_dir, total: int) -> None:
    """Start a sweep's progress record: ``progress.json`` (jobs, start time) and an empty log."""
    folder = Path(sweep_dir)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "progress.json").write_text(json.dumps({"total": int(total), "started": time.time()}))
    (folder / "progress.log").write_text("")


def progress_line(statuses: list[str], total: int, elapsed: float) -> str:
    """``[lt-run] 12/95 jobs (3 skipped, 2 done before), 83 to go, ETA 40 s``.

    Skipped and already-complete jobs take no time, so the ETA is the mean time of the
    jobs that ran, times the jobs left.
    """
    done = len(statuses)
    free = {s: statuses.count(s) for s in ("skipped", "cached")}
    ran = done - sum(free.values())
    left = max(total - done, 0)
    eta = f"{elapsed / ran * left:.0f} s" if ran else "unknown"
    return (f"[lt-run] {done}/{total} jobs ({free['skipped']} skipped, {free['cached']} done before), "
            f"{left} to go, ETA {eta}")


def _progress(cfg, status: str) -> None:
    """One progress line per finished job of a sweep: live on a terminal, a plain line in a log."""
    path = _sweep_file()
    if path is None or not path.is_file():
        return
    with open(path.with_suffix(".log"), "a") as fh:
        fh.write(status + "\n")
    info = json.loads(path.read_text())
    statuses = path.with_suffix(".log").read_text().split()
    total = max(int(info["total"]), len(statuses))
    line = progress_line(statuses, total, time.time() - float(info["started"]))
    if sys.stderr.isatty():
        sys.stderr.write("\r" + line + ("\n" if len(statuses) >= total else " "))
    else:
        sys.stderr.write(line + "\n")
    sys.stderr.flush()


_finished = [False]


def finished() -> None:
    """Say that ``lt-run``'s work is done and on disk: ``main`` may end the process at once."""
    _finished[0] = True


def _stop_workers() -> None:
    """Stop the pool that the joblib launcher and the sweep's checks share, if one started:
    its workers hold nothing that is not on disk once the sweep has returned."""
    if "joblib" not in sys.modules:
        return
    from joblib.externals.loky import reusable_executor

    executor = getattr(reusable_executor, "_executor", None)
    if executor is not None:
        # joblib's executor also removes its memory-mapping folders once the workers are gone.
        stop = getattr(executor, "terminate", executor.shutdown)
        stop(kill_workers=True)


@hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    if HydraConfig.get().mode == RunMode.RUN:
        # One job owns the machine: a cold loop may compile on two cores.
        from lt.sim.ahead import spare_core

        with spare_core():
            run(cfg)
        finished()
    else:
        run(cfg)


def main() -> None:
    """Console entry point of ``lt-run``.

    A single run or a sweep that finished ends the process at once, once its logs are
    flushed and the pool's workers are stopped: its results are on disk (written
    atomically), while the interpreter's teardown would free the compiled kernels' LLVM
    objects one by one (0.6-1.6 s measured on a 2-core machine). Any run or sweep that
    failed exits the usual way.
    """
    register_schemas()
    _hydra_main()
    if _finished[0]:
        _stop_workers()
        # The exit handlers (logging's flush, joblib's removal of its temporary folders),
        # without the teardown of every object that would follow them.
        atexit._run_exitfuncs()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(0)


if __name__ == "__main__":
    main()
