"""A basic sweeper that checks and prepares a sweep before launching any job.

Hydra's ``BasicSweeper`` composes every job's config in the main process before it
launches any, to catch config errors early, and makes the sweep folder first. At about
0.2 s per composition that is the serial part of a sweep of short runs, and a sweep
that fails its check leaves a folder behind. ``CoveringSweeper`` instead, before
anything is written:

1. composes one job for every value of every swept key (every override string appears
   in at least one checked job) and builds its experiment, so a bad value or key fails
   with one line naming it (``lt.stages.run.prepare``); a job that differs from a
   composed one only in a ``SUBSTITUTED_KEYS`` value takes that job's config with its
   own value, so a robustness study's batches cost one composition per robot x
   controller, not one each (about 0.3 s a composition). On a launcher with several
   joblib workers, the compositions and checks run in its pool: they take half the time
   on 2 workers, and the workers have started and imported lt by the time the jobs come;
2. compiles, in the launcher's workers, the kernels of each distinct robot x controller
   (x disturbance and sim settings, which can change a kernel's types) of the sweep, one
   job each, so that the jobs then load them from the cache instead
   of every worker compiling the same kernels (``lt.stages.run.precompile``); once a
   sweep's kernels are all compiled, a marker (``lt.stages.run.sweep_marker``) lets the
   same sweep skip composing its kernel jobs again (about 5 s of the paper grid's start);
3. starts the progress record with the number of jobs.

Then the launcher composes and runs every job in its workers as usual.
"""

import json

# No ``from __future__ import annotations``: Hydra loads plugin modules without
# registering them in sys.modules, and dataclasses then cannot resolve string annotations.
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import cloudpickle
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.singleton import Singleton


@dataclass
class CoveringSweeperConf:
    _target_: str = "hydra_plugins.lt_sweeper.covering_sweeper.CoveringSweeper"
    max_batch_size: Optional[int] = None
    params: Optional[Dict[str, str]] = None
    # Compile each robot x controller's kernels once before launching (see the module docstring).
    precompile: bool = True


ConfigStore.instance().store(group="hydra/sweeper", name="covering", node=CoveringSweeperConf, provider="lt")

#: The config groups whose choice changes which kernels a run compiles.
KERNEL_GROUPS = ("robot", "ctrl", "sim", "disturbance")
#: Of those, the groups whose choices mostly share their kernels: compiled in one worker.
SHARED_GROUPS = ("disturbance",)
#: Swept keys that nothing else in a config depends on (no interpolation reads them): a
#: job's config is a composed job's with that value replaced.
SUBSTITUTED_KEYS = ("robustness.batch",)


def _override_key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("+~")


def _own(overrides: Sequence[str]) -> tuple:
    """The overrides that a composition needs: all but the ``SUBSTITUTED_KEYS``."""
    return tuple(o for o in overrides if _override_key(o) not in SUBSTITUTED_KEYS)


def covering_jobs(batch: Sequence[Sequence[str]]) -> List[Sequence[str]]:
    """Jobs of ``batch`` such that every override string of the batch is in one of them,
    composing few configs.

    A composition is needed for each distinct choice of the overrides other than the
    ``SUBSTITUTED_KEYS``. So those overrides are covered first, greedily (each time the
    job that adds the most of them that are still missing, the first such in sweep
    order): on a product grid that takes as many compositions as the largest swept key
    has values. Each substituted value still missing is then taken from a job with a
    choice already composed, where one exists.
    """
    chosen: List[Sequence[str]] = []
    composed: set = set()
    missing = set().union(*map(set, map(_own, batch))) if batch else set()
    while missing:
        best = max(batch, key=lambda job: len(missing.intersection(_own(job))))
        chosen.append(best)
        composed.add(_own(best))
        missing -= set(best)
    seen = set().union(*map(set, chosen)) if chosen else set()
    for cheap_first in (True, False):
        for overrides in batch:
            if not set(overrides) <= seen and (_own(overrides) in composed or not cheap_first):
                chosen.append(overrides)
                composed.add(_own(overrides))
                seen.update(overrides)
    return chosen


def kernel_jobs(batch: Sequence[Sequence[str]]) -> List[List[Sequence[str]]]:
    """The first job of each distinct choice of the ``KERNEL_GROUPS`` in ``batch``.

    Grouped by the choices other than ``SHARED_GROUPS``: the jobs of one group are
    compiled one after the other in one worker, so the kernels they share are compiled
    once (a disturbance that is a force shares the loop of no disturbance; a moving base
    does not), and the groups are compiled in parallel.
    """
    def choices(overrides, groups):
        return tuple(sorted(o for o in overrides if o.split("=", 1)[0].lstrip("+~") in groups))

    own = tuple(g for g in KERNEL_GROUPS if g not in SHARED_GROUPS)
    groups: Dict[tuple, Dict[tuple, Sequence[str]]] = {}
    for overrides in batch:
        groups.setdefault(choices(overrides, own), {}).setdefault(choices(overrides, KERNEL_GROUPS), overrides)
    return [list(members.values()) for members in groups.values()]


