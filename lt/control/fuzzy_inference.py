"""Exact, compiled Mamdani inference on a compiled rule base (``RuleBase.compiled``).

Inference for one input vector ``x`` on the normalised universe [-1, 1]:

1. ``x`` is clipped to [-1, 1]: inputs beyond the universe saturate, as in a scaled
   fuzzy controller whose input gains map the useful range onto the universe.
2. The membership degree of each input in each of its sets is computed analytically
   from the corners of its triangle or trapezoid.
3. A rule's strength is the minimum of its antecedents' degrees (AND = min).
4. The cut of an output set is the largest strength of the rules that conclude it.
5. The output fuzzy set is ``max_t min(cut_t, mu_t(y))`` (min implication, max
   aggregation).
6. The crisp output is its centroid.

Step 6 is computed the way ``skfuzzy.control`` computes it, so that the two agree to
rounding: the output sets are sampled on ``resolution`` equally spaced points of
[-1, 1] (:attr:`RuleBase.universe`); the points where each output set's edge crosses its
cut are added to that grid; the aggregated set is evaluated on these knots and
integrated exactly as a piecewise linear function. The added knots are not a detail:
leaving them out shifts the centroid by up to about 1e-4. Every breakpoint must lie on
the grid (checked at load time) and is put into it exactly, so the analytic membership
degrees of step 2 are what scikit-fuzzy's interpolation of the sampled membership
functions gives on the same grid.

When no rule fires (every cut is zero, so the output set is empty) the output is 0, the
neutral value of the normalised universe: the fuzzy channel then asks for no action,
which is also what it asks for at zero error, and a simulation loop keeps running on a
finite number instead of failing (scikit-fuzzy raises here). With the shipped rule bases
this cannot happen: neighbouring sets overlap so that the degrees of every input sum to
one, and every cell of the rule table holds a rule, so some rule fires with strength at
least 1/2 everywhere. A NaN input gives a NaN output.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from lt.rotations import insertion_sort

__all__ = ["CompiledRuleBase", "evaluate", "evaluate_one", "firing_strengths", "UNIVERSE"]

UNIVERSE = (-1.0, 1.0)
"""The normalised universe shared by every input and output."""
_LOWER, _UPPER = UNIVERSE


class CompiledRuleBase(NamedTuple):
    """The arrays the compiled kernels work on (read-only; build with ``RuleBase.compiled``).

    Attributes
    ----------
    input_corners : ndarray of shape (n_inputs, max_sets, 4)
        Trapezoid corners (a, b, c, d) of every input set; unused slots are NaN.
    input_n_sets : ndarray of int64, shape (n_inputs,)
    rule_sets : ndarray of int64, shape (n_rules, n_inputs)
        The antecedent set of each input, per rule; rules in C order of the table.
    rule_output : ndarray of int64, shape (n_rules,)
        The consequent output set, per rule.
    universe : ndarray of shape (resolution,)
        The output grid on [-1, 1] (``RuleBase.universe``).
    output_samples : ndarray of shape (n_out, resolution)
        The output membership functions sampled on ``universe``.
    output_corners : ndarray of shape (n_out, 4)
    output_support : ndarray of int64, shape (n_out, 2)
        First and last grid index of a range that contains each output set's support.
    """

    input_corners: np.ndarray
    input_n_sets: np.ndarray
    rule_sets: np.ndarray
    rule_output: np.ndarray
    universe: np.ndarray
    output_samples: np.ndarray
    output_corners: np.ndarray
    output_support: np.ndarray


# ---------------------------------------------------------------------------------------
# Compiled kernels: one implementation, called per point from Python batches and from
# numba simulation loops alike.
# ---------------------------------------------------------------------------------------


@njit(cache=True)
def _degree(x, a, b, c, d):
    """Trapezoid membership of a scalar x; the strict tests let a == b or c == d be shoulders."""
    if x < a or x > d:
        return 0.0
    if x < b:
        return (x - a) / (b - a)
    if x <= c:
        return 1.0
    return (d - x) / (d - c)


@njit(cache=True)
def _strengths_one(rb, x, strengths):
    """Fill ``strengths`` (n_rules,) for one input ``x`` (n_inputs,); False if x has a NaN."""
    n_inputs = x.shape[0]
    # The record's arrays are read once, and corners by element, not as row views: each
    # read of an array field or a view takes an atomic reference count.
    corners, n_sets, rule_sets = rb.input_corners, rb.input_n_sets, rb.rule_sets
    degrees = np.empty((n_inputs, corners.shape[1]))
    for i in range(n_inputs):
        xi = x[i]
        if xi != xi:
            return False
        # Saturation: the universe is [-1, 1] and inputs beyond it count as its edge.
        xi = min(max(xi, _LOWER), _UPPER)
        for k in range(n_sets[i]):
            degrees[i, k] = _degree(xi, corners[i, k, 0], corners[i, k, 1], corners[i, k, 2], corners[i, k, 3])
    for r in range(rule_sets.shape[0]):
        w = 1.0
        for i in range(n_inputs):
            w = min(w, degrees[i, rule_sets[r, i]])
        strengths[r] = w
    return True


@njit(cache=True)
def _trapezoids(grid, y, start, end, x1, y1, area, moment):
    """Add the trapezoids of the grid points start..end-1 of (grid, y) after (x1, y1) to
    the area and first moment of a piecewise linear function; a tight loop with no
    knot to test."""
    for i in range(start, end):
        xg = grid[i]
        y2 = y[i]
        h = xg - x1
        area += 0.5 * h * (y1 + y2)
        moment += h * (x1 * (2.0 * y1 + y2) + xg * (y1 + 2.0 * y2)) / 6.0
        x1 = xg
        y1 = y2
    return x1, y1, area, moment


@njit(cache=True)
def _centroid(rb, cuts):
    """Centroid of max_t min(cut_t, mu_t) on scikit-fuzzy's knots; 0 when it is empty."""
    u = rb.universe
    samples = rb.output_samples
    corners = rb.output_corners
    support = rb.output_support
    n_out = cuts.shape[0]
    active = np.empty(n_out, dtype=np.int64)
    knots = np.empty(2 * n_out)
    n_active = 0
    n_knots = 0
    lo = u.shape[0]
    hi = -1
    for t in range(n_out):
        cut = cuts[t]
        if cut > 0.0:
            active[n_active] = t
            n_active += 1
            lo = min(lo, support[t, 0])
            hi = max(hi, support[t, 1])
            # Where the set's edges cross its cut: scikit-fuzzy adds these to the grid.
            # At cut == 1 they are corners, which lie on the grid already.
            if cut < 1.0:
                a, b, c, d = corners[t, 0], corners[t, 1], corners[t, 2], corners[t, 3]
                if b > a:
                    knots[n_knots] = a + cut * (b - a)
                    n_knots += 1
                if d > c:
                    knots[n_knots] = d - cut * (d - c)
                    n_knots += 1
    if n_active == 0:
        return 0.0
    insertion_sort(knots, n_knots)

    # The aggregated set on the grid, one output set at a time and over its support
    # only (it is 0 elsewhere, and the aggregate is never below 0): min and max are
    # exact, so neither the order nor the skipped zeros change a bit, and the loop over
    # views (indices from 0, no negative-index wraparound) compiles to branch-free code.
    y = np.zeros(hi + 1 - lo)
    for q in range(n_active):
        t = active[q]
        cut = cuts[t]
        first, last = support[t, 0], support[t, 1]
        row = samples[t, first:last + 1]
        part = y[first - lo:last + 1 - lo]
        for i in range(row.shape[0]):
            v = row[i]
            v = v if v < cut else cut
            part[i] = part[i] if part[i] > v else v
    grid = u[lo:hi + 1]
    m = grid.shape[0]
    x1 = grid[0]
    y1 = y[0]
    area = 0.0
    moment = 0.0
    i = 1
    for k in range(n_knots):
        x2 = knots[k]
        if not x2 < grid[m - 1]:
            break
        # The grid points up to the knot, then the knot inside its cell (i - 1, i): the
        # same trapezoids in the same order as one walk testing for a knot at every point.
        end = i
        while grid[end] <= x2:
            end += 1
        x1, y1, area, moment = _trapezoids(grid, y, i, end, x1, y1, area, moment)
        i = end
        j = lo + i
        s = (x2 - u[j - 1]) / (u[j] - u[j - 1])
        y2 = 0.0
        for q in range(n_active):
            t = active[q]
            v = samples[t, j - 1] + s * (samples[t, j] - samples[t, j - 1])
            y2 = max(y2, min(v, cuts[t]))
        h = x2 - x1
        area += 0.5 * h * (y1 + y2)
        moment += h * (x1 * (2.0 * y1 + y2) + x2 * (y1 + 2.0 * y2)) / 6.0
        x1 = x2
        y1 = y2
    x1, y1, area, moment = _trapezoids(grid, y, i, m, x1, y1, area, moment)
    if area <= 0.0:
        return 0.0
    return moment / area


