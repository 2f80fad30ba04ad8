"""Controllers by name, built from ``conf/ctrl/<name>.yaml`` for a given robot."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

from lt.config import conf_dir, group_options, load_group_yaml, number
from lt.control.base import Controller
from lt.control.fuzzy import RuleBase
from lt.control.schemes import (
    CTCController,
    FPDController,
    FSMCController,
    PIDController,
    SMCController,
)

__all__ = ["make", "from_config", "resolve_config", "known_gains", "available", "load_rules", "CONTROLLERS"]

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


def known_gains(scheme: str) -> set[str]:
    """The gain names of a scheme: every key of a gains table in ``conf/ctrl/<scheme>.yaml``."""
    tables = (load_group_yaml("ctrl", scheme).get("gains") or {}).values()
    return {key for table in tables if isinstance(table, Mapping) for key in table}


def resolve_config(cfg: Mapping, kind: str, **overrides) -> dict:
    """The controller config a robot of ``kind`` runs with, holding only the values used.

    ``cfg`` is a ctrl config (a ``conf/ctrl`` file, with command-line changes merged in):
    its ``gains`` holds a ``default`` table and one table per robot kind, and a gain is
    set from the command line per kind, ``ctrl.gains={3sps: {lam: 0.5}}``. The result
    keeps the settings, the merged gains of ``kind`` alone (``gains: {kind: {...}}``) and
    its rule base, so that a stored config and its hash hold exactly what ran.
    ``overrides`` (settings or gains by name) come last.

    Raises
    ------
    ValueError
        An unknown scheme, gain or key, a gains entry that is not a table, or no gains
        for ``kind``; the message names the key.
    """
    scheme = cfg.get("scheme")
    if scheme not in CONTROLLERS:
        raise ValueError(f"ctrl.scheme must be one of {sorted(CONTROLLERS)}, got {scheme!r}")
    extra = sorted(set(cfg) - _STRUCTURE)
    if extra:
        raise ValueError(f"ctrl.{extra[0]} is not a ctrl key (known: {', '.join(sorted(_STRUCTURE))}); set a "
                         f"gain per robot kind with ctrl.gains={{{kind}: {{{extra[0]}: ...}}}}")
    table = dict(cfg.get("gains") or {})
    for key, value in table.items():
        if not isinstance(value, Mapping):
            raise ValueError(f"ctrl.gains.{key} must be a table of gains for a robot kind, got {value!r}; set a "
                             f"gain with ctrl.gains={{{kind}: {{{key}: {value}}}}}")
    if kind not in table:
        raise ValueError(f"ctrl.{scheme}.gains has no entry for robot kind {kind!r}")
    gains = {**dict(table.get("default") or {}), **dict(table[kind] or {})}
    known = known_gains(scheme)
    for key in gains:
        if key not in known:
            raise ValueError(f"ctrl.gains.{kind}.{key} is not a gain of {scheme} (known: {', '.join(sorted(known))})")
    settings = {k: cfg[k] for k in _SETTINGS if k in cfg}
    rules = (cfg.get("rules") or {}).get(kind) if CONTROLLERS[scheme].needs_rules else None
    for key, value in overrides.items():
        if key in _SETTINGS:
            settings[key] = value
        elif key == "rules":
            rules = value
        elif key in known:
            gains[key] = value
        else:
            allowed = set(_SETTINGS) | {"rules"} | known
            raise ValueError(f"unknown ctrl.{scheme} key {key!r}; known: {', '.join(sorted(allowed))}")
    resolved = {"scheme": scheme, **({"name": str(cfg["name"])} if "name" in cfg else {}), **settings,
                "gains": {kind: gains}}
    if rules is not None:
        resolved["rules"] = {kind: rules}
    return resolved


def from_config(cfg: Mapping, robot, **overrides) -> Controller:
    """Build a controller for ``robot`` from a ctrl config mapping (see ``resolve_config``)."""
    kind = robot.kind
    resolved = resolve_config(cfg, kind, **overrides)
    scheme = resolved["scheme"]
    cls = CONTROLLERS[scheme]
    gains = resolved["gains"][kind]
    rules = (resolved.get("rules") or {}).get(kind)
    rule_base = None
    if cls.needs_rules:
        if rules is None:
            raise ValueError(f"ctrl.{scheme}.rules has no rule base for robot kind {kind!r}")
        rule_base = rules if isinstance(rules, RuleBase) else load_rules(str(rules))
    settings = {k: number(resolved[k], f"ctrl.{k}") for k in _SETTINGS if k in resolved}
    return cls(robot, gains, rule_base=rule_base, **settings)
