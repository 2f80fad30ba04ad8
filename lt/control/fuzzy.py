"""The fuzzy rule bases of the F-PD and F-SMC controllers, as validated data.

The rule bases of the paper (section 5.4.2, Tables 1 and 2, and section 5.5.2) are data
in ``conf/ctrl/rules/*.yaml``; :meth:`RuleBase.from_yaml` reads and validates one, and
:attr:`RuleBase.compiled` turns it, once, into the arrays the compiled engine works on.

The engine itself (min AND, min implication, max aggregation, centroid on scikit-fuzzy's
knots) is ``lt.control.fuzzy_inference``; the figure of a rule base is
``lt.report.figures.plot_rule_base``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from lt.control.fuzzy_inference import (
    UNIVERSE,
    CompiledRuleBase,
    evaluate,
    evaluate_one,
    firing_strengths,
)

__all__ = [
    "MembershipFunction",
    "FuzzyVariable",
    "RuleBase",
    "CompiledRuleBase",
    "load_rule_base",
    "evaluate",
    "evaluate_one",
    "firing_strengths",
    "UNIVERSE",
]

MFShape = Literal["triangle", "trapezoid"]
_N_PARAMS: dict[str, int] = {"triangle": 3, "trapezoid": 4}
# A breakpoint closer than this (in grid steps) to a grid point counts as on it; the
# slack absorbs decimal literals such as 0.3 that are not exact binary fractions.
_GRID_TOLERANCE = 1e-6


# ---------------------------------------------------------------------------------------
# Parameter objects
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MembershipFunction:
    """A triangle or trapezoid on the normalised universe.

    Parameters
    ----------
    label : str
        Linguistic label, e.g. ``"NB"``.
    shape : {"triangle", "trapezoid"}
        ``triangle`` takes the corners (a, b, c) with the peak at b; ``trapezoid`` takes
        (a, b, c, d) and is 1 on [b, c]. A trapezoid with a == b == -1 (or c == d == 1)
        is a shoulder that stays at 1 out to the universe edge.
    params : tuple of float
        The corners, dimensionless, non-decreasing, inside [-1, 1], with a < last.
    """

    label: str
    shape: MFShape
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.label, str) or not self.label:
            raise ValueError(
                f"label {self.label!r} must be a non-empty string "
                "(quote it in YAML if it reads as a boolean or a number)"
            )
        where = f"membership function {self.label!r}"
        if self.shape not in _N_PARAMS:
            raise ValueError(
                f"{where}: unknown shape {self.shape!r}; known shapes: {sorted(_N_PARAMS)}"
            )
        params = self.params
        if isinstance(params, (str, bytes)) or not isinstance(params, Sequence):
            raise ValueError(f"{where}: params must be a list of numbers, got {params!r}")
        if len(params) != _N_PARAMS[self.shape]:
            raise ValueError(
                f"{where}: a {self.shape} takes {_N_PARAMS[self.shape]} params, "
                f"got {len(params)}: {list(params)}"
            )
        if not all(isinstance(p, (int, float)) and not isinstance(p, bool) for p in params):
            raise ValueError(f"{where}: params must be numbers, got {list(params)}")
        values = tuple(float(p) for p in params)
        if not all(math.isfinite(p) for p in values):
            raise ValueError(f"{where}: params must be finite, got {list(values)}")
        if any(q < p for p, q in zip(values, values[1:])):
            raise ValueError(
                f"{where}: params must be non-decreasing (monotone), got {list(values)}"
            )
        if values[0] >= values[-1]:
            raise ValueError(f"{where}: params {list(values)} have zero width")
        if values[0] < UNIVERSE[0] or values[-1] > UNIVERSE[1]:
            raise ValueError(f"{where}: params {list(values)} leave the universe {UNIVERSE}")
        object.__setattr__(self, "params", values)

    @property
    def corners(self) -> tuple[float, float, float, float]:
        """The trapezoid corners (a, b, c, d); a triangle has b == c."""
        p = self.params
        return (p[0], p[1], p[1], p[2]) if self.shape == "triangle" else (p[0], p[1], p[2], p[3])

    def degree(self, x) -> np.ndarray:
        """Membership degree of ``x`` (array-like, any shape, dimensionless), same shape.

        The same formulas as the compiled kernel; NaN stays NaN.
        """
        a, b, c, d = self.corners
        x = np.asarray(x, dtype=float)
        # Inside the support the smaller of the two edge lines, capped at 1, is the
        # trapezoid; a shoulder (a == b or c == d) has no line on that side.
        rising = (x - a) / (b - a) if b > a else np.ones_like(x)
        falling = (d - x) / (d - c) if d > c else np.ones_like(x)
        inside = (x >= a) & (x <= d)
        value = np.where(inside, np.minimum(np.minimum(rising, falling), 1.0), 0.0)
        return np.where(np.isnan(x), np.nan, value)


@dataclass(frozen=True)
class FuzzyVariable:
    """A linguistic variable: its labels in order and one membership function per label.

    Parameters
    ----------
    name : str
        Variable name, e.g. ``"e"``.
    labels : tuple of str
        The labels in order (the order of the rule table's rows or columns).
    mfs : tuple of MembershipFunction
        One per label, in the order of ``labels``.
    description : str
        Free text (what the variable is, before normalisation).
    """

    name: str
    labels: tuple[str, ...]
    mfs: tuple[MembershipFunction, ...]
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"variable name {self.name!r} must be a non-empty string")
        where = f"variable {self.name!r}"
        if len(self.labels) == 0:
            raise ValueError(f"{where}: labels must not be empty")
        for label in self.labels:
            if not isinstance(label, str) or not label:
                raise ValueError(
                    f"{where}: label {label!r} must be a non-empty string "
                    "(quote it in YAML if it reads as a boolean or a number)"
                )
        if len(set(self.labels)) != len(self.labels):
            raise ValueError(f"{where}: labels {list(self.labels)} repeat a label")
        mf_labels = tuple(mf.label for mf in self.mfs)
        object.__setattr__(self, "labels", tuple(self.labels))
        object.__setattr__(self, "mfs", tuple(self.mfs))
        if mf_labels != self.labels:
            raise ValueError(
                f"{where}: membership functions {list(mf_labels)} do not match "
                f"the labels {list(self.labels)}"
            )

    def index(self, label: str) -> int:
        """Position of ``label`` in :attr:`labels`; ValueError naming it if unknown."""
        if label not in self.labels:
            raise ValueError(
                f"unknown label {label!r} for variable {self.name!r}; "
                f"known labels: {list(self.labels)}"
            )
        return self.labels.index(label)


@dataclass(frozen=True)
class RuleBase:
    """A Mamdani rule base: inputs, output, the complete rule table and the grid.

    Build one with :meth:`from_yaml` or :meth:`from_dict`. The constructor only
    validates; :attr:`compiled` builds the kernel arrays on first use.

    Parameters
    ----------
    name : str
    inputs : tuple of FuzzyVariable
        The antecedent variables, in the order of the columns of ``evaluate``'s input.
    output : FuzzyVariable
    rules : tuple of str
        The consequent label of every cell of the rule table, in C order: the first
        input's label varies slowest (for F-PD: row e, then column de).
    resolution : int
        Number of points of the output grid on [-1, 1] used for the centroid.
    description : str
    """

    name: str
    inputs: tuple[FuzzyVariable, ...]
    output: FuzzyVariable
    rules: tuple[str, ...]
    resolution: int = 201
    description: str = ""

    def __post_init__(self) -> None:
        where = f"rule base {self.name!r}"
        # Lists from a caller become tuples, so that a rule base stays immutable and hashable.
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "rules", tuple(self.rules))
        if len(self.inputs) == 0:
            raise ValueError(f"{where}: inputs must not be empty")
        names = [v.name for v in self.inputs] + [self.output.name]
        if len(set(names)) != len(names):
            raise ValueError(f"{where}: variable names {names} repeat a name")
        if (
            not isinstance(self.resolution, (int, np.integer))
            or isinstance(self.resolution, bool)
            or self.resolution < 3
        ):
            raise ValueError(f"{where}: resolution must be an integer >= 3, got {self.resolution!r}")
        if len(self.rules) != math.prod(self.table_shape):
            raise ValueError(
                f"{where}: rules has {len(self.rules)} entries, the table needs "
                f"{math.prod(self.table_shape)} (shape {self.table_shape})"
            )
        for label in self.rules:
            if label not in self.output.labels:
                raise ValueError(
                    f"{where}: rules: unknown label {label!r} for output "
                    f"{self.output.name!r}; known labels: {list(self.output.labels)}"
                )
        step = (UNIVERSE[1] - UNIVERSE[0]) / (self.resolution - 1)
        for var in (*self.inputs, self.output):
            for mf in var.mfs:
                for p in mf.params:
                    k = (p - UNIVERSE[0]) / step
                    if abs(k - round(k)) > _GRID_TOLERANCE:
                        raise ValueError(
                            f"{where}: variable {var.name!r}, membership function "
                            f"{mf.label!r}: breakpoint {p} is not on the {self.resolution}-point "
                            f"grid of {list(UNIVERSE)} (step {step:g}); move it or change "
                            "resolution"
                        )

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any]) -> RuleBase:
        """Build a rule base from the mapping a YAML rule file holds.

        Parameters
        ----------
        spec : mapping
            Keys ``name``, ``resolution``, ``inputs`` (list of variables), ``output``
            (one variable), ``rules`` and optionally ``description``. A variable has
            ``name``, ``labels`` (in order), ``mfs`` (label -> ``{shape, params}``) and
            optionally ``description``. ``rules`` nests one level per input: a mapping
            keyed by that input's labels, or a list in label order; the leaves are
            output labels. OmegaConf containers are accepted.

        Raises
        ------
        ValueError
            Naming the key or label, for a missing or unknown key, an unknown label, a
            missing rule table entry, a wrong table shape or bad MF parameters.
        """
        spec = _require_mapping(spec, "rule base")
        name = spec.get("name", "<unnamed>")
        where = f"rule base {name!r}"
        _check_keys(
            spec, where, required={"name", "resolution", "inputs", "output", "rules"},
            optional={"description"},
        )
        inputs_spec = spec["inputs"]
        if isinstance(inputs_spec, (str, bytes, Mapping)) or not isinstance(inputs_spec, Sequence):
            raise ValueError(f"{where}: 'inputs' must be a list of variables")
        inputs = tuple(
            _variable_from_dict(v, f"{where}: inputs[{i}]") for i, v in enumerate(inputs_spec)
        )
        output = _variable_from_dict(spec["output"], f"{where}: output")
        rules = tuple(_flatten_table(spec["rules"], inputs, 0, f"{where}: rules"))
        return cls(
            name=str(name),
            inputs=inputs,
            output=output,
            rules=rules,
            resolution=spec["resolution"],
            description=str(spec.get("description", "")),
        )

    @classmethod
    def from_yaml(cls, path: str | Path) -> RuleBase:
        """Read a rule base from a YAML file (see :meth:`from_dict` for the layout)."""
        with open(path, encoding="utf-8") as stream:
            spec = yaml.safe_load(stream)
        return cls.from_dict(_require_mapping(spec, f"rule file {str(path)!r}"))

    def to_dict(self) -> dict[str, Any]:
        """The YAML layout of this rule base (plain lists and dicts); inverse of from_dict."""

        def variable(v: FuzzyVariable) -> dict[str, Any]:
            return {
                "name": v.name,
                "description": v.description,
                "labels": list(v.labels),
                "mfs": {mf.label: {"shape": mf.shape, "params": list(mf.params)} for mf in v.mfs},
            }

        def nest(flat: Sequence[str], depth: int) -> Any:
            labels = self.inputs[depth].labels
            if depth == len(self.inputs) - 1:
                return dict(zip(labels, flat))
            size = len(flat) // len(labels)
            return {
                label: nest(flat[k * size : (k + 1) * size], depth + 1)
                for k, label in enumerate(labels)
            }

        return {
            "name": self.name,
            "description": self.description,
            "resolution": int(self.resolution),
            "inputs": [variable(v) for v in self.inputs],
            "output": variable(self.output),
            "rules": nest(self.rules, 0),
        }

    # ------------------------------------------------------------------ queries

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)

    @property
    def table_shape(self) -> tuple[int, ...]:
        """Number of labels of each input: the shape of the rule table."""
        return tuple(len(v.labels) for v in self.inputs)

    @property
    def universe(self) -> np.ndarray:
        """The grid on [-1, 1], shape (resolution,), shared by every variable.

        ``np.linspace(-1, 1, resolution)`` with each membership-function breakpoint put
        in exactly: linspace's points differ from decimal breakpoints such as 0.3 by
        rounding, and a sampled MF would then read about 1e-16 instead of 0 at its
        support's edge. Such a spurious degree makes scikit-fuzzy fire a rule at 1e-16
        and move its knots, which shifts the centroid by up to about 1e-5.
        """
        grid = np.linspace(UNIVERSE[0], UNIVERSE[1], int(self.resolution))
        step = (UNIVERSE[1] - UNIVERSE[0]) / (self.resolution - 1)
        for var in (*self.inputs, self.output):
            for mf in var.mfs:
                for p in mf.params:
                    grid[round((p - UNIVERSE[0]) / step)] = p
        return grid

    def consequent(self, *labels: str) -> str:
        """The output label of the rule whose antecedents are ``labels`` (one per input)."""
        if len(labels) != self.n_inputs:
            raise ValueError(f"expected {self.n_inputs} labels, one per input, got {len(labels)}")
        index = np.ravel_multi_index(
            tuple(v.index(label) for v, label in zip(self.inputs, labels)), self.table_shape
        )
        return self.rules[int(index)]

    @cached_property
    def compiled(self) -> CompiledRuleBase:
        """The kernel arrays, built on first access and then reused."""
        n_sets = np.array(self.table_shape, dtype=np.int64)
        input_corners = np.full((self.n_inputs, int(n_sets.max()), 4), np.nan)
        for i, var in enumerate(self.inputs):
            for k, mf in enumerate(var.mfs):
                input_corners[i, k] = mf.corners
        rule_sets = np.array(list(np.ndindex(*self.table_shape)), dtype=np.int64).reshape(
            -1, self.n_inputs
        )
        rule_output = np.array([self.output.index(r) for r in self.rules], dtype=np.int64)
        output_corners = np.array([mf.corners for mf in self.output.mfs])
        arrays = CompiledRuleBase(
            input_corners=input_corners,
            input_n_sets=n_sets,
            rule_sets=rule_sets,
            rule_output=rule_output,
            universe=self.universe,
            output_corners=output_corners,
        )
        for array in arrays:
            array.flags.writeable = False
        return arrays

    # ------------------------------------------------------------------ inference

    def evaluate(self, inputs) -> np.ndarray:
        """Crisp outputs for a batch of inputs; see :func:`evaluate`."""
        return evaluate(self.compiled, inputs)

    def firing_strengths(self, inputs) -> np.ndarray:
        """Rule strengths for a batch of inputs; see :func:`firing_strengths`."""
        return firing_strengths(self.compiled, inputs)


def load_rule_base(path: str | Path) -> RuleBase:
    """Read and validate a rule base from a YAML file; same as :meth:`RuleBase.from_yaml`."""
    return RuleBase.from_yaml(path)


# ---------------------------------------------------------------------------------------
# Parsing helpers
# ---------------------------------------------------------------------------------------


def _require_mapping(node: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise ValueError(f"{where}: expected a mapping, got {type(node).__name__}")
    return node


def _check_keys(node: Mapping, where: str, required: set[str], optional: set[str]) -> None:
    missing = sorted(required - set(node))
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    unknown = sorted(set(node) - required - optional, key=str)
    if unknown:
        raise ValueError(
            f"{where}: unknown key(s) {unknown}; allowed: {sorted(required | optional)}"
        )


def _variable_from_dict(node: Any, where: str) -> FuzzyVariable:
    node = _require_mapping(node, where)
    _check_keys(node, where, required={"name", "labels", "mfs"}, optional={"description"})
    where = f"{where} ({node['name']!r})"
    labels = node["labels"]
    if isinstance(labels, (str, bytes)) or not isinstance(labels, Sequence):
        raise ValueError(f"{where}: 'labels' must be a list, got {labels!r}")
    labels = tuple(labels)
    for label in labels:
        if not isinstance(label, str) or not label:
            raise ValueError(
                f"{where}: label {label!r} must be a non-empty string "
                "(quote it in YAML if it reads as a boolean or a number)"
            )
    mfs_node = _require_mapping(node["mfs"], f"{where}: mfs")
    for label in mfs_node:
        if label not in labels:
            raise ValueError(
                f"{where}: mfs: unknown label {label!r}; known labels: {list(labels)}"
            )
    mfs = []
    for label in labels:
        if label not in mfs_node:
            raise ValueError(f"{where}: mfs: missing membership function for label {label!r}")
        mf_node = _require_mapping(mfs_node[label], f"{where}: mfs[{label!r}]")
        _check_keys(mf_node, f"{where}: mfs[{label!r}]", required={"shape", "params"}, optional=set())
        params = mf_node["params"]
        try:
            mfs.append(MembershipFunction(label=label, shape=mf_node["shape"], params=params))
        except ValueError as error:
            raise ValueError(f"{where}: {error}") from None
    try:
        return FuzzyVariable(
            name=node["name"], labels=labels, mfs=tuple(mfs),
            description=str(node.get("description", "")),
        )
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None


def _flatten_table(node: Any, inputs: tuple[FuzzyVariable, ...], depth: int, where: str) -> list[str]:
    """The rule table as a flat list of output labels, C order, checking its shape."""
    var = inputs[depth]
    if isinstance(node, Mapping):
        for key in node:
            if key not in var.labels:
                raise ValueError(
                    f"{where}: unknown label {key!r} for input {var.name!r}; "
                    f"known labels: {list(var.labels)}"
                )
        missing = [label for label in var.labels if label not in node]
        if missing:
            raise ValueError(
                f"{where}: missing entry for {var.name}={missing[0]!r} "
                f"(missing: {missing}); every cell of the table needs a rule"
            )
        children = [node[label] for label in var.labels]
    elif isinstance(node, Sequence) and not isinstance(node, (str, bytes)):
        if len(node) != len(var.labels):
            raise ValueError(
                f"{where}: wrong table shape: expected {len(var.labels)} entries, one per "
                f"label of input {var.name!r} {list(var.labels)}, got {len(node)}"
            )
        children = list(node)
    else:
        raise ValueError(
            f"{where}: wrong table shape: expected a mapping or list over the labels of "
            f"input {var.name!r}, got {node!r}"
        )
    flat: list[str] = []
    for label, child in zip(var.labels, children):
        cell = f"{where}[{var.name}={label}]"
        if depth + 1 < len(inputs):
            flat.extend(_flatten_table(child, inputs, depth + 1, cell))
        elif child is None:
            raise ValueError(f"{cell}: missing entry (no consequent given)")
        elif not isinstance(child, str):
            raise ValueError(
                f"{cell}: wrong table shape: expected an output label, got {child!r}"
            )
        else:
            flat.append(child)
    return flat