@njit(cache=True)
def evaluate_one(rb, x):
    """Crisp output for one input vector; the compiled single-point kernel.

    Callable from other numba functions (a simulation loop) as well as from Python.

    Parameters
    ----------
    rb : CompiledRuleBase
        ``RuleBase.compiled``.
    x : ndarray of float64, shape (n_inputs,)
        Normalised inputs, clipped to [-1, 1] here. The length is not checked.

    Returns
    -------
    float
        The centroid on [-1, 1]; 0 when no rule fires; NaN if ``x`` holds a NaN.
    """
    strengths = np.empty(rb.rule_sets.shape[0])
    if not _strengths_one(rb, x, strengths):
        return np.nan
    cuts = np.zeros(rb.output_samples.shape[0])
    rule_output = rb.rule_output
    for r in range(strengths.shape[0]):
        t = rule_output[r]
        cuts[t] = max(cuts[t], strengths[r])
    return _centroid(rb, cuts)


@njit(cache=True)
def _evaluate_many(rb, inputs, out):
    for n in range(inputs.shape[0]):
        out[n] = evaluate_one(rb, inputs[n])


@njit(cache=True)
def _strengths_many(rb, inputs, out):
    for n in range(inputs.shape[0]):
        if not _strengths_one(rb, inputs[n], out[n]):
            out[n, :] = np.nan


