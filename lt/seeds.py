"""One seed, independent random streams: the sensor noise, the model mismatch, a search.

``streams(seed)`` spawns numpy ``SeedSequence`` children in a fixed order, so each
consumer's stream depends on the seed alone, not on what the others draw: switching the
sensor noise off leaves the drawn model mismatch as it was.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STREAMS", "streams"]

#: The consumers, in spawn order (append only: reordering changes every result).
STREAMS = ("sensing", "mismatch", "search")


def streams(seed: int) -> dict[str, np.random.Generator]:
    """A generator per consumer in ``STREAMS`` for a non-negative integer seed."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return {name: np.random.default_rng(child) for name, child in zip(STREAMS, children)}
