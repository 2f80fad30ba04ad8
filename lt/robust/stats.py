"""Statistics of a robustness study: success rates with exact intervals, percentiles,
degradation curves, a 2-D success map and which drawn parameters the outcome depends on.

Every function takes the rows of ``lt.robust.batch.load_rows`` (one per draw, with the
columns ``lt.robust.batch`` lists) and returns a tidy DataFrame, one row per robot x controller (x bin).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
from scipy import stats

__all__ = ["clopper_pearson", "success_rates", "percentiles", "degradation_curve", "success_map", "lock_map",
           "bin_index", "partial_rank_correlation", "prcc_p_value", "sensitivity", "covering_edges", "map_edges",
           "MASS_EDGES", "AMPLITUDE_EDGES"]

GROUP = ["robot", "ctrl"]


def clopper_pearson(successes, trials, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """The exact (Clopper-Pearson) two-sided interval of a binomial proportion.

    Parameters
    ----------
    successes, trials : int or array-like of int, same shape
        0 <= successes <= trials, trials >= 1.
    confidence : float
        In (0, 1).

    Returns
    -------
    low, high : ndarray of the input's shape
        The alpha/2 quantile of Beta(k, n - k + 1) and the 1 - alpha/2 quantile of
        Beta(k + 1, n - k), with low = 0 at k = 0 and high = 1 at k = n.
    """
    k = np.asarray(successes)
    n = np.asarray(trials)
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if np.any(n < 1) or np.any(k < 0) or np.any(k > n) or np.any(k != np.round(k)) or np.any(n != np.round(n)):
        raise ValueError(f"need integers 0 <= successes <= trials and trials >= 1, got {k} of {n}")
    k = k.astype(float)
    n = n.astype(float)
    alpha = 1.0 - confidence
    with np.errstate(invalid="ignore"):
        low = np.where(k > 0, stats.beta.ppf(alpha / 2, k, n - k + 1), 0.0)
        high = np.where(k < n, stats.beta.ppf(1 - alpha / 2, k + 1, n - k), 1.0)
    return low, high


def _rate_columns(frame: pd.DataFrame, confidence: float) -> pd.DataFrame:
    low, high = clopper_pearson(frame["successes"].to_numpy(), frame["n"].to_numpy(), confidence)
    return frame.assign(rate=frame["successes"] / frame["n"], ci_low=low, ci_high=high)


def success_rates(rows: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Per robot x controller: draws ``n``, ``successes``, ``rate`` and its exact interval."""
    grouped = rows.groupby(GROUP, sort=True)["success"].agg(n="size", successes="sum").reset_index()
    return _rate_columns(grouped, confidence)


def percentiles(rows: pd.DataFrame, columns: Sequence[str] = ("rmse_after_angles_mrad", "miss_rms_mm"),
                q: Sequence[float] = (50, 95, 99)) -> pd.DataFrame:
    """Percentiles ``<column>_p<q>`` per robot x controller over the draws that ended ``ok``.

    A draw that stopped early has no error after the transient; ``n_ok`` says how many
    draws the percentiles rest on (the success rate counts the others as failures).
    """
    out = []
    for (robot, ctrl), group in rows.groupby(GROUP, sort=True):
        ok = group[group["status"] == "ok"]
        record = {"robot": robot, "ctrl": ctrl, "n": len(group), "n_ok": len(ok)}
        for column in columns:
            values = ok[column].to_numpy(dtype=float)
            values = values[np.isfinite(values)]
            for p in q:
                record[f"{column}_p{p:g}"] = float(np.percentile(values, p)) if values.size else np.nan
        out.append(record)
    return pd.DataFrame(out)


def bin_index(values: np.ndarray, edges) -> np.ndarray:
    """The bin of each value between increasing ``edges`` (the last bin closed); -1 outside
    them or for a value that is not finite."""
    edges = np.asarray(edges, dtype=float)
    if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError(f"bin edges must be increasing, at least two, got {edges}")
    index = np.searchsorted(edges, values, side="right") - 1
    index[values == edges[-1]] = edges.size - 2          # the last bin is closed
    index[(values < edges[0]) | (values > edges[-1]) | ~np.isfinite(values)] = -1
    return index


