"""Structured-config schemas (Hydra's ConfigStore) for the configs under ``conf/``.

``conf/config.yaml`` lists ``lt_schema`` first in its defaults, so an unknown key, a
wrong type or a missing value fails when the config is composed, before any work.
``register_schemas()`` must run before composing: the console scripts call it, and so
does ``lt.config.compose``.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

__all__ = ["LTConfig", "SimConfig", "StoreConfig", "MetricsConfig", "register_schemas"]


@dataclass
class SimConfig:
    plant_substeps: int = 1
    measurement: str = "fk"
    fk_tolerance: float = 1e-10
    fk_max_iterations: int = 20
    angle_error_bound: float = 10.0
    position_error_bound: float = 0.5
    rate_bound: float = 1000.0
    limits: str = "stop"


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
    sim: SimConfig = field(default_factory=SimConfig)
    store: StoreConfig = field(default_factory=StoreConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    skip: list = field(default_factory=list)


def expose_sweeper_plugin() -> None:
    """Make Hydra's plugin scan see ``hydra_plugins.lt_sweeper`` under every install.

    Hydra lists the modules on ``hydra_plugins.__path__``. setuptools' editable install
    (PEP 660) imports lt's modules through a finder of its own and leaves only a
    placeholder on that path, so the scan misses the sweeper that ``conf/config.yaml``
    names (Hydra issues 2359 and 3252). Adding the folder the import system really
    resolves fixes the scan and changes nothing for a regular install.
    """
    spec = importlib.util.find_spec("hydra_plugins.lt_sweeper")
    if spec is None or not spec.submodule_search_locations:
        return
    import hydra_plugins

    folder = str(Path(list(spec.submodule_search_locations)[0]).resolve().parent)
    if folder not in [str(Path(p).resolve()) for p in hydra_plugins.__path__ if Path(p).is_dir()]:
        hydra_plugins.__path__.append(folder)


def register_schemas() -> None:
    """Put the schemas in Hydra's ConfigStore and expose lt's sweeper (idempotent)."""
    expose_sweeper_plugin()
    ConfigStore.instance().store(name="lt_schema", node=LTConfig)
