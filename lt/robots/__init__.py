"""Robot models, built by name from ``conf/robot/<name>.yaml``.

>>> import lt.robots
>>> robot = lt.robots.make("3sps", r_b=0.22)
"""

from __future__ import annotations

from lt.config import group_options, load_group_yaml
from lt.robots.base import ParallelRobot, Robot
from lt.robots.check import CHECKS, RobotCheckError, check_robot
from lt.robots.pus6 import PUS6, PUS6Params
from lt.robots.sps3 import SPS3, SPS3Params

__all__ = ["make", "available", "Robot", "ParallelRobot", "KINDS", "check_robot", "CHECKS", "RobotCheckError"]

#: Robot kinds: the ``kind`` key of a robot YAML names its class and parameters.
KINDS: dict[str, tuple[type, type]] = {"3sps": (SPS3, SPS3Params), "6pus": (PUS6, PUS6Params)}


def available() -> list[str]:
    """The robot presets in ``conf/robot/``."""
    return group_options("robot")


def make(name: str, **overrides) -> ParallelRobot:
    """Build the robot preset ``name`` with parameter overrides by field name.

    Raises
    ------
    ValueError
        For an unknown preset or field, or a value that is not physical; the message
        names the field.
    """
    if name not in available():
        raise ValueError(f"unknown robot {name!r}; known: {', '.join(available())}")
    cfg = load_group_yaml("robot", name)
    return from_config(cfg, **overrides)


def from_config(cfg: dict, **overrides) -> ParallelRobot:
    """Build a robot from a config mapping with a ``kind`` key (``3sps`` ...)."""
    cfg = dict(cfg)
    kind = cfg.pop("kind", None)
    if kind not in KINDS:
        raise ValueError(f"robot config needs kind in {sorted(KINDS)}, got {kind!r}")
    cls, params_cls = KINDS[kind]
    cfg.update(overrides)
    known = params_cls.field_names()
    unknown = sorted(set(cfg) - set(known))
    if unknown:
        raise ValueError(f"unknown {kind} parameter(s) {unknown}; known: {', '.join(known)}")
    return cls(params_cls(**cfg))
