"""A fair search of each scheme's gains: same task, limits, budget and seeds for every one.

The hand tuning (``lt.control.tuning``) gives every scheme the same 2 Hz bandwidth, too
slow to reject the 5 Hz floor vibration. Here each scheme gets its best gains instead,
found by scipy's differential evolution on one tuning task that no evaluation uses
(``conf/task/tuning.yaml``), under the floor vibration, with the force limits, the
realistic sensors and the model mismatch of the evaluations.

Search variables
    z_j = log10 of a multiplier on the hand-tuned gain g_j: the gain becomes g_j 10^z_j
    (a per-axis gain keeps its axis ratios, which carry the robot's mass scaling). z = 0
    is the hand tuning; it is the first member of the initial population, so the search
    can only improve on it. The box per scheme is in ``conf/tune_config.yaml``.

Objective (to minimise, mm)
    J = e_rms + w_sat c + w_noise n_tau, where
    e_rms is the RMS pose error after the transient, pooled over every axis, each angle
    turned into a length at the beam range (rad x m) and positions taken as they are,
    in mm; c is the fraction of samples whose forces were clipped; n_tau (N) the RMS
    sample-to-sample change of the actuator forces, which at 1 kHz is dominated by the
    sensor noise a law passes on (and by chattering). A run that does not finish scores
    J = failure (2 - t_stop / T): worse than any finished run and better the longer it
    lasted, so the search still sees a slope.

Budget and seeds
    Every robot x scheme gets the same number of simulations (``budget``), the same
    population size and the same seed: the same sensor-noise sequence, the same drawn
    model mismatch and the same differential-evolution random stream.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from lt.config import nonnegative

__all__ = ["SearchSpace", "Weights", "Score", "score_run", "scaled_gains", "TuneOutcome", "search_gains",
           "spaces_from_config"]

POSITION_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class SearchSpace:
    """The gains one scheme's search moves, as log10 multipliers on the hand tuning.

    Parameters
    ----------
    scheme : str
    names : tuple of str
        Gain names of the scheme (``conf/ctrl/<scheme>.yaml``).
    lower, upper : tuple of float
        Bounds of z_j = log10(multiplier); lower < 0 < upper, so the hand tuning is inside.
    """

    scheme: str
    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self):
        where = f"tune.space.{self.scheme}"
        if not self.names:
            raise ValueError(f"{where} must name at least one gain")
        if not len(self.names) == len(self.lower) == len(self.upper):
            raise ValueError(f"{where}: one [lower, upper] per gain")
        for name, lo, hi in zip(self.names, self.lower, self.upper):
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < 0 < hi):
                raise ValueError(f"{where}.{name} must be [lower, upper] with lower < 0 < upper (log10), "
                                 f"got [{lo}, {hi}]")

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return list(zip(self.lower, self.upper))

    @property
    def dim(self) -> int:
        return len(self.names)


def spaces_from_config(cfg: Mapping) -> dict[str, SearchSpace]:
    """``tune.space``: {scheme: {gain: [lower, upper]}} as SearchSpaces."""
    out = {}
    for scheme, gains in dict(cfg).items():
        gains = dict(gains)
        for name, pair in gains.items():
            if len(pair) != 2:
                raise ValueError(f"tune.space.{scheme}.{name} must be [lower, upper], got {pair!r}")
        out[str(scheme)] = SearchSpace(str(scheme), tuple(gains), tuple(float(p[0]) for p in gains.values()),
                                       tuple(float(p[1]) for p in gains.values()))
    return out


@dataclass(frozen=True)
class Weights:
    """The objective's weights (module docstring).

    saturation_mm : mm charged for a run clipped at every sample (w_sat).
    force_noise_mm_per_n : mm charged per N of RMS sample-to-sample force change (w_noise).
    failure_mm : the score scale of a run that did not finish.
    beam_range_m : the range at which an angle error becomes a length, m.
    transient_s : errors count from here on, s.
    """

    saturation_mm: float = 10.0
    force_noise_mm_per_n: float = 0.1
    failure_mm: float = 1000.0
    beam_range_m: float = 1.0
    transient_s: float = 1.5

    def __post_init__(self):
        for key in ("saturation_mm", "force_noise_mm_per_n", "failure_mm", "beam_range_m", "transient_s"):
            nonnegative(getattr(self, key), f"tune.weights.{key}")
        if not self.failure_mm > 0 or not self.beam_range_m > 0:
            raise ValueError("tune.weights.failure_mm and beam_range_m must be > 0")


@dataclass(frozen=True)
class Score:
    """One simulation's objective and its parts (mm, fraction, N)."""

    objective: float
    error_mm: float
    clipped_fraction: float
    force_noise_n: float
    status: str
    stop_time: float


