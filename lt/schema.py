"""Structured-config schemas (Hydra's ConfigStore) for the configs under ``conf/``.

``conf/config.yaml`` lists ``lt_schema`` first in its defaults, so an unknown key, a
wrong type or a missing value fails when the config is composed, before any work.
``register_schemas()`` must run before composing: the console scripts call it, and so
does ``lt.config.compose``.
"""

from __future__ import annotations

import importlib.util
import typing
from dataclasses import dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from lt.sim.simulate import SimSettings

__all__ = ["LTConfig", "SimConfig", "StoreConfig", "MetricsConfig", "register_schemas", "schema_of"]


def schema_of(settings_cls) -> type:
    """The Hydra schema of a frozen settings dataclass: the same fields and defaults,
    mutable (Hydra merges into it), closed option sets (``Literal``) as ``str``; the
    dataclass's ``__post_init__`` checks the values when the run builds it."""
    hints = typing.get_type_hints(settings_cls)
    spec = []
    for f in fields(settings_cls):
        kind = hints[f.name]
        spec.append((f.name, str if typing.get_origin(kind) is typing.Literal else kind, field(default=f.default)))
    return make_dataclass(settings_cls.__name__.replace("Settings", "Config"), spec)


#: ``sim``: ``lt.sim.SimSettings`` as a schema; its defaults are the ``sim=default`` option.
SimConfig = schema_of(SimSettings)


@dataclass
class StoreConfig:
    every: int = 10
    overwrite: bool = False


@dataclass
class MetricsConfig:
    transient_s: float = 5.0
    beam_range_m: float = 1.0


@dataclass
class LTConfig:
    """The schema of ``conf/config.yaml``: unknown keys and wrong types fail at compose time."""

    results_dir: str = MISSING
    seed: int = 0
    robot: Any = MISSING
    ctrl: Any = MISSING
    task: Any = MISSING
    disturbance: Any = MISSING
    arm: Any = None
    tracker: Any = None
    verdict: bool = False
    sensing: Any = None
    mismatch: Any = None
    gravity: str = "model"
    sim: SimConfig = field(default_factory=SimConfig)
    store: StoreConfig = field(default_factory=StoreConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    skip: list = field(default_factory=list)
    robustness: Any = None


def expose_plugins() -> None:
    """Make Hydra's plugin scan see lt's plugins (``hydra_plugins.lt_sweeper`` and
    ``hydra_plugins.lt_launcher``, one folder) under every install.

    Hydra lists the modules on ``hydra_plugins.__path__``. setuptools' editable install
    (PEP 660) imports lt's modules through a finder of its own and leaves only a
    placeholder on that path, so the scan misses the sweeper and the launcher that
    ``conf/config.yaml`` names (Hydra issues 2359 and 3252). Adding the folder the import
    system really resolves fixes the scan and changes nothing for a regular install.
    """
    spec = importlib.util.find_spec("hydra_plugins.lt_sweeper")
    if spec is None or not spec.submodule_search_locations:
        return
    import hydra_plugins

    folder = str(Path(list(spec.submodule_search_locations)[0]).resolve().parent)
    if folder not in [str(Path(p).resolve()) for p in hydra_plugins.__path__ if Path(p).is_dir()]:
        hydra_plugins.__path__.append(folder)


def n_batches(draws, batch_size) -> int:
    """``${lt.n_batches:draws,batch_size}``: the number of batches of a robustness study,
    ceil(draws / batch_size), so that its sweep (``conf/experiment/robustness.yaml``)
    covers every batch whatever the draws and the batch size.

    Values that are not integers >= 1 give 1: the sweep then checks that batch's job,
    whose settings (``lt.robust.batch.RobustnessSettings``) refuse them in one line that
    names the key, before anything is written.
    """
    valid = all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in (draws, batch_size))
    return -(-draws // batch_size) if valid else 1


def register_schemas() -> None:
    """Put the schemas in Hydra's ConfigStore, register lt's config resolvers and expose
    lt's plugins (idempotent)."""
    expose_plugins()
    if not OmegaConf.has_resolver("lt.n_batches"):
        OmegaConf.register_new_resolver("lt.n_batches", n_batches)
    store = ConfigStore.instance()
    store.store(name="lt_schema", node=LTConfig)
    store.store(group="sim", name="default", node=SimConfig)