def degradation_curve(rows: pd.DataFrame, column: str = "level", edges=(0.0, 0.2, 0.4, 0.6, 0.8, 1.0),
                      confidence: float = 0.95) -> pd.DataFrame:
    """Success against an uncertainty measure, per robot x controller and bin of ``column``.

    ``column`` is ``level`` (the draw's uncertainty level) or any ``p_<parameter>``;
    each row has the bin's ``low`` and ``high`` edges, ``n``, ``successes``, ``rate`` and
    its Clopper-Pearson interval. Empty bins are left out.
    """
    if column not in rows:
        raise ValueError(f"degradation_curve: no column {column!r}; known: {', '.join(rows.columns)}")
    edges = np.asarray(edges, dtype=float)
    index = bin_index(rows[column].to_numpy(dtype=float), edges)
    frame = rows.assign(_bin=index)
    frame = frame[frame["_bin"] >= 0]
    grouped = frame.groupby([*GROUP, "_bin"], sort=True)["success"].agg(n="size", successes="sum").reset_index()
    grouped.insert(2, "low", edges[grouped["_bin"]])
    grouped.insert(3, "high", edges[grouped["_bin"] + 1])
    return _rate_columns(grouped.drop(columns="_bin"), confidence)


#: The default cells of the maps: the platform's mass and the vibration amplitude, x nominal.
MASS_EDGES = (0.7, 0.85, 1.0, 1.15, 1.3)
AMPLITUDE_EDGES = (0.0, 0.5, 1.0, 1.5, 2.0)


def _map_groups(rows: pd.DataFrame, x: str, y: str, x_edges, y_edges, caller: str):
    """The rows grouped by robot x controller and 2-D cell, and a function that turns the
    aggregated groups into the map's table (cell edges in place of the cell indices)."""
    for column in (x, y):
        if column not in rows:
            raise ValueError(f"{caller}: no column {column!r}; known: {', '.join(rows.columns)}")
    x_edges = np.asarray(x_edges, dtype=float)
    y_edges = np.asarray(y_edges, dtype=float)
    frame = rows.assign(_x=bin_index(rows[x].to_numpy(dtype=float), x_edges),
                        _y=bin_index(rows[y].to_numpy(dtype=float), y_edges))
    frame = frame[(frame["_x"] >= 0) & (frame["_y"] >= 0)]

    def table(grouped: pd.DataFrame) -> pd.DataFrame:
        grouped = grouped.reset_index()
        edges = grouped.assign(x_low=x_edges[grouped["_x"]], x_high=x_edges[grouped["_x"] + 1],
                               y_low=y_edges[grouped["_y"]], y_high=y_edges[grouped["_y"] + 1])
        values = [c for c in grouped.columns if c not in (*GROUP, "_x", "_y")]
        return edges[[*GROUP, "x_low", "x_high", "y_low", "y_high", *values]]

    return frame.groupby([*GROUP, "_x", "_y"], sort=True), table


