"""What the tracker's own sensors tell its controller: encoder readings and rate estimates.

Each actuator (a 3-SPS-1S leg, a 6-PUS slider) carries a linear encoder. At every
controller sample t_k it reads

    z_k = r round((q(t_k) + n_k) / r),                                            (S1)

the true actuator coordinate q plus a reading noise n_k ~ N(0, sigma^2), quantised to
the encoder's resolution r (r = 0: no quantisation). The noise is drawn before the run
from a seeded generator (``SensorModel.noise``), so the same seed gives the same
readings bit for bit.

No sensor measures the rates. An alpha-beta observer (a steady-state constant-velocity
Kalman filter) estimates qdot from the readings, per actuator:

    predicted  q_p = q_hat_{k-1} + T v_{k-1}
    innovation e_k = z_k - q_p
    corrected  q_hat_k = q_p + alpha e_k,   v_k = v_{k-1} + (beta / T) e_k.             (S2)

Its error dynamics have the characteristic polynomial z^2 - (2 - alpha - beta) z + (1 - alpha);
``observer_gains`` places both roots at p = exp(-2 pi f_o T) (critically damped, bandwidth
f_o): alpha = 1 - p^2, beta = (1 - p)^2. A constant-velocity signal is tracked with no
steady-state error in the rate. The observer starts from the first reading at rest
(v_0 = 0): every run starts with the robot at rest.

The controller's pose is then the forward kinematics of the readings z and its rate the
observer's v mapped through the Jacobian at that pose (``lt.sim.loop``).
``SensorModel(resolution=0, noise_std=0, rate="exact")`` is the ideal sensor: the exact
actuator coordinates and the true rates.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Mapping, NamedTuple

import numpy as np
from numba import njit

from lt.config import reject_unknown

__all__ = ["SensorModel", "SensorRecord", "sensor_from_config", "read_encoders", "observer_gains", "observer_update",
           "observer_reset", "RATE_EXACT", "RATE_OBSERVER"]

RATE_EXACT, RATE_OBSERVER = 0, 1
_RATES = {"exact": RATE_EXACT, "observer": RATE_OBSERVER}


class SensorRecord(NamedTuple):
    """What the compiled loop reads of the sensors: resolution r (m), the reading noise of
    every sample (N + 1, n_act) m, the rate mode (``RATE_EXACT`` or ``RATE_OBSERVER``) and
    the observer's gains alpha, beta."""

    resolution: float
    noise: np.ndarray
    rate_mode: int
    alpha: float
    beta: float


@njit(cache=True)
def read_encoders(q, noise, resolution, out):
    """Eq. S1: out = r round((q + noise) / r), or q + noise when r = 0; shapes (n_act,), m."""
    for i in range(q.shape[0]):
        value = q[i] + noise[i]
        out[i] = resolution * np.round(value / resolution) if resolution > 0.0 else value
    return out


@njit(cache=True)
def observer_reset(q_hat, v_hat, z):
    """Start the observer at the reading z, at rest (in place)."""
    for i in range(z.shape[0]):
        q_hat[i] = z[i]
        v_hat[i] = 0.0


@njit(cache=True)
def observer_update(q_hat, v_hat, z, alpha, beta, t_c):
    """One step of Eq. S2 in place, for readings z (n_act,) m taken t_c s after the last.

    ``v_hat`` then holds the rate estimate at this sample, m/s.
    """
    for i in range(z.shape[0]):
        predicted = q_hat[i] + t_c * v_hat[i]
        innovation = z[i] - predicted
        q_hat[i] = predicted + alpha * innovation
        v_hat[i] = v_hat[i] + beta / t_c * innovation


def observer_gains(bandwidth_hz: float, t_c: float) -> tuple[float, float]:
    """(alpha, beta) of Eq. S2 with a double pole at exp(-2 pi bandwidth_hz t_c)."""
    if not (np.isfinite(bandwidth_hz) and bandwidth_hz > 0):
        raise ValueError(f"sensing.observer_bandwidth_hz must be > 0, got {bandwidth_hz}")
    if not (np.isfinite(t_c) and t_c > 0):
        raise ValueError(f"the sample time must be > 0, got {t_c}")
    p = float(np.exp(-2.0 * np.pi * bandwidth_hz * t_c))
    return 1.0 - p * p, (1.0 - p) ** 2


