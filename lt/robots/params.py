"""Validation helpers shared by the robots' parameter dataclasses."""

from __future__ import annotations

import numpy as np

__all__ = ["check_inertia"]


def _vec(value, n, name):
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return tuple(float(v) for v in arr)


def _positive(params, names):
    for name in names:
        value = getattr(params, name)
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive, got {value}")


def check_inertia(value, name) -> tuple:
    """A symmetric positive definite 3x3 inertia as a nested tuple (kg m^2)."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 3x3 matrix (or its diagonal), got {arr.shape}")
    if not np.allclose(arr, arr.T, atol=1e-12):
        raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
    if np.linalg.eigvalsh(arr).min() <= 0:
        raise ValueError(f"{name} must be positive definite, eigenvalues {np.linalg.eigvalsh(arr)}")
    return tuple(tuple(float(v) for v in row) for row in arr)
