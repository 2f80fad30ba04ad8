"""Where the YAML configs live, and how a preset is read outside Hydra.

The configs sit in ``conf/`` at the top of the repository; a wheel ships the same files
as the package ``lt.conf``. ``conf_dir()`` finds whichever is there.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

__all__ = ["conf_dir", "load_group_yaml", "group_options", "compose"]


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
