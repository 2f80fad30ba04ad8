"""What produced the data: parameters from the runs' stored configs and the command lines.

Everything here is read from ``config_json`` of the runs (the config each run actually
used), never from the current files in ``conf/``; the files are only the baseline the
command lines are written against: ``lt-run`` with the group choices
robot/ctrl/task/disturbance, plus an override for each value that differs from what
those choices give.
"""

from __future__ import annotations

import json
import re
import shlex
from collections import defaultdict

from omegaconf import OmegaConf

from lt.config import conf_dir, load_group_yaml

__all__ = [
    "MASS_KEYS",
    "command_lines",
    "controller_gains",
    "flatten",
    "hydra_value",
    "robot_tables",
    "section_values",
    "versions",
]

#: Robot config keys that describe mass, inertia and the actuator stage; the rest is geometry.
MASS_KEYS = ("platform_mass", "platform_inertia", "com_offset", "gravity", "leg_inertia", "slider_mass",
             "force_limit", "dynamics")
#: Group options: the config section, the key in it that names the option, and the group.
GROUPS = (("robot", "name", "robot"), ("ctrl", "scheme", "ctrl"), ("task", "name", "task"),
          ("disturbance", "name", "disturbance"))
#: Top-level keys that only say where results go or how they are stored.
_IGNORED_TOP = ("results_dir", "hydra")


def flatten(node, prefix: str = "") -> dict:
    """Nested dicts as ``{"a.b": value}``; lists stay whole values."""
    out = {}
    if isinstance(node, dict):
        for key, value in node.items():
            name = f"{prefix}.{key}" if prefix else str(key)
            if isinstance(value, dict) and value:
                out.update(flatten(value, name))
            else:
                out[name] = value
    return out


def section_values(configs: list[dict], section: str) -> list[tuple[str, dict]]:
    """The distinct values of one config section, keyed by its option name."""
    seen: dict[str, dict] = {}
    for cfg in configs:
        node = cfg.get(section)
        if not isinstance(node, dict):
            continue
        key = str(node.get("name", node.get("scheme", section)))
        label = key
        k = 2
        while label in seen and seen[label] != node:
            label = f"{key} (variant {k})"
            k += 1
        seen[label] = node
    return list(seen.items())


def robot_tables(robot_cfg: dict) -> tuple[dict, dict]:
    """A robot config split into geometry and mass/actuator parameters (SI units)."""
    geometry = {k: v for k, v in robot_cfg.items() if k not in MASS_KEYS}
    mass = {k: v for k, v in robot_cfg.items() if k in MASS_KEYS}
    return geometry, mass


def controller_gains(ctrl_cfg: dict, robot_kind: str, robot_name: str) -> dict:
    """The gains a controller used on a robot: ``gains.default`` with the robot's on top."""
    gains = dict(ctrl_cfg.get("gains") or {})
    merged = dict(gains.get("default") or {})
    merged.update(gains.get(robot_name) or gains.get(robot_kind) or {})
    settings = {k: v for k, v in ctrl_cfg.items() if k not in ("gains", "rules")}
    rules = ctrl_cfg.get("rules")
    if isinstance(rules, dict):
        settings["rules"] = rules.get(robot_name, rules.get(robot_kind))
    return {**settings, **merged}


def versions(runs) -> list[tuple[str, str]]:
    """Distinct (git commit, package versions) pairs of the runs."""
    pairs = []
    for commit, pkgs in zip(runs["git_commit"], runs["package_versions"]):
        try:
            text = ", ".join(f"{k} {v}" for k, v in sorted(json.loads(pkgs).items()) if v)
        except (TypeError, ValueError):
            text = str(pkgs)
        if (str(commit), text) not in pairs:
            pairs.append((str(commit), text))
    return pairs


_BARE = re.compile(r"^[A-Za-z0-9_.+\-/]+$")


