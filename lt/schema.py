"""Structured-config schemas (Hydra's ConfigStore) for the configs under ``conf/``.

``conf/config.yaml`` lists ``lt_schema`` first in its defaults, so an unknown key, a
wrong type or a missing value fails when the config is composed, before any work.
``register_schemas()`` must run before composing: the console scripts call it, and so
does ``lt.config.compose``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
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


def register_schemas() -> None:
    """Put the schemas in Hydra's ConfigStore (idempotent)."""
    ConfigStore.instance().store(name="lt_schema", node=LTConfig)
