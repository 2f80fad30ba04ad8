"""Hydra's joblib launcher, with the sweep's context pickled once per launch.

Hydra's ``JoblibLauncher`` hands every job the Hydra context, the sweep's config, the
task function and Hydra's global state, and joblib pickles them again for every job in
the main process: about 15 ms a job, measured on the paper grid. A job also sends back
its whole config, which takes about 6 ms to unpickle. On a 2-core machine, the main
process then competes with the 2 workers.

``LtJoblibLauncher`` pickles that context once per launch and hands every job the same
bytes, which joblib copies without looking inside. Each job unpickles its own copy in
its worker, as before. A job returns its overrides, status and return value without its
configs: Hydra's sweeper reads only ``return_value``, and the callbacks that read the
configs run in the worker. On one worker, where joblib runs the jobs in the main
process and pickles nothing, it is Hydra's launcher unchanged. Everything else is
Hydra's joblib launcher (its settings, its loky workers, reused across launches, its
logs and its sweep folder).
"""

import logging
from pathlib import Path
from typing import Sequence

import cloudpickle
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, setup_globals
from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher

log = logging.getLogger(__name__)


def execute_job(idx: int, overrides: Sequence[str], context: bytes) -> JobReturn:
    """Job ``idx`` in a worker: Hydra's ``execute_job`` on this job's own copy of the
    launch's context; its ``JobReturn`` without the configs."""
    from hydra_plugins.hydra_joblib_launcher import _core

    hydra_context, config, task_function, singleton_state = cloudpickle.loads(context)
    ret = _core.execute_job(idx, overrides, hydra_context, config, task_function, singleton_state)
    return JobReturn(overrides=ret.overrides, working_dir=ret.working_dir, task_name=ret.task_name,
                     status=ret.status, _return_value=ret._return_value)


class LtJoblibLauncher(JoblibLauncher):
    """``JoblibLauncher`` that pickles the launch's context once (the module docstring)."""

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        # joblib is imported when a sweep launches, as in Hydra's launcher: Hydra imports
        # every plugin module whenever any Hydra app starts.
        from hydra_plugins.hydra_joblib_launcher import _core
        from joblib import Parallel, delayed, effective_n_jobs

        if effective_n_jobs(self.joblib.get("n_jobs")) == 1:
            # One worker: joblib runs the jobs in this process and pickles nothing, so
            # Hydra's launcher has nothing to save.
            return _core.launch(launcher=self, job_overrides=job_overrides, initial_job_idx=initial_job_idx)
        setup_globals()
        assert self.config is not None and self.task_function is not None and self.hydra_context is not None
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        # loky, as in Hydra's launcher: the threading backend is incompatible with Hydra.
        joblib_cfg = self.joblib
        joblib_cfg["backend"] = "loky"
        _core.process_joblib_cfg(joblib_cfg)
        log.info("Joblib.Parallel({}) is launching {} jobs".format(
            ",".join(f"{k}={v}" for k, v in joblib_cfg.items()), len(job_overrides)))
        log.info(f"Launching jobs, sweep output dir : {sweep_dir}")
        for idx, overrides in enumerate(job_overrides):
            log.info("\t#{} : {}".format(initial_job_idx + idx, " ".join(filter_overrides(overrides))))
        context = cloudpickle.dumps((self.hydra_context, self.config, self.task_function, Singleton.get_state()))
        runs = Parallel(**joblib_cfg)(delayed(execute_job)(initial_job_idx + idx, overrides, context)
                                      for idx, overrides in enumerate(job_overrides))
        assert all(isinstance(run, JobReturn) for run in runs)
        return runs
