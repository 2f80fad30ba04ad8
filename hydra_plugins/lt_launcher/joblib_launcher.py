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
configs run in the worker. On one worker, joblib runs the jobs in the main process
and pickles nothing.

After each job, the process that ran it collects the garbage the job left and exempts
what survives from the cyclic garbage collector (``gc.freeze``). What survives a job is
what the next jobs reuse: imported modules, loaded kernels, caches. A full collection
scans all of it, 60-100 ms in a process that holds Hydra, numba and lt; Python runs one
every few Hydra compositions, and a loky worker without psutil forces one after every
task that ends a second or more after its last, so after every second job of the paper
grid. Frozen, it is never scanned again, and a collection looks at the objects made since
the last job only: on one worker as on several.

Everything else is Hydra's joblib launcher (its settings, its loky workers, reused
across launches, its logs and its sweep folder).
"""

import gc
import logging
from pathlib import Path
from typing import Sequence

import cloudpickle
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, filter_overrides, setup_globals
from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher

log = logging.getLogger(__name__)


def parallel_settings(settings) -> dict:
    """``joblib.Parallel``'s arguments for the launcher settings ``settings`` (the
    ``hydra.launcher`` mapping; ``_target_`` is left out), as the launcher uses them: the
    loky backend, Hydra's number parsing. Calls with equal settings share one pool of
    workers, so work done in it before a launch (the sweep's checks and compilation)
    leaves the workers started for the jobs."""
    from hydra_plugins.hydra_joblib_launcher import _core

    joblib_cfg = {k: v for k, v in dict(settings).items() if k != "_target_"}
    # loky, as in Hydra's launcher: the threading backend is incompatible with Hydra.
    joblib_cfg["backend"] = "loky"
    _core.process_joblib_cfg(joblib_cfg)
    return joblib_cfg


def _settled(ret: JobReturn) -> JobReturn:
    """``ret`` without its configs, once the garbage of its job is collected and what
    survives is frozen (the module docstring)."""
    ret = JobReturn(overrides=ret.overrides, working_dir=ret.working_dir, task_name=ret.task_name, status=ret.status,
                    _return_value=ret._return_value)
    gc.collect()
    gc.freeze()
    return ret


def execute_job(idx: int, overrides: Sequence[str], context: bytes) -> JobReturn:
    """Job ``idx`` in a worker: Hydra's ``execute_job`` on this job's own copy of the
    launch's context; its ``JobReturn`` without the configs."""
    from hydra_plugins.hydra_joblib_launcher import _core

    return _settled(_core.execute_job(idx, overrides, *cloudpickle.loads(context)))


def execute_job_here(idx: int, overrides: Sequence[str], hydra_context, config, task_function,
                     singleton_state) -> JobReturn:
    """Job ``idx`` in this process (one worker): Hydra's ``execute_job``; its
    ``JobReturn`` without the configs."""
    from hydra_plugins.hydra_joblib_launcher import _core

    return _settled(_core.execute_job(idx, overrides, hydra_context, config, task_function, singleton_state))


class LtJoblibLauncher(JoblibLauncher):
    """``JoblibLauncher`` that pickles the launch's context once (the module docstring)."""

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        # joblib is imported when a sweep launches, as in Hydra's launcher: Hydra imports
        # every plugin module whenever any Hydra app starts.
        from joblib import Parallel, delayed, effective_n_jobs

        setup_globals()
        assert self.config is not None and self.task_function is not None and self.hydra_context is not None
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        joblib_cfg = parallel_settings(self.joblib)
        log.info("Joblib.Parallel({}) is launching {} jobs".format(
            ",".join(f"{k}={v}" for k, v in joblib_cfg.items()), len(job_overrides)))
        log.info(f"Launching jobs, sweep output dir : {sweep_dir}")
        for idx, overrides in enumerate(job_overrides):
            log.info("\t#{} : {}".format(initial_job_idx + idx, " ".join(filter_overrides(overrides))))
        if effective_n_jobs(joblib_cfg.get("n_jobs")) == 1:
            # One worker: joblib runs the jobs in this process and pickles nothing.
            state = Singleton.get_state()
            tasks = (delayed(execute_job_here)(initial_job_idx + idx, overrides, self.hydra_context, self.config,
                                               self.task_function, state)
                     for idx, overrides in enumerate(job_overrides))
        else:
            context = cloudpickle.dumps((self.hydra_context, self.config, self.task_function, Singleton.get_state()))
            tasks = (delayed(execute_job)(initial_job_idx + idx, overrides, context)
                     for idx, overrides in enumerate(job_overrides))
        runs = Parallel(**joblib_cfg)(tasks)
        assert all(isinstance(run, JobReturn) for run in runs)
        return runs