def _as_batch(rb: CompiledRuleBase, inputs) -> np.ndarray:
    batch = np.ascontiguousarray(inputs, dtype=np.float64)
    n_inputs = rb.input_n_sets.shape[0]
    if batch.ndim != 2 or batch.shape[1] != n_inputs:
        raise ValueError(
            f"inputs must have shape (n, {n_inputs}), got {batch.shape}"
        )
    return batch


def evaluate(rb: CompiledRuleBase, inputs) -> np.ndarray:
    """Crisp outputs of the rule base for a batch of inputs.

    Min for AND, min implication, max aggregation, centroid on scikit-fuzzy's knots
    (module docstring); :func:`evaluate_one` applied to every row.

    Parameters
    ----------
    rb : CompiledRuleBase
        ``RuleBase.compiled``.
    inputs : array-like of shape (n, n_inputs)
        Normalised inputs, dimensionless. Values beyond [-1, 1] saturate: they are
        clipped to the universe, as in a scaled fuzzy controller.

    Returns
    -------
    ndarray of shape (n,)
        Normalised outputs in [-1, 1]; 0 where no rule fires, NaN where a row has a NaN.
    """
    batch = _as_batch(rb, inputs)
    out = np.empty(batch.shape[0])
    _evaluate_many(rb, batch, out)
    return out


def firing_strengths(rb: CompiledRuleBase, inputs) -> np.ndarray:
    """Strength of every rule for a batch of inputs.

    Parameters
    ----------
    rb : CompiledRuleBase
    inputs : array-like of shape (n, n_inputs)
        Normalised inputs; clipped to [-1, 1] as in :func:`evaluate`.

    Returns
    -------
    ndarray of shape (n, n_rules)
        Rule strengths in [0, 1], rules in C order of the table (``RuleBase.rules``).
        All zero in a row means no rule fires there; NaN rows for NaN inputs.
    """
    batch = _as_batch(rb, inputs)
    out = np.empty((batch.shape[0], rb.rule_sets.shape[0]))
    _strengths_many(rb, batch, out)
    return out