def _load(config_loader, master_config, overrides: Sequence[str]) -> str:
    """The job's config (``job_config``) composed by Hydra, as JSON."""
    from lt.stages.run import job_config

    loaded = config_loader.load_sweep_config(master_config=master_config, sweep_overrides=list(overrides))
    return json.dumps(job_config(loaded))


def _substituted(config_loader, composed: str, overrides: Sequence[str]) -> dict:
    """A new copy of the ``composed`` config (JSON) with the job's ``SUBSTITUTED_KEYS`` values."""
    config = json.loads(composed)
    parser = OverridesParser.create(config_loader=config_loader)
    for override in parser.parse_overrides([o for o in overrides if _override_key(o) in SUBSTITUTED_KEYS]):
        *path, last = override.key_or_group.split(".")
        node = config
        for part in path:
            node = node[part]
        node[last] = override.value()
    return config


def _compose_in_worker(context: bytes, overrides: Sequence[str], check: bool) -> Tuple[str, Optional[str]]:
    """In a pool worker: the job's composed config (JSON) and, with ``check``, the error of
    ``lt.stages.run.prepare`` on it (None when it passes)."""
    from hydra.core.utils import setup_globals

    from lt.stages.run import prepare

    config_loader, master_config, singleton_state = cloudpickle.loads(context)
    setup_globals()
    Singleton.set_state(singleton_state)
    composed = _load(config_loader, master_config, overrides)
    if check:
        try:
            prepare(_substituted(config_loader, composed, overrides))
        except ValueError as why:
            return composed, str(why)
    return composed, None


class CoveringSweeper(BasicSweeper):
    """``BasicSweeper`` that checks a covering subset of the jobs and compiles before launching."""

    def __init__(self, max_batch_size: Optional[int] = None, precompile: bool = True,
                 params: Optional[Dict[str, str]] = None):
        super().__init__(max_batch_size=max_batch_size, params=params)
        self.precompile = precompile
        self._composed: Dict[tuple, str] = {}

    def _compose(self, overrides: Sequence[str]) -> dict:
        """The job's config (``job_config``), a new copy on every call: the config of a job
        that differs from one composed before only in ``SUBSTITUTED_KEYS`` is that
        job's with its own values."""
        own = _own(overrides)
        if own not in self._composed:
            self._composed[own] = _load(self.hydra_context.config_loader, self.config, overrides)
        return _substituted(self.hydra_context.config_loader, self._composed[own], overrides)

    def _parallel(self) -> Optional[dict]:
        """The joblib launcher's ``Parallel`` settings, so that work done in its pool
        before the launch leaves the pool's workers started for the jobs; None for one
        worker or for another launcher (such as submitit's)."""
        launcher = self.config.hydra.launcher
        if "joblib" not in str(launcher.get("_target_", "")):
            return None
        from joblib import effective_n_jobs
        from omegaconf import OmegaConf

        from hydra_plugins.lt_launcher.joblib_launcher import parallel_settings

        settings = parallel_settings(OmegaConf.to_container(launcher, resolve=True))
        return settings if effective_n_jobs(settings.get("n_jobs")) > 1 else None

    def _compose_all(self, jobs: Sequence[Sequence[str]], check: bool) -> None:
        """Compose every job's config not composed yet and, with ``check``, check every
        job (``lt.stages.run.prepare``): in the launcher's pool when it has several
        workers, here otherwise. A bad config ends ``lt-run`` with the error of the
        first such job, in the order given, before anything is launched."""
        from lt.stages.run import fail, prepare

        todo = [job for job in jobs if check or _own(job) not in self._composed]
        parallel = self._parallel() if len(todo) > 1 else None
        try:
            if parallel is None:
                for overrides in todo:
                    config = self._compose(overrides)
                    if check:
                        prepare(config)
                return
            from joblib import Parallel, delayed

            context = cloudpickle.dumps((self.hydra_context.config_loader, self.config, Singleton.get_state()))
            done = Parallel(**parallel)(delayed(_compose_in_worker)(context, overrides, check) for overrides in todo)
        except ValueError as why:
            fail(str(why))
        for overrides, (composed, error) in zip(todo, done):
            self._composed.setdefault(_own(overrides), composed)
            if error is not None:
                fail(error)

    def sweep(self, arguments: List[str]) -> Any:
        from lt.io import write_bytes_atomic
        from lt.stages.run import finished, precompile, start_progress, sweep_marker

        params = self._parse_config()
        params.extend(arguments)
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        jobs = [job for batch in self.split_arguments(parser.parse_overrides(params), None) for job in batch]
        self._compose_all(covering_jobs(jobs), check=True)
        if self.precompile:
            kernel_groups = kernel_jobs(jobs)
            marker = sweep_marker(kernel_groups)
            if not marker.is_file():
                self._compose_all([o for group in kernel_groups for o in group], check=False)
                groups = [[self._compose(o) for o in group] for group in kernel_groups]
                precompile(groups, parallel=self._parallel())
                write_bytes_atomic(marker, b"")
        start_progress(self.config.hydra.sweep.dir, len(jobs))
        returns = super().sweep(arguments)
        finished()
        return returns

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Nothing left to check: ``sweep`` checked a covering subset of every batch."""
