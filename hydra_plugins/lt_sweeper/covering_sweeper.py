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
   controller, not one each (about 0.3 s a composition);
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
from typing import Any, Dict, List, Optional, Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser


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
    def own(overrides):
        return tuple(o for o in overrides if _override_key(o) not in SUBSTITUTED_KEYS)

    chosen: List[Sequence[str]] = []
    composed: set = set()
    missing = set().union(*map(set, map(own, batch))) if batch else set()
    while missing:
        best = max(batch, key=lambda job: len(missing.intersection(own(job))))
        chosen.append(best)
        composed.add(own(best))
        missing -= set(best)
    seen = set().union(*map(set, chosen)) if chosen else set()
    for cheap_first in (True, False):
        for overrides in batch:
            if not set(overrides) <= seen and (own(overrides) in composed or not cheap_first):
                chosen.append(overrides)
                composed.add(own(overrides))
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
        from lt.stages.run import job_config

        own = tuple(o for o in overrides if _override_key(o) not in SUBSTITUTED_KEYS)
        if own not in self._composed:
            loaded = self.hydra_context.config_loader.load_sweep_config(master_config=self.config,
                                                                         sweep_overrides=list(overrides))
            self._composed[own] = json.dumps(job_config(loaded))
        config = json.loads(self._composed[own])
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        for override in parser.parse_overrides([o for o in overrides if _override_key(o) in SUBSTITUTED_KEYS]):
            *path, last = override.key_or_group.split(".")
            node = config
            for part in path:
                node = node[part]
            node[last] = override.value()
        return config

    def sweep(self, arguments: List[str]) -> Any:
        from lt.io import write_bytes_atomic
        from lt.stages.run import fail, precompile, prepare, start_progress, sweep_marker

        params = self._parse_config()
        params.extend(arguments)
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        jobs = [job for batch in self.split_arguments(parser.parse_overrides(params), None) for job in batch]
        try:
            for overrides in covering_jobs(jobs):
                prepare(self._compose(overrides))
        except ValueError as why:
            fail(str(why))
        if self.precompile:
            kernel_groups = kernel_jobs(jobs)
            marker = sweep_marker(kernel_groups)
            if not marker.is_file():
                groups = [[self._compose(o) for o in group] for group in kernel_groups]
                precompile(groups, n_jobs=self.config.hydra.launcher.get("n_jobs"))
                write_bytes_atomic(marker, b"")
        start_progress(self.config.hydra.sweep.dir, len(jobs))
        return super().sweep(arguments)

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Nothing left to check: ``sweep`` checked a covering subset of every batch."""