def covering_edges(values, edges) -> tuple[float, ...]:
    """``edges`` when they contain every finite value, else as many equal bins over the
    range that contains both the edges and the values (a study drawn over other ranges
    than the default ones loses no draw from a map)."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    low, high = float(edges[0]), float(edges[-1])
    if not len(values) or (values.min() >= low and values.max() <= high):
        return tuple(float(e) for e in edges)
    return tuple(np.linspace(min(low, values.min()), max(high, values.max()), len(edges)).tolist())


#: The default map cells of each default map axis.
_DEFAULT_EDGES = {"p_mass_scale": MASS_EDGES, "p_dist_amp_scale": AMPLITUDE_EDGES}


def map_edges(rows: pd.DataFrame, x: str = "p_mass_scale", y: str = "p_dist_amp_scale") -> tuple[tuple, tuple]:
    """The maps' cell edges on x and y: the default ones (``MASS_EDGES``,
    ``AMPLITUDE_EDGES``), widened to cover every draw (``covering_edges``); for another
    column, four equal bins over its values."""
    out = []
    for column in (x, y):
        if column not in rows:
            raise ValueError(f"map_edges: no column {column!r}; known: {', '.join(rows.columns)}")
        values = rows[column].to_numpy(dtype=float)
        finite = values[np.isfinite(values)]
        default = _DEFAULT_EDGES.get(column) or ((tuple(np.linspace(finite.min(), finite.max(), 5)) if len(finite)
                                                  else (0.0, 1.0)))
        out.append(covering_edges(values, default))
    return out[0], out[1]


def success_map(rows: pd.DataFrame, x: str = "p_mass_scale", y: str = "p_dist_amp_scale",
                x_edges=None, y_edges=None, confidence: float = 0.95) -> pd.DataFrame:
    """Success rate on a 2-D grid of two drawn parameters (default: mass mismatch x
    disturbance amplitude), per robot x controller; columns ``x_low, x_high, y_low,
    y_high, n, successes, rate, ci_low, ci_high``. Empty cells are left out. The edges
    default to ``map_edges``."""
    x_edges, y_edges = _edges(rows, x, y, x_edges, y_edges)
    groups, table = _map_groups(rows, x, y, x_edges, y_edges, "success_map")
    return _rate_columns(table(groups["success"].agg(n="size", successes="sum")), confidence)


def lock_map(rows: pd.DataFrame, x: str = "p_mass_scale", y: str = "p_dist_amp_scale",
             x_edges=None, y_edges=None) -> pd.DataFrame:
    """The median time in lock (``lock_fraction``) of the draws that finished, on the grid
    of ``success_map`` (the edges of every draw, not only the finished ones); columns
    ``x_low, x_high, y_low, y_high, rate, n`` (``rate`` the median, a fraction; ``n`` the
    draws that finished). Empty cells are left out."""
    x_edges, y_edges = _edges(rows, x, y, x_edges, y_edges)
    groups, table = _map_groups(rows[rows["status"] == "ok"], x, y, x_edges, y_edges, "lock_map")
    return table(groups["lock_fraction"].agg(rate="median", n="size"))


def _edges(rows, x, y, x_edges, y_edges):
    if x_edges is None or y_edges is None:
        default_x, default_y = map_edges(rows, x, y)
        x_edges = default_x if x_edges is None else x_edges
        y_edges = default_y if y_edges is None else y_edges
    return x_edges, y_edges


def partial_rank_correlation(inputs: np.ndarray, output: np.ndarray) -> np.ndarray:
    """The partial rank correlation coefficient (PRCC) of the output with each input.

    The correlation of the ranks of input j and of the output once the ranks of every
    other input are accounted for linearly: the standard measure of which uncertain
    parameters a Monte Carlo outcome depends on when the parameters are not independent.
    Here they all move further from nominal with the draw's uncertainty level, so a plain
    rank correlation credits every one-sided parameter with the effect of the others.
    Computed from the inverse P of the rank correlation matrix: -P[j, y] / sqrt(P[j, j] P[y, y]).

    Parameters
    ----------
    inputs : array-like of shape (n, k)
        One column per parameter, each with at least two distinct values.
    output : array-like of shape (n,)

    Returns
    -------
    ndarray of shape (k,)
        Coefficients in [-1, 1]; NaN for all when the output is constant or when the ranks
        of the inputs and the output are linearly dependent.

    Raises
    ------
    ValueError
        For shapes that do not match, non-finite values, a constant input, or fewer than
        k + 3 samples.
    """
    X = np.asarray(inputs, dtype=float)
    y = np.asarray(output, dtype=float)
    if X.ndim != 2 or y.shape != (X.shape[0],):
        raise ValueError(f"need inputs (n, k) and output (n,), got {X.shape} and {y.shape}")
    n, k = X.shape
    if n < k + 3:
        raise ValueError(f"partial rank correlation of {k} inputs needs at least {k + 3} samples, got {n}")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
        raise ValueError("partial rank correlation needs finite inputs and output")
    constant = [j for j in range(k) if np.ptp(X[:, j]) == 0]
    if constant:
        raise ValueError(f"partial rank correlation: input column(s) {constant} are constant")
    if np.ptp(y) == 0:
        return np.full(k, np.nan)
    ranks = np.column_stack([stats.rankdata(X[:, j]) for j in range(k)] + [stats.rankdata(y)])
    C = np.corrcoef(ranks, rowvar=False)
    if np.linalg.cond(C) > 1e12:
        # One rank column is a linear combination of the others (an input that is a
        # function of the others, or an output that is one of the inputs'): no partial
        # correlation is defined.
        return np.full(k, np.nan)
    P = np.linalg.inv(C)
    return np.clip(-P[:k, k] / np.sqrt(np.diag(P)[:k] * P[k, k]), -1.0, 1.0)


def prcc_p_value(r, n: int, k: int):
    """Two-sided p-value of a partial correlation r from n samples with k inputs (k - 1
    controlled for), under independence: t = r sqrt(df / (1 - r^2)) with df = n - 1 - k
    Student-t degrees of freedom (the test of a partial correlation coefficient)."""
    df = n - 1 - k
    if df < 1:
        raise ValueError(f"prcc_p_value: {n} samples leave no degree of freedom for {k} inputs")
    r = np.clip(np.asarray(r, dtype=float), -1.0, 1.0)
    with np.errstate(divide="ignore"):
        t = np.abs(r) * np.sqrt(df / (1.0 - r * r))
    return 2.0 * stats.t.sf(t, df)


def sensitivity(rows: pd.DataFrame, output: str = "lock_fraction", parameters: Sequence[str] | None = None,
                min_draws: int = 30) -> pd.DataFrame:
    """Which drawn parameters ``output`` depends on, per robot x controller: the partial
    rank correlation over the draws that finished.

    Parameters
    ----------
    rows : the study's rows
    output : str
        A metric column, by default the time in lock.
    parameters : sequence of str, optional
        The ``p_<parameter>`` columns; by default every one that varies in the study.
    min_draws : int
        A cell with fewer finished draws is left out.

    Returns
    -------
    DataFrame
        ``robot, ctrl, parameter`` (without its ``p_``), ``n`` (finished draws),
        ``prcc`` and its two-sided ``p_value`` (``prcc_p_value``), one row per cell
        and parameter. The coefficient measures a monotone dependence: an effect that
        grows on either side of nominal can show as none.
    """
    if output not in rows:
        raise ValueError(f"sensitivity: no column {output!r}; known: {', '.join(rows.columns)}")
    if parameters is None:
        parameters = [c for c in rows.columns if c.startswith("p_") and rows[c].nunique() > 1]
    missing = [c for c in parameters if c not in rows]
    if missing:
        raise ValueError(f"sensitivity: no column(s) {missing}; known: {', '.join(rows.columns)}")
    out = []
    for (robot, ctrl), cell in rows[rows["status"] == "ok"].groupby(GROUP, sort=True):
        cell = cell[np.isfinite(cell[output].to_numpy(dtype=float))]
        varying = [c for c in parameters if cell[c].nunique() > 1]
        if len(cell) < max(min_draws, len(varying) + 3):
            continue
        coefficients = partial_rank_correlation(cell[varying].to_numpy(dtype=float),
                                                cell[output].to_numpy(dtype=float))
        p_values = prcc_p_value(coefficients, len(cell), len(varying))
        out += [{"robot": robot, "ctrl": ctrl, "parameter": c.removeprefix("p_"), "n": len(cell), "prcc": float(r),
                 "p_value": float(p)} for c, r, p in zip(varying, coefficients, p_values)]
    return pd.DataFrame(out, columns=[*GROUP, "parameter", "n", "prcc", "p_value"])
