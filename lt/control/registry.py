"""Controllers by name, built from ``conf/ctrl/<name>.yaml`` for a given robot."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from lt.config import conf_dir, group_options, load_group_yaml
from lt.control.base import Controller
from lt.control.fuzzy import RuleBase
from lt.control.schemes import (
    CTCController,
    FPDController,
    FSMCController,
    PIDController,
    SMCController,
)

__all__ = ["make", "from_config", "available", "load_rules", "CONTROLLERS"]

CONTROLLERS: dict[str, type[Controller]] = {
    "pid": PIDController,
    "smc": SMCController,
    "fpd": FPDController,
    "fsmc": FSMCController,
    "ctc": CTCController,
}
_SETTINGS = ("rate_hz", "model_mismatch", "max_condition")


def available() -> list[str]:
    """The controller configs in ``conf/ctrl/``."""
    return [name for name in group_options("ctrl") if name in CONTROLLERS]


def load_rules(name_or_path: str) -> RuleBase:
    """A rule base by name (``conf/ctrl/rules/<name>.yaml``) or by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = conf_dir() / "ctrl" / "rules" / f"{name_or_path}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in (conf_dir() / "ctrl" / "rules").glob("*.yaml"))
        raise ValueError(f"ctrl.rules: unknown rule base {name_or_path!r}; known: {', '.join(known)}")
    return RuleBase.from_yaml(path)


def make(name: str, robot, **overrides) -> Controller:
    """Build controller ``name`` (pid, smc, fpd, fsmc, ctc) for ``robot``.

    Overrides are settings (``rate_hz``, ``model_mismatch``, ``max_condition``, ``rules``)
    or gains by name (``lam=0.5``); an unknown name raises ValueError.
    """
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
    return from_config(load_group_yaml("ctrl", name), robot, **overrides)


_STRUCTURE = {"name", "scheme", "gains", "rules", *_SETTINGS}


def from_config(cfg: Mapping, robot, **overrides) -> Controller:
    """Build a controller from a ctrl config mapping (the YAML's content).

    Any other top-level key of ``cfg`` is a gain override that applies whatever the
    robot (``lt-run ctrl=smc +ctrl.lam=0.5``); explicit ``overrides`` come last.
    """
    overrides = {**{k: v for k, v in cfg.items() if k not in _STRUCTURE}, **overrides}
    scheme = cfg.get("scheme")
    if scheme not in CONTROLLERS:
        raise ValueError(f"ctrl.scheme must be one of {sorted(CONTROLLERS)}, got {scheme!r}")
    cls = CONTROLLERS[scheme]
    kind = robot.kind
    table = dict(cfg.get("gains") or {})
    if kind not in table:
        raise ValueError(f"ctrl.{scheme}.gains has no entry for robot kind {kind!r}")
    gains = {**dict(table.get("default") or {}), **dict(table[kind] or {})}
    settings = {k: cfg[k] for k in _SETTINGS if k in cfg}
    rules = (cfg.get("rules") or {}).get(kind) if cls.needs_rules else None
    allowed = set(_SETTINGS) | {"rules"} | set(gains)
    for key, value in overrides.items():
        if key in _SETTINGS:
            settings[key] = value
        elif key == "rules":
            rules = value
        elif key in gains:
            gains[key] = value
        else:
            raise ValueError(f"unknown ctrl.{scheme} key {key!r}; known: {', '.join(sorted(allowed))}")
    rule_base = None
    if cls.needs_rules:
        if rules is None:
            raise ValueError(f"ctrl.{scheme}.rules has no rule base for robot kind {kind!r}")
        rule_base = rules if isinstance(rules, RuleBase) else load_rules(str(rules))
    return cls(robot, gains, rule_base=rule_base, **{k: float(v) for k, v in settings.items()})
