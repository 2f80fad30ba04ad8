"""A basic sweeper that checks a covering subset of the jobs before launching them.

Hydra's ``BasicSweeper`` composes every job's config in the main process before it
launches any, to catch config errors early. At about 0.2 s per composition that is the
serial part of a sweep of short runs: a third of the paper grid's wall time on two
workers. ``CoveringSweeper`` composes one job for every value of every swept key (every
override string appears in at least one checked job), so a bad value or key still
fails before anything runs, and the launcher composes the rest in its workers as usual.
"""

# No ``from __future__ import annotations``: Hydra loads plugin modules without
# registering them in sys.modules, and dataclasses then cannot resolve string annotations.
from dataclasses import dataclass
from typing import Dict, Optional, Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore


@dataclass
class CoveringSweeperConf:
    _target_: str = "hydra_plugins.lt_sweeper.covering_sweeper.CoveringSweeper"
    max_batch_size: Optional[int] = None
    params: Optional[Dict[str, str]] = None


ConfigStore.instance().store(group="hydra/sweeper", name="covering", node=CoveringSweeperConf, provider="lt")


def covering_jobs(batch: Sequence[Sequence[str]]) -> list[Sequence[str]]:
    """Jobs of ``batch`` such that every override string of the batch is in one of them."""
    chosen: list[Sequence[str]] = []
    seen: set[str] = set()
    for overrides in batch:
        if not set(overrides) <= seen:
            chosen.append(overrides)
            seen.update(overrides)
    return chosen


class CoveringSweeper(BasicSweeper):
    """``BasicSweeper`` whose early config check composes a covering subset of the jobs."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        super().validate_batch_is_legal(covering_jobs(batch))