@dataclass(frozen=True)
class SensorModel:
    """The actuator encoders and the rate estimate (module docstring).

    Parameters
    ----------
    name : str
        The preset's name (``conf/sensing/<name>.yaml``).
    resolution : float
        Encoder resolution r, m; 0 reads q exactly.
    noise_std : float
        Standard deviation sigma of the reading noise, m.
    rate : {"observer", "exact"}
        "observer": Eq. S2 on the readings; "exact": the true actuator rates (ideal).
    observer_bandwidth_hz : float
        The observer's double-pole frequency f_o, Hz; below the Nyquist frequency of
        the loop (checked by ``observer_gains`` with the sample time).
    """

    name: str = "ideal"
    resolution: float = 0.0
    noise_std: float = 0.0
    rate: Literal["observer", "exact"] = "exact"
    observer_bandwidth_hz: float = 50.0

    def __post_init__(self):
        for key in ("resolution", "noise_std"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise ValueError(f"sensing.{key} must be a finite number >= 0 (m), got {value!r}")
        if self.rate not in _RATES:
            raise ValueError(f"sensing.rate must be one of {sorted(_RATES)}, got {self.rate!r}")
        f = self.observer_bandwidth_hz
        if not (isinstance(f, (int, float)) and np.isfinite(f) and f > 0):
            raise ValueError(f"sensing.observer_bandwidth_hz must be > 0, got {f!r}")

    @property
    def ideal(self) -> bool:
        """Exact readings and true rates: the loop of the ideal-sensing runs."""
        return self.resolution == 0 and self.noise_std == 0 and self.rate == "exact"

    @property
    def rate_id(self) -> int:
        return _RATES[self.rate]

    def gains(self, t_c: float) -> tuple[float, float]:
        """The observer's (alpha, beta) at sample time t_c; ValueError above Nyquist."""
        if not self.observer_bandwidth_hz < 0.5 / t_c:
            raise ValueError(f"sensing.observer_bandwidth_hz ({self.observer_bandwidth_hz:g} Hz) must be below "
                             f"the loop's Nyquist frequency {0.5 / t_c:g} Hz")
        return observer_gains(self.observer_bandwidth_hz, t_c)

    def noise(self, n_samples: int, n_act: int, rng: np.random.Generator) -> np.ndarray:
        """The reading noise n_k of Eq. S1, shape (n_samples, n_act), m (zeros if sigma = 0)."""
        if self.noise_std == 0:
            return np.zeros((n_samples, n_act))
        return self.noise_std * rng.standard_normal((n_samples, n_act))

    def record(self, n_samples: int, n_act: int, t_c: float, rng: np.random.Generator | None) -> SensorRecord:
        """The loop's ``SensorRecord`` for ``n_samples`` samples at period t_c (s); the
        noise is drawn from ``rng`` (needed when ``noise_std`` > 0)."""
        if self.noise_std > 0 and rng is None:
            raise ValueError("a sensor with reading noise needs a random generator")
        alpha, beta = self.gains(t_c) if self.rate == "observer" else (0.0, 0.0)
        return SensorRecord(float(self.resolution), np.ascontiguousarray(self.noise(n_samples, n_act, rng)),
                            self.rate_id, float(alpha), float(beta))

    def position_resolution(self, jacobian: np.ndarray) -> np.ndarray:
        """The encoder resolution mapped to the pose, per axis (rad or m), shape (n_dof,).

        One count on every actuator moves the pose by |J^-1| r; the larger of r and the
        noise sigma is the sensor's floor.
        """
        floor = max(self.resolution, self.noise_std)
        return floor * np.abs(np.linalg.inv(jacobian)).sum(axis=1)


def sensor_from_config(cfg: Mapping | None) -> SensorModel:
    """A ``SensorModel`` from a ``sensing`` config section (None: ideal)."""
    if cfg is None:
        return SensorModel()
    cfg = dict(cfg)
    reject_unknown(cfg, SensorModel.__dataclass_fields__, "sensing")
    for key in ("resolution", "noise_std", "observer_bandwidth_hz"):
        if key in cfg and isinstance(cfg[key], int) and not isinstance(cfg[key], bool):
            cfg[key] = float(cfg[key])
    return SensorModel(**cfg)