def score_run(result, weights: Weights) -> Score:
    """The objective J of the module docstring for a ``SimResult``."""
    v = result.valid
    if result.status != "ok":
        frac = result.stop_time / result.duration if result.duration > 0 else 0.0
        return Score(float(weights.failure_mm * (2.0 - frac)), np.nan, float(np.mean(result.clipped[v])), np.nan,
                     result.status, float(result.stop_time))
    after = result.t >= weights.transient_s
    if not after.any():
        raise ValueError(f"tune.weights.transient_s = {weights.transient_s} s leaves no samples "
                         f"of a {result.duration:g} s task")
    scale = np.array([1.0 if n in POSITION_NAMES else weights.beam_range_m for n in result.pose_names])
    e = (result.x_d - result.x)[after] * scale
    error_mm = 1e3 * float(np.sqrt(np.mean(e**2)))
    tau = result.tau[:-1]
    noise = float(np.sqrt(np.mean(np.diff(tau, axis=0) ** 2)))
    clipped = float(np.mean(result.clipped[:-1]))
    objective = error_mm + weights.saturation_mm * clipped + weights.force_noise_mm_per_n * noise
    return Score(objective, error_mm, clipped, noise, result.status, float(result.stop_time))


def scaled_gains(hand: Mapping, space: SearchSpace, z) -> dict:
    """The gains at z: each searched gain g_j 10^z_j (per-axis lists stay lists)."""
    z = np.asarray(z, dtype=float)
    out = {}
    for name, zj in zip(space.names, z):
        if name not in hand:
            raise ValueError(f"tune.space.{space.scheme}.{name}: the scheme has no gain {name!r}; "
                             f"known: {', '.join(sorted(hand))}")
        value = np.asarray(hand[name], dtype=float) * 10.0**zj
        out[name] = [float(v) for v in value] if value.ndim else float(value)
    return out


@dataclass(frozen=True, eq=False)
class TuneOutcome:
    """A finished search: the best point, its gains and score, the hand tuning's score and
    every evaluation (``history``: one row per simulation, in order)."""

    best_z: np.ndarray
    best_gains: dict
    best: Score
    hand: Score
    history: pd.DataFrame = field(repr=False)


def search_gains(evaluate: Callable[[dict], Score], hand: Mapping, space: SearchSpace, *, budget: int,
                 population: int, rng: np.random.Generator) -> TuneOutcome:
    """Differential evolution over ``space`` with at most ``budget`` simulations.

    Parameters
    ----------
    evaluate : callable
        Maps a gains mapping (the searched ones; the others stay the hand tuning's) to a
        ``Score``. Deterministic: the noise and mismatch are fixed by the seed.
    hand : mapping
        The scheme's hand-tuned gains for this robot.
    space : SearchSpace
    budget : int
        Simulations, initial population included (``population`` <= budget).
    population : int
        Members of the population, the same for every scheme (>= 5).
    rng : numpy.random.Generator
        Seeds the initial Latin hypercube and the evolution (two spawned streams).
    """
    from scipy.optimize import differential_evolution
    from scipy.stats import qmc

    if int(population) < 5:
        raise ValueError(f"tune.population must be >= 5, got {population}")
    if int(budget) < int(population):
        raise ValueError(f"tune.budget ({budget}) must be at least tune.population ({population})")
    population, budget = int(population), int(budget)
    lo, hi = np.array(space.lower), np.array(space.upper)
    rng_init, rng_evolve = rng.spawn(2)
    init = qmc.scale(qmc.LatinHypercube(d=space.dim, rng=rng_init).random(population), lo, hi)
    init[0] = 0.0
    rows: list[dict] = []

    def objective(z):
        gains = scaled_gains(hand, space, z)
        s = evaluate(gains)
        rows.append({"evaluation": len(rows), **{f"z_{n}": float(v) for n, v in zip(space.names, z)},
                     "objective": s.objective, "error_mm": s.error_mm, "clipped_fraction": s.clipped_fraction,
                     "force_noise_n": s.force_noise_n, "status": s.status, "stop_time": s.stop_time})
        return s.objective

    generations = budget // population - 1
    if generations >= 1:
        differential_evolution(objective, space.bounds, init=init, maxiter=generations, tol=0.0, atol=0.0,
                               polish=False, rng=rng_evolve, updating="deferred")
    else:
        for z in init:
            objective(z)
    history = pd.DataFrame(rows)
    best_row = int(history["objective"].idxmin())
    best_z = np.array([history.loc[best_row, f"z_{n}"] for n in space.names])
    hand_row = history.iloc[0]
    best_row_data = history.iloc[best_row]

    def as_score(row):
        return Score(float(row.objective), float(row.error_mm), float(row.clipped_fraction),
                     float(row.force_noise_n), str(row.status), float(row.stop_time))

    return TuneOutcome(best_z, scaled_gains(hand, space, best_z), as_score(best_row_data), as_score(hand_row),
                       history)
