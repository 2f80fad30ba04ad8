"""One seed, independent random streams: the sensor noise, the model mismatch, a search,
the robustness study's draws.

``streams(seed)`` spawns numpy ``SeedSequence`` children in a fixed order, so each
consumer's stream depends on the seed alone, not on what the others draw: switching the
sensor noise off leaves the drawn model mismatch as it was.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STREAMS", "streams", "stream_sequence"]

#: The consumers, in spawn order (append only: reordering changes every result).
STREAMS = ("sensing", "mismatch", "search", "robustness")


def streams(seed: int) -> dict[str, np.random.Generator]:
    """A generator per consumer in ``STREAMS`` for a non-negative integer seed."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return {name: np.random.default_rng(child) for name, child in zip(STREAMS, children)}


def stream_sequence(seed: int, name: str, *key: int) -> np.random.SeedSequence:
    """``SeedSequence(seed, spawn_key=(STREAMS.index(name), *key))``.

    Without ``key``, the sequence ``streams(seed)[name]`` starts from; with ``key = (i,)``,
    that sequence's child i (its ``spawn(i + 1)[i]``), and so on down. A consumer that
    needs a stream per item (each draw of a robustness study) takes them from its own
    branch, so none coincides with another consumer's stream.
    """
    return np.random.SeedSequence(int(seed), spawn_key=(STREAMS.index(name), *(int(k) for k in key)))
