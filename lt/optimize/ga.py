"""A small real-coded genetic algorithm on NumPy (maximisation).

The operators are the textbook ones (Deb, *Multi-Objective Optimization Using
Evolutionary Algorithms*, 2001, ch. 4): tournament selection, blend crossover BLX-alpha
(Eshelman and Schaffer 1993) or simulated binary crossover SBX (Deb and Agrawal 1995),
Gaussian mutation scaled by the bound span, and elitism. Every operator is a pure
function of its inputs and a ``numpy.random.Generator``; ``run_ga`` draws every random
number in the calling process, so a parallel fitness function that only maps designs to
numbers cannot change the result: the same seed gives the same run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

__all__ = [
    "Bounds",
    "GAConfig",
    "GAResult",
    "blx_crossover",
    "gaussian_mutation",
    "run_ga",
    "sbx_crossover",
    "tournament_select",
]

#: Maps a batch of designs, shape (n, d), to their fitness, shape (n,); larger is better.
FitnessBatch = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Bounds:
    """A box [lower, upper] in design space, one entry per named variable.

    Parameters
    ----------
    names : tuple of str
    lower, upper : tuple of float
        In the variables' own units; ``lower < upper`` entrywise.
    """

    names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __post_init__(self):
        names = tuple(str(n) for n in self.names)
        lo = tuple(float(v) for v in self.lower)
        hi = tuple(float(v) for v in self.upper)
        if not names:
            raise ValueError("names must list at least one design variable")
        if len(set(names)) != len(names):
            raise ValueError(f"names must be distinct, got {names}")
        if not len(lo) == len(hi) == len(names):
            raise ValueError(f"lower and upper need {len(names)} entries, got {len(lo)} and {len(hi)}")
        for name, a, b in zip(names, lo, hi):
            if not (np.isfinite(a) and np.isfinite(b)):
                raise ValueError(f"bounds of {name} must be finite, got [{a}, {b}]")
            if a >= b:
                raise ValueError(f"lower bound of {name} ({a}) must be below its upper bound ({b})")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def lower_array(self) -> np.ndarray:
        return np.array(self.lower)

    @property
    def upper_array(self) -> np.ndarray:
        return np.array(self.upper)

    @property
    def span(self) -> np.ndarray:
        return self.upper_array - self.lower_array

    def clip(self, x: np.ndarray) -> np.ndarray:
        return np.clip(x, self.lower_array, self.upper_array)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Mask of shape (n,): rows of x (n, d) inside the closed box."""
        x = np.atleast_2d(x)
        return np.all((x >= self.lower_array) & (x <= self.upper_array), axis=-1)


