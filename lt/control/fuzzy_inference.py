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

Step 6 is the centroid that ``skfuzzy.control`` computes, so that the two agree to
rounding: scikit-fuzzy samples the output sets on ``resolution`` equally spaced points
of [-1, 1] (:attr:`RuleBase.universe`), adds the points where each output set's edge
crosses its cut to that grid, and integrates the aggregated set on these knots as a
piecewise linear function. The added knots are not a detail: leaving them out shifts
the centroid by up to about 1e-4. Every breakpoint must lie on the grid (checked at load
time) and is put into it exactly, so the aggregate is linear between the breakpoints
and the cut points except in a grid cell where one set's edge overtakes another's;
:func:`evaluate_one` integrates the same function in closed form over these pieces, the
chord over such a cell, rather than one grid cell at a time.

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

__all__ = ["CompiledRuleBase", "evaluate", "evaluate_one", "evaluate_into", "scratch_size", "firing_strengths",
           "UNIVERSE"]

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
    output_corners : ndarray of shape (n_out, 4)
        Trapezoid corners (a, b, c, d) of every output set, each on the grid.
    """

    input_corners: np.ndarray
    input_n_sets: np.ndarray
    rule_sets: np.ndarray
    rule_output: np.ndarray
    universe: np.ndarray
    output_corners: np.ndarray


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


@njit(cache=True, inline="always")
def _input_degrees(corners, n_sets, x, degrees):
    """degrees[i * max_sets + k] = the degree of x[i] (clipped to the universe) in input
    set k of input i; False if x has a NaN."""
    max_sets = corners.shape[1]
    for i in range(x.shape[0]):
        xi = x[i]
        if xi != xi:
            return False
        # Saturation: the universe is [-1, 1] and inputs beyond it count as its edge.
        xi = min(max(xi, _LOWER), _UPPER)
        for k in range(n_sets[i]):
            # Corners by element, not as row views: a view takes an atomic reference count.
            degrees[i * max_sets + k] = _degree(xi, corners[i, k, 0], corners[i, k, 1], corners[i, k, 2],
                                                corners[i, k, 3])
    return True


@njit(cache=True)
def _strengths_one(rb, x, strengths):
    """Fill ``strengths`` (n_rules,) for one input ``x`` (n_inputs,); False if x has a NaN."""
    corners, rule_sets = rb.input_corners, rb.rule_sets
    degrees = np.empty(x.shape[0] * corners.shape[1])
    if not _input_degrees(corners, rb.input_n_sets, x, degrees):
        return False
    max_sets = corners.shape[1]
    for r in range(rule_sets.shape[0]):
        w = 1.0
        for i in range(rule_sets.shape[1]):
            w = min(w, degrees[i * max_sets + rule_sets[r, i]])
        strengths[r] = w
    return True


@njit(cache=True)
def _cut_degree(x, a, b, c, d, cut):
    """min(cut, the trapezoid membership of x); scalars only, so a call costs no reference count."""
    v = _degree(x, a, b, c, d)
    return v if v < cut else cut


@njit(cache=True, inline="always")
def _aggregate(x, w, o_set, n_fired):
    """The aggregated set max_t min(cut_t, mu_t(x)) at x, over the sets that fire: set j's
    corners and cut are w[o_set + 5 j:o_set + 5 j + 5] (a, b, c, d, cut)."""
    y = 0.0
    for j in range(n_fired):
        o = o_set + 5 * j
        v = _cut_degree(x, w[o], w[o + 1], w[o + 2], w[o + 3], w[o + 4])
        y = y if y > v else v
    return y


@njit(cache=True, inline="always")
def _top_line(w, o_start, o_slope, n_fired, lam):
    """The set whose line (w[o_start + j] + lam w[o_slope + j]) is on top at lam: the
    largest value, then the largest slope, the first such in the order of the sets."""
    top, value, slope = -1, 0.0, 0.0
    for j in range(n_fired):
        v = w[o_start + j] + lam * w[o_slope + j]
        if top < 0 or v > value or (v == value and w[o_slope + j] > slope):
            top, value, slope = j, v, w[o_slope + j]
    return top


@njit(cache=True)
def _segment(x1, y1, x2, y2, area, moment):
    """Add the area and first moment of the line from (x1, y1) to (x2, y2)."""
    h = x2 - x1
    area += 0.5 * h * (y1 + y2)
    moment += h * (x1 * (2.0 * y1 + y2) + x2 * (y1 + 2.0 * y2)) / 6.0
    return area, moment


@njit(cache=True)
def evaluate_one(rb, x):
    """Crisp output for one input vector; the compiled single-point kernel (see
    ``evaluate_into``). Callable from other numba functions as well as from Python."""
    return evaluate_into(rb, x, np.empty(scratch_size(rb, x.shape[0])))


@njit(cache=True)
def scratch_size(rb, n_inputs):
    """The length of the scratch array of ``evaluate_into`` for ``n_inputs`` inputs."""
    return 2 * n_inputs * rb.input_corners.shape[1] + 2 * n_inputs + 13 * rb.output_corners.shape[0]


@njit(cache=True)
def evaluate_into(rb, x, scratch):
    """``evaluate_one`` in the caller's scratch array (float64, at least
    ``scratch_size(rb, x.shape[0])`` long; a shorter one is replaced by a new array):
    for a caller that evaluates at every sample, as the controller step does.

    Steps 2-5 of the module docstring, then the centroid of step 6 piece by piece:

    - the events are the corners of every output set that fires and the points where
      its edges cross its cut (scikit-fuzzy's added knots); between two events every
      cut set min(cut_t, mu_t) is linear, and the aggregate is their upper envelope;
    - where one line is on top from one event to the next, the sampled aggregate is that
      line, and its trapezoid sums over the grid cells are the line's exact integrals:
      one segment, whatever the number of grid points under it;
    - where another line overtakes it, at a point between two grid points, scikit-fuzzy's
      sampled aggregate is the chord of that grid cell: the cell is integrated as its
      chord, and the envelope goes on from the cell's far end.

    So the result is the integral of the same piecewise linear function as scikit-fuzzy's,
    in a few dozen segments instead of one per grid point; the two agree to rounding.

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
    # The record's arrays once: each read of an array field takes a reference count.
    corners_in, n_sets, rule_output = rb.input_corners, rb.input_n_sets, rb.rule_output
    u, corners = rb.universe, rb.output_corners
    max_sets = corners_in.shape[1]
    n_out = corners.shape[0]
    # One scratch array, in parts: the input degrees, each input's sets that hold (their
    # indices, their count, the one visited), the cuts, the events (four per output set
    # that fires), each such set's line on the current interval (start, slope) and its
    # value at the interval's end, and the corners and cut of each such set.
    o_fire = x.shape[0] * max_sets
    o_count = o_fire + x.shape[0] * max_sets
    o_at = o_count + x.shape[0]
    o_cut = o_at + x.shape[0]
    o_event = o_cut + n_out
    o_start = o_event + 4 * n_out
    o_slope = o_start + n_out
    o_end = o_slope + n_out
    o_set = o_end + n_out
    w = scratch if scratch.shape[0] >= o_set + 5 * n_out else np.empty(o_set + 5 * n_out)
    if not _input_degrees(corners_in, n_sets, x, w):
        return np.nan
    for t in range(n_out):
        w[o_cut + t] = 0.0
    # Only the rules whose antecedents all hold fire: the others have strength 0 and
    # leave every cut as it is. The rules are the whole table in C order, so a rule's
    # index follows from its sets; the sets of each input with a nonzero degree are
    # listed, and every combination of them visited, the last input fastest.
    n_inputs = x.shape[0]
    for i in range(n_inputs):
        count = 0
        for k in range(n_sets[i]):
            if w[i * max_sets + k] > 0.0:
                w[o_fire + i * max_sets + count] = k
                count += 1
        if count == 0:
            return 0.0
        w[o_count + i] = count
        w[o_at + i] = 0
    while True:
        r = 0
        strength = 1.0
        for i in range(n_inputs):
            k = int(w[o_fire + i * max_sets + int(w[o_at + i])])
            r = r * n_sets[i] + k
            strength = min(strength, w[i * max_sets + k])
        t = o_cut + rule_output[r]
        w[t] = max(w[t], strength)
        i = n_inputs - 1
        while i >= 0:
            w[o_at + i] += 1
            if w[o_at + i] < w[o_count + i]:
                break
            w[o_at + i] = 0
            i -= 1
        if i < 0:
            break
    # The sets that fire, in their order, each as (a, b, c, d, cut): the envelope below
    # visits only these.
    n_fired = 0
    for t in range(n_out):
        cut = w[o_cut + t]
        if cut > 0.0:
            o = o_set + 5 * n_fired
            for i in range(4):
                w[o + i] = corners[t, i]
            w[o + 4] = cut
            n_fired += 1
    n_events = 0
    for j in range(n_fired):
        o = o_set + 5 * j
        a, b, c, d, cut = w[o], w[o + 1], w[o + 2], w[o + 3], w[o + 4]
        w[o_event + n_events] = a
        w[o_event + n_events + 1] = d
        n_events += 2
        if cut < 1.0:
            # Where the set's edges cross its cut: scikit-fuzzy adds these to the grid.
            if b > a:
                w[o_event + n_events] = a + cut * (b - a)
                n_events += 1
            if d > c:
                w[o_event + n_events] = d - cut * (d - c)
                n_events += 1
        else:
            w[o_event + n_events] = b
            w[o_event + n_events + 1] = c
            n_events += 2
    # Some rule fires (each input has a set that holds), so some cut is positive and
    # there are at least four events.
    events = w[o_event:o_event + n_events]
    insertion_sort(events, n_events)
    u0 = u[0]
    step = u[1] - u0
    last = u.shape[0] - 1
    area = 0.0
    moment = 0.0
    # Each set's value at the start of the first interval; then at the start of each
    # interval, its value at the end of the last one, the same point.
    for j in range(n_fired):
        o = o_set + 5 * j
        w[o_end + j] = _cut_degree(events[0], w[o], w[o + 1], w[o + 2], w[o + 3], w[o + 4])
    for k in range(n_events - 1):
        e0, e1 = events[k], events[k + 1]
        if not e1 > e0:
            continue
        # Each set's line on [e0, e1] in lam = (x - e0) / (e1 - e0), and the aggregate at both ends.
        y1 = 0.0
        y2 = 0.0
        for j in range(n_fired):
            o = o_set + 5 * j
            v0 = w[o_end + j]
            v1 = _cut_degree(e1, w[o], w[o + 1], w[o + 2], w[o + 3], w[o + 4])
            w[o_start + j] = v0
            w[o_slope + j] = v1 - v0
            w[o_end + j] = v1
            y1 = y1 if y1 > v0 else v0
            y2 = y2 if y2 > v1 else v1
        lam = 0.0
        x1 = e0
        top = _top_line(w, o_start, o_slope, n_fired, lam)
        while True:
            # The first point after lam where a steeper line overtakes the top one. One
            # that rounding puts at or before lam is on top already. Each pass switches to
            # a steeper line or moves x1 one grid cell on: the walk ends.
            slope = w[o_slope + top]
            cross, over = 1.0, -1
            for j in range(n_fired):
                if w[o_slope + j] > slope:
                    at = (w[o_start + top] - w[o_start + j]) / (w[o_slope + j] - slope)
                    if at < cross:
                        cross, over = at, j
            if over < 0:
                break
            if not cross > lam:
                top = over
                continue
            # The grid cell [u_g, u_g+1) holding the crossing, within [e0, e1]: up to it
            # the top line, over it the chord.
            xc = max(e0 + cross * (e1 - e0), x1)
            g = min(max(int((xc - u0) / step), 0), last - 1)
            while g < last - 1 and u[g + 1] <= xc:
                g += 1
            while g > 0 and u[g] > xc:
                g -= 1
            left = u[g] if u[g] > e0 else e0
            right = u[g + 1] if u[g + 1] < e1 else e1
            if left > x1:
                y = _aggregate(left, w, o_set, n_fired)
                area, moment = _segment(x1, y1, left, y, area, moment)
                x1, y1 = left, y
            if not right < e1:
                break
            y = _aggregate(right, w, o_set, n_fired)
            area, moment = _segment(x1, y1, right, y, area, moment)
            x1, y1 = right, y
            lam = (right - e0) / (e1 - e0)
            top = _top_line(w, o_start, o_slope, n_fired, lam)
        area, moment = _segment(x1, y1, e1, y2, area, moment)
    if area <= 0.0:
        return 0.0
    return moment / area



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
