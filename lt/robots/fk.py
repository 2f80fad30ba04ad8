"""Forward kinematics shared by every parallel robot: Newton-Raphson on the inverse
kinematics, warm-started by a small neural network (paper section 3.3).

The Newton-Raphson iteration itself is compiled in ``lt.robots.kernels``; this module
holds its result type and the learned warm start.

The warm start is a scikit-learn ``MLPRegressor`` trained on inverse-kinematics samples
of the robot's workspace. Only its weight arrays are kept, in an ``.npz`` file (never a
pickle) keyed by a hash of everything the training depends on, and prediction is a
plain NumPy forward pass, which gives the same output as ``MLPRegressor.predict`` at a
fraction of its per-call overhead.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lt.io import atomic_open

__all__ = ["FKResult", "WarmStart", "cache_dir", "load_or_train", "config_hash"]

WARM_START_FORMAT = 2


@dataclass(frozen=True)
class FKResult:
    """Outcome of a batch of forward-kinematics solves.

    Attributes
    ----------
    x : ndarray of shape (..., n_dof)
        The poses found (m, rad).
    iterations : ndarray of int, shape (...)
        Newton-Raphson iterations (Jacobian solves) used.
    residual : ndarray of shape (...)
        Final |IK(x) - q| in m.
    status : ndarray of str, shape (...)
        One of ``lt.robots.kernels.STATUS_NAMES``.
    """

    x: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    status: np.ndarray

    @property
    def converged(self) -> np.ndarray:
        return self.status == "converged"


def cache_dir() -> Path:
    """Where trained artefacts live: ``$LT_CACHE_DIR``, else ``~/.cache/lt``."""
    root = os.environ.get("LT_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "lt"


def _atomic_savez(path: Path, **arrays) -> None:
    with atomic_open(path) as fh:
        np.savez(fh, **arrays)


@dataclass(frozen=True)
class WarmStart:
    """A trained multilayer perceptron q -> x, kept as plain arrays.

    Inputs and outputs are standardised with the training set's mean and scale; hidden
    layers use tanh, the output is linear (``MLPRegressor(activation="tanh")``).
    """

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    q_mean: np.ndarray
    q_scale: np.ndarray
    x_mean: np.ndarray
    x_scale: np.ndarray
    key: str

    def predict(self, q: np.ndarray, branch) -> np.ndarray:
        """Approximate poses for actuator coordinates q (n, n_act) on ``branch`` (+-1, (n,))."""
        q = np.atleast_2d(q)
        b = np.broadcast_to(np.asarray(branch, dtype=float), (q.shape[0],))
        a = np.hstack([(q - self.q_mean) / self.q_scale, b[:, None]])
        for w, b in zip(self.weights[:-1], self.biases[:-1]):
            a = np.tanh(a @ w + b)
        a = a @ self.weights[-1] + self.biases[-1]
        return a * self.x_scale + self.x_mean

    @classmethod
    def train(cls, q: np.ndarray, branch: np.ndarray, x: np.ndarray, *, key: str, hidden=(64, 64), seed: int = 0):
        """Fit an MLPRegressor on samples (q, branch) -> x and keep its weights.

        ``branch`` (+-1) is the sign of det J, the assembly mode: inside a workspace the
        same actuator coordinates are usually reached by one pose on each side of the
        singular surface, so q alone does not determine x.
        """
        from sklearn.exceptions import ConvergenceWarning
        from sklearn.neural_network import MLPRegressor

        q_mean, q_scale = q.mean(0), q.std(0) + 1e-12
        x_mean, x_scale = x.mean(0), x.std(0) + 1e-12
        mlp = MLPRegressor(
            hidden_layer_sizes=tuple(hidden),
            activation="tanh",
            solver="adam",
            learning_rate_init=3e-3,
            max_iter=600,
            tol=1e-7,
            n_iter_no_change=20,
            random_state=seed,
        )
        features = np.hstack([(q - q_mean) / q_scale, np.asarray(branch, float)[:, None]])
        with warnings.catch_warnings():
            # Stopping at max_iter is fine: the Newton-Raphson polish decides accuracy.
            warnings.simplefilter("ignore", ConvergenceWarning)
            mlp.fit(features, (x - x_mean) / x_scale)
        return cls(
            weights=tuple(np.asarray(w) for w in mlp.coefs_),
            biases=tuple(np.asarray(b) for b in mlp.intercepts_),
            q_mean=q_mean,
            q_scale=q_scale,
            x_mean=x_mean,
            x_scale=x_scale,
            key=key,
        )

    def save(self, path: Path) -> None:
        arrays = {f"w{i}": w for i, w in enumerate(self.weights)}
        arrays.update({f"b{i}": b for i, b in enumerate(self.biases)})
        meta = json.dumps({"format": WARM_START_FORMAT, "key": self.key, "layers": len(self.weights)})
        _atomic_savez(
            path,
            q_mean=self.q_mean,
            q_scale=self.q_scale,
            x_mean=self.x_mean,
            x_scale=self.x_scale,
            meta=np.array(meta),
            **arrays,
        )

    @classmethod
    def load(cls, path: Path) -> "WarmStart":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if meta.get("format") != WARM_START_FORMAT:
                raise ValueError(f"{path}: unsupported warm-start format {meta.get('format')}")
            n = meta["layers"]
            return cls(
                weights=tuple(z[f"w{i}"] for i in range(n)),
                biases=tuple(z[f"b{i}"] for i in range(n)),
                q_mean=z["q_mean"],
                q_scale=z["q_scale"],
                x_mean=z["x_mean"],
                x_scale=z["x_scale"],
                key=meta["key"],
            )


def config_hash(payload: dict) -> str:
    """A short stable hash of a JSON-serialisable dict."""
    text = json.dumps(payload, sort_keys=True, default=lambda o: np.asarray(o).tolist())
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_or_train(key_payload: dict, sample, *, name: str, hidden=(64, 64), seed: int = 0) -> WarmStart:
    """Load the warm start cached under the payload's hash, or train and cache it.

    ``sample()`` returns training samples (q, branch, x); it is called only on a cache miss. A
    cache file that cannot be read (truncated, old format) is retrained and replaced.
    """
    payload = dict(key_payload, hidden=list(hidden), seed=seed, format=WARM_START_FORMAT)
    key = config_hash(payload)
    path = cache_dir() / "fk" / f"{name}-{key}.npz"
    if path.exists():
        try:
            ws = WarmStart.load(path)
            if ws.key == key:
                return ws
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            pass
    q, branch, x = sample()
    ws = WarmStart.train(q, branch, x, key=key, hidden=hidden, seed=seed)
    ws.save(path)
    return ws
