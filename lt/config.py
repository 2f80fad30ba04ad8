"""Where the YAML configs live, and how a preset is read outside Hydra.

The configs sit in ``conf/`` at the top of the repository; a wheel ships the same files
as the package ``lt.conf``. ``conf_dir()`` finds whichever is there.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

import numpy as np

from omegaconf import OmegaConf

__all__ = ["conf_dir", "load_group_yaml", "group_options", "compose", "check_scalar_fields", "number",
           "reject_unknown", "nonnegative"]


def reject_unknown(keys, known, section: str) -> None:
    """ValueError naming the keys of a config ``section`` that are not in ``known``."""
    unknown = sorted(set(keys) - set(known))
    if unknown:
        raise ValueError(f"unknown {section} key(s) {unknown}; known: {', '.join(sorted(known))}")


def nonnegative(value, key: str) -> float:
    """``value`` as a float, or ValueError naming ``key`` unless it is a finite number >= 0."""
    if isinstance(value, bool) or not (isinstance(value, (int, float, np.integer, np.floating))
                                       and np.isfinite(value) and value >= 0):
        raise ValueError(f"{key} must be a finite number >= 0, got {value!r}")
    return float(value)


def number(value, key: str, *, integer: bool = False) -> float | int:
    """``value`` as a float (or an int), or ValueError naming ``key``.

    A bool or a string is not a number here, whatever it spells: a config value that
    arrives as text (``task.duration=abc``) is a typo, not a request to parse it.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{key} must be {kind}, got {value!r}")
    if integer:
        if int(value) != value:
            raise ValueError(f"{key} must be an integer, got {value!r}")
        return int(value)
    return float(value)


def check_scalar_fields(cls, values: dict, where: str) -> dict:
    """Check the scalar entries of ``values`` against the dataclass ``cls``'s annotations.

    Fields annotated ``float`` or ``int`` must hold numbers and ``bool`` fields booleans;
    each failure is a ValueError naming ``<where>.<field>``. Returns ``values`` with the
    numbers converted to the annotated type.
    """
    hints = typing.get_type_hints(cls)
    out = dict(values)
    for f in dataclasses.fields(cls):
        if f.name not in out:
            continue
        hint = hints.get(f.name)
        key = f"{where}.{f.name}"
        if hint is float:
            out[f.name] = number(out[f.name], key)
        elif hint is int:
            out[f.name] = number(out[f.name], key, integer=True)
        elif hint is bool and not isinstance(out[f.name], (bool, np.bool_)):
            raise ValueError(f"{key} must be true or false, got {out[f.name]!r}")
    return out


def conf_dir() -> Path:
    """The directory holding the Hydra config tree (``config.yaml``, ``robot/`` ...)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "conf", here.parent / "conf"):
        if (candidate / "robot").is_dir():
            return candidate
    raise FileNotFoundError(f"no config directory found beside {here}")


def group_options(group: str) -> list[str]:
    """The option names available in a config group, e.g. ``["3sps", ...]``."""
    folder = conf_dir() / group
    return sorted(p.stem for p in folder.glob("*.yaml"))


def load_group_yaml(group: str, name: str) -> dict:
    """Read ``conf/<group>/<name>.yaml`` as a plain dict.

    A ``defaults`` list naming other options of the same group is honoured the way
    Hydra does it: those are merged first, then this file (``_self_``) on top.
    """
    path = conf_dir() / group / f"{name}.yaml"
    if not path.is_file():
        raise ValueError(f"unknown {group} {name!r}; known: {', '.join(group_options(group))}")
    node = OmegaConf.load(path)
    defaults = node.pop("defaults", []) if "defaults" in node else []
    merged = OmegaConf.create()
    self_merged = False
    for entry in defaults:
        if entry == "_self_":
            merged = OmegaConf.merge(merged, node)
            self_merged = True
        else:
            merged = OmegaConf.merge(merged, load_group_yaml(group, str(entry)))
    if not self_merged:
        merged = OmegaConf.merge(merged, node)
    return OmegaConf.to_container(merged, resolve=True)


def compose(overrides=(), config_name: str = "config"):
    """Compose a config from ``conf/`` as ``lt-run`` would, outside any Hydra app."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from lt.schema import register_schemas

    register_schemas()
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        return hydra_compose(config_name, overrides=list(overrides))