def hydra_value(value) -> str:
    """A value in Hydra's override grammar (lists, dicts, quoted strings)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(hydra_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ",".join(f"{k}:{hydra_value(v)}" for k, v in value.items()) + "}"
    text = str(value)
    if _BARE.match(text) and text not in ("null", "true", "false"):
        return text
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _baseline_top() -> dict:
    base = OmegaConf.to_container(OmegaConf.load(conf_dir() / "config.yaml"), resolve=False)
    out = {k: v for k, v in base.items() if k not in ("defaults", "hydra")}
    for group in ("sim", "arm"):
        default = next((e[group] for e in base.get("defaults", []) if isinstance(e, dict) and group in e), None)
        if default:
            out[group] = _group_default(group, default)
    return out


def _group_default(group: str, name: str) -> dict:
    """A group option's values: its YAML, or the schema's defaults for ``sim=default``."""
    if group == "sim" and name == "default":
        from lt.schema import SimConfig

        return OmegaConf.to_container(OmegaConf.structured(SimConfig))
    return load_group_yaml(group, name)


def _overrides(cfg: dict, baseline_top: dict, group_cache: dict) -> tuple[str, ...]:
    """The overrides beyond the four group choices that turn the defaults into ``cfg``."""
    out = []
    for section, key, group in GROUPS:
        node = cfg.get(section) or {}
        option = str(node.get(key, ""))
        if (group, option) not in group_cache:
            try:
                group_cache[(group, option)] = load_group_yaml(group, option)
            except ValueError:
                group_cache[(group, option)] = {}
        out += _diff(flatten(group_cache[(group, option)], section), flatten(node, section))
    for top, value in cfg.items():
        if top in _IGNORED_TOP or top in ("robot", "ctrl", "task", "disturbance"):
            continue
        base = baseline_top.get(top)
        if isinstance(value, dict) and isinstance(base, dict):
            out += _diff(flatten(base, top), flatten(value, top))
        elif value != base:
            out.append(f"{top}={hydra_value(value)}")
    return tuple(sorted(out))


def _diff(base: dict, actual: dict) -> list[str]:
    out = []
    for key, value in actual.items():
        if key not in base:
            out.append(f"+{key}={hydra_value(value)}")
        elif base[key] != value and not (isinstance(value, float) and isinstance(base[key], (int, float))
                                         and float(base[key]) == value):
            out.append(f"{key}={hydra_value(value)}")
    out += [f"~{key}" for key in base if key not in actual]
    return out


def _experiment_match(cells: set, overrides: set[tuple]) -> str | None:
    """The ``experiment=<name>`` whose grid and settings reproduce every run, if any."""
    folder = conf_dir() / "experiment"
    for path in sorted(folder.glob("*.yaml")):
        node = OmegaConf.to_container(OmegaConf.load(path), resolve=False)
        params = ((node.get("hydra") or {}).get("sweeper") or {}).get("params") or {}
        grid = [str(params.get(k, "")).split(",") for k in ("robot", "ctrl", "task", "disturbance")]
        if not all(grid) or not all(c[i] in grid[i] for c in cells for i in range(4)):
            continue
        skip = json.loads(json.dumps(node.get("skip"), sort_keys=True))
        expected = {f"skip={hydra_value(skip)}"} if skip else set()
        if all(set(o) == expected for o in overrides):
            return path.stem
    return None


def command_lines(configs: list[dict], results_dir: str | None = None) -> list[str]:
    """``lt-run`` command lines that reproduce the runs of the given configs.

    Runs with the same extra overrides are merged into one multirun line when their
    group choices form a full product (robots x controllers x tasks x disturbances);
    otherwise they are split by task and disturbance. When the whole data set is one
    grid of an ``experiment=`` file, that shorter line comes first.
    """
    baseline, cache = _baseline_top(), {}
    by_overrides: dict[tuple, set] = defaultdict(set)
    dirs = set()
    for cfg in configs:
        names = tuple(str((cfg.get(s) or {}).get(k, "")) for s, k, _ in GROUPS)
        by_overrides[_overrides(cfg, baseline, cache)].add(names)
        dirs.add(str(cfg.get("results_dir", results_dir or "results")))
    target = results_dir if results_dir is not None else (dirs.pop() if len(dirs) == 1 else "results")
    tail = [f"results_dir={shlex.quote(str(target))}"]
    lines = []
    all_cells = set().union(*by_overrides.values()) if by_overrides else set()
    experiment = _experiment_match(all_cells, set(by_overrides))
    if experiment:
        lines.append(" ".join(["lt-run", f"experiment={experiment}"] + tail))
    if experiment is None:
        for overrides, cells in sorted(by_overrides.items()):
            extra = [shlex.quote(o) for o in overrides]
            for group in _product_groups(cells):
                choices = [f"{name}={','.join(vals)}" for name, vals in zip(("robot", "ctrl", "task", "disturbance"),
                                                                             group)]
                multi = any(len(v) > 1 for v in group)
                lines.append(" ".join(["lt-run"] + (["-m"] if multi else []) + choices + extra + tail))
    return lines


def _product_groups(cells: set) -> list[tuple]:
    """Cells (robot, ctrl, task, disturbance) covered by a few full products."""
    def values(i, subset):
        return sorted({c[i] for c in subset})

    def is_product(subset):
        n = 1
        for i in range(4):
            n *= len(values(i, subset))
        return n == len(subset)

    if is_product(cells):
        return [tuple(values(i, cells) for i in range(4))]
    out = []
    by_task_dist: dict[tuple, set] = defaultdict(set)
    for c in cells:
        by_task_dist[(c[2], c[3])].add(c)
    # Tasks and disturbances that share the same robot x controller set go on one line.
    shared: dict[frozenset, set] = defaultdict(set)
    for subset in by_task_dist.values():
        shared[frozenset((c[0], c[1]) for c in subset)].update(subset)
    for subset in shared.values():
        if is_product(subset):
            out.append(tuple(values(i, subset) for i in range(4)))
        else:
            out += [([c[0]], [c[1]], [c[2]], [c[3]]) for c in sorted(subset)]
    return sorted(out)