@dataclass(frozen=True)
class GAConfig:
    """Settings of ``run_ga``.

    Parameters
    ----------
    population : int
        Individuals per generation, at least 2.
    generations : int
        Generations after the initial one (0 evaluates the initial population only).
    seed : int
        Seed of the ``numpy.random.Generator`` that draws every random number.
    crossover : {"blx", "sbx"}
        Blend crossover BLX-alpha or simulated binary crossover.
    crossover_rate : float
        Probability in [0, 1] that a pair of parents is recombined (else copied).
    blx_alpha : float
        BLX-alpha: children are drawn from the parents' interval widened by alpha times
        its length on each side (0.5 keeps the population's spread on average).
    sbx_eta : float
        SBX distribution index; larger keeps children closer to their parents.
    mutation_rate : float
        Probability in [0, 1] that a gene is mutated.
    mutation_sigma : float
        Standard deviation of the Gaussian mutation as a fraction of the bound span.
    mutation_decay : float
        The sigma shrinks linearly to ``mutation_sigma * (1 - mutation_decay)`` by the last
        generation: broad search first, fine steps near the end. In [0, 1).
    tournament_size : int
        Contestants per tournament, at least 1 (1 is random selection).
    elitism : int
        The best individuals copied unchanged into the next generation, in
        [0, population - 1]; with at least one, the best fitness never decreases.
    """

    population: int = 30
    generations: int = 30
    seed: int = 0
    crossover: Literal["blx", "sbx"] = "blx"
    crossover_rate: float = 0.9
    blx_alpha: float = 0.5
    sbx_eta: float = 15.0
    mutation_rate: float = 0.2
    mutation_sigma: float = 0.1
    mutation_decay: float = 0.8
    tournament_size: int = 2
    elitism: int = 2

    def __post_init__(self):
        set_ = object.__setattr__
        for name in ("population", "generations", "seed", "tournament_size", "elitism"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value:
                raise ValueError(f"{name} must be an integer, got {value!r}")
            set_(self, name, int(value))
        for name in ("crossover_rate", "blx_alpha", "sbx_eta", "mutation_rate", "mutation_sigma",
                     "mutation_decay"):
            value = float(getattr(self, name))
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
            set_(self, name, value)
        if self.population < 2:
            raise ValueError(f"population must be at least 2, got {self.population}")
        if self.generations < 0:
            raise ValueError(f"generations must be >= 0, got {self.generations}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        if self.crossover not in ("blx", "sbx"):
            raise ValueError(f"crossover must be 'blx' or 'sbx', got {self.crossover!r}")
        for name in ("crossover_rate", "mutation_rate"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.blx_alpha < 0:
            raise ValueError(f"blx_alpha must be >= 0, got {self.blx_alpha}")
        if self.sbx_eta < 0:
            raise ValueError(f"sbx_eta must be >= 0, got {self.sbx_eta}")
        if self.mutation_sigma < 0:
            raise ValueError(f"mutation_sigma must be >= 0, got {self.mutation_sigma}")
        if not 0 <= self.mutation_decay < 1:
            raise ValueError(f"mutation_decay must be in [0, 1), got {self.mutation_decay}")
        if not 1 <= self.tournament_size <= self.population:
            raise ValueError(f"tournament_size must be in [1, population], got {self.tournament_size}")
        if not 0 <= self.elitism < self.population:
            raise ValueError(f"elitism must be in [0, population - 1], got {self.elitism}")

    @property
    def n_evaluations(self) -> int:
        """Fitness evaluations of a full run: the elites are not re-evaluated."""
        return self.population + self.generations * (self.population - self.elitism)


@dataclass(frozen=True)
class GAResult:
    """The record of a GA run.

    Attributes
    ----------
    best_x : ndarray of shape (d,)
        The best design found.
    best_fitness : float
    populations : ndarray of shape (generations + 1, population, d)
        Every individual of every generation (generation 0 is the initial one).
    fitness : ndarray of shape (generations + 1, population)
        Their fitness (-inf where the fitness function returned NaN).
    n_evaluations : int
        Calls of the fitness function summed over designs.
    """

    best_x: np.ndarray
    best_fitness: float
    populations: np.ndarray
    fitness: np.ndarray
    n_evaluations: int
    names: tuple[str, ...] = field(default=())

    @property
    def best_index(self) -> np.ndarray:
        """Index of the best individual in each generation, shape (generations + 1,)."""
        return np.argmax(self.fitness, axis=1)

    @property
    def best_per_generation(self) -> np.ndarray:
        """The best design of each generation, shape (generations + 1, d)."""
        g = np.arange(self.fitness.shape[0])
        return self.populations[g, self.best_index]


def tournament_select(fitness: np.ndarray, n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of n winners of tournaments among ``size`` random contestants each.

    Ties go to the contestant drawn first, so the outcome depends on the draws only.
    """
    contestants = rng.integers(0, fitness.shape[0], size=(n, size))
    winner = np.argmax(fitness[contestants], axis=1)
    return contestants[np.arange(n), winner]


def blx_crossover(p1: np.ndarray, p2: np.ndarray, alpha: float, rng: np.random.Generator):
    """BLX-alpha: two children per pair, each gene uniform on the widened parent interval.

    ``p1``, ``p2`` have shape (n, d); returns two arrays of that shape (not yet clipped).
    """
    lo = np.minimum(p1, p2)
    hi = np.maximum(p1, p2)
    ext = alpha * (hi - lo)
    u = rng.random((2,) + p1.shape)
    c = (lo - ext) + u * (hi - lo + 2 * ext)
    return c[0], c[1]


def sbx_crossover(p1: np.ndarray, p2: np.ndarray, eta: float, rng: np.random.Generator):
    """Simulated binary crossover (unbounded form): children symmetric about the parents' mean.

    The spread factor beta has the density of Deb and Agrawal (1995) with index ``eta``.
    """
    u = rng.random(p1.shape)
    beta = np.where(u <= 0.5, (2 * u) ** (1 / (eta + 1)), (1 / (2 * (1 - u))) ** (1 / (eta + 1)))
    mean = 0.5 * (p1 + p2)
    half = 0.5 * beta * (p2 - p1)
    return mean - half, mean + half


def gaussian_mutation(x: np.ndarray, rate: float, sigma: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Add N(0, sigma_j^2) to each gene with probability ``rate``; sigma has shape (d,)."""
    mask = rng.random(x.shape) < rate
    return x + mask * rng.normal(size=x.shape) * sigma


def _clean(f: np.ndarray, n: int) -> np.ndarray:
    f = np.asarray(f, dtype=float).reshape(-1)
    if f.shape != (n,):
        raise ValueError(f"the fitness function must return shape ({n},), got {f.shape}")
    # A NaN would poison argmax and the tournaments; it ranks below every real design.
    return np.where(np.isnan(f), -np.inf, f)


def run_ga(
    fitness: FitnessBatch,
    bounds: Bounds,
    config: GAConfig,
    initial: np.ndarray | None = None,
    callback: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
) -> GAResult:
    """Maximise ``fitness`` over the box ``bounds``.

    Parameters
    ----------
    fitness : callable
        Maps designs of shape (n, d) to fitness values of shape (n,). It must be
        deterministic for the run to be reproducible.
    bounds : Bounds
    config : GAConfig
    initial : array-like of shape (k, d), optional
        Designs placed first in the initial population (clipped to the bounds); the rest,
        up to ``config.population``, are drawn uniformly from the box.
    callback : callable, optional
        Called as ``callback(generation, population, fitness)`` after each generation.

    Returns
    -------
    GAResult
    """
    rng = np.random.default_rng(config.seed)
    n, d = config.population, bounds.dim
    lo, span = bounds.lower_array, bounds.span
    pop = lo + rng.random((n, d)) * span
    if initial is not None:
        init = np.atleast_2d(np.asarray(initial, dtype=float))
        if init.shape[1] != d or init.shape[0] > n:
            raise ValueError(f"initial must have shape (k <= {n}, {d}), got {init.shape}")
        pop[: init.shape[0]] = bounds.clip(init)
    fit = _clean(fitness(pop), n)
    evaluations = n
    pops, fits = [pop.copy()], [fit.copy()]
    if callback is not None:
        callback(0, pop, fit)
    n_children = n - config.elitism
    n_pairs = (n_children + 1) // 2
    for g in range(1, config.generations + 1):
        # Stable order: among equal fitness the earlier individual is the elite.
        order = np.argsort(-fit, kind="stable")
        elites = order[: config.elitism]
        parents = tournament_select(fit, 2 * n_pairs, config.tournament_size, rng)
        p1, p2 = pop[parents[:n_pairs]], pop[parents[n_pairs:]]
        if config.crossover == "blx":
            c1, c2 = blx_crossover(p1, p2, config.blx_alpha, rng)
        else:
            c1, c2 = sbx_crossover(p1, p2, config.sbx_eta, rng)
        keep = rng.random(n_pairs) >= config.crossover_rate
        c1[keep], c2[keep] = p1[keep], p2[keep]
        children = np.concatenate([c1, c2])[:n_children]
        progress = (g - 1) / max(config.generations - 1, 1)
        sigma = config.mutation_sigma * (1 - config.mutation_decay * progress) * span
        children = bounds.clip(gaussian_mutation(children, config.mutation_rate, sigma, rng))
        child_fit = _clean(fitness(children), n_children) if n_children else np.empty(0)
        evaluations += n_children
        pop = np.concatenate([pop[elites], children])
        fit = np.concatenate([fit[elites], child_fit])
        pops.append(pop.copy())
        fits.append(fit.copy())
        if callback is not None:
            callback(g, pop, fit)
    populations, fitnesses = np.stack(pops), np.stack(fits)
    # The best over the whole run: without elitism the last generation may have lost it.
    g_best, i_best = np.unravel_index(np.argmax(fitnesses), fitnesses.shape)
    return GAResult(
        best_x=populations[g_best, i_best].copy(),
        best_fitness=float(fitnesses[g_best, i_best]),
        populations=populations,
        fitness=fitnesses,
        n_evaluations=evaluations,
        names=bounds.names,
    )
