"""``lt-run``: the experiment sweep, a thin Hydra main around ``run(cfg)``.

Each job is one experiment (``lt.sim.experiment.run_experiment``). Its results go to
``<results_dir>/runs`` and ``<results_dir>/timeseries`` under the run's content hash,
outside Hydra's job folders, so a sweep started again skips what is complete.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from lt import store
from lt.config import conf_dir
from lt.schema import register_schemas

__all__ = ["run", "main", "SweepProgress"]

log = logging.getLogger("lt.run")


def _limit_threads() -> None:
    # Parallel jobs must not each start a full BLAS thread pool on a 2-core machine.
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:
        pass


def run(cfg: DictConfig) -> dict:
    """Run (or skip, if complete) one experiment and store it; returns its ``runs`` row.

    A senseless combination is skipped with a log line and returns ``{"status": "skipped"}``.
    """
    from lt.sim.experiment import SkippedExperiment, build, run_built

    _limit_threads()
    if cfg.get("robustness") is not None:
        return _run_robustness(cfg)
    try:
        exp = build(cfg)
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
    row = outcome.row
    log.info("%s: %s, %s, rmse_after %s, rtf %.0f", exp.run_id, _label(exp), row["status"],
             {k[len('rmse_after_'):]: round(v, 5) for k, v in row.items() if k.startswith("rmse_after_")}, row["rtf"])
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


def _progress(cfg, status: str) -> None:
    """One live line per finished job of a sweep: done/total and the ETA (TTY only)."""
    path = _sweep_file()
    if path is None or not path.is_file():
        return
    with open(path.with_suffix(".log"), "a") as fh:
        fh.write(status + "\n")
    if not sys.stderr.isatty():
        return
    info = json.loads(path.read_text())
    done = sum(1 for _ in open(path.with_suffix(".log")))
    total = max(int(info["total"]), done)
    elapsed = time.time() - float(info["started"])
    eta = elapsed / done * (total - done) if done else float("nan")
    sys.stderr.write(f"\r[lt-run] {done}/{total} runs, {total - done} to go, ETA {eta:5.0f} s ")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


class SweepProgress(Callback):
    """Counts the jobs of a multirun before it starts, for the progress line."""

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        parser = OverridesParser.create()
        overrides = list(config.hydra.overrides.task)
        for key, value in (config.hydra.sweeper.get("params") or {}).items():
            overrides.append(f"{key}={value}")
        seen: dict[str, int] = {}
        for ov in parser.parse_overrides(overrides):
            if ov.is_sweep_override():
                seen[ov.get_key_element()] = len(list(ov.sweep_string_iterator()))
        total = 1
        for n in seen.values():
            total *= n
        folder = Path(config.hydra.sweep.dir)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "progress.json").write_text(json.dumps({"total": total, "started": time.time()}))
        (folder / "progress.log").write_text("")


@hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    run(cfg)


def main() -> None:
    """Console entry point of ``lt-run``."""
    register_schemas()
    _hydra_main()
