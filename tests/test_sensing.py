"""The sensor model: encoder quantisation and noise statistics, and the rate observer
against known signals and its own closed-form frequency response."""

import numpy as np
import pytest

from lt.config import load_group_yaml
from lt.sim.sensing import (
    SensorModel,
    observer_gains,
    observer_reset,
    observer_update,
    read_encoders,
    sensor_from_config,
)

T = 1e-3  # s, the 1 kHz loop


def _read(q, noise, resolution):
    out = np.empty_like(q)
    for k in range(q.shape[0]):
        read_encoders(q[k], noise[k], resolution, out[k])
    return out


def _observe(z, bandwidth_hz):
    alpha, beta = observer_gains(bandwidth_hz, T)
    q_hat, v_hat = np.empty(z.shape[1]), np.empty(z.shape[1])
    observer_reset(q_hat, v_hat, z[0])
    v = np.zeros_like(z)
    for k in range(1, z.shape[0]):
        observer_update(q_hat, v_hat, z[k], alpha, beta, T)
        v[k] = v_hat
    return v


def _slow_ramp(n=200_000, counts=3_000.7, resolution=1e-6):
    """A leg moving over thousands of counts, so q mod r is uniform over the samples."""
    return np.linspace(0.30, 0.30 + counts * resolution, n)[:, None]


# -- encoder readings (Eq. S1) -----------------------------------------------------------


def test_readings_are_whole_counts_of_the_resolution():
    r = 1e-6
    q = _slow_ramp(n=20_000)
    z = _read(q, 0.3e-6 * np.random.default_rng(1).standard_normal(q.shape), r)
    counts = z / r
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    steps = np.unique(np.round(np.abs(np.diff(counts[:, 0]))))
    assert steps.min() == 0 and 1 in steps


@pytest.mark.parametrize("sigma_counts", [0.0, 0.5, 2.0], ids=["quantisation-only", "half-count", "two-counts"])
def test_reading_error_has_zero_mean_and_variance_sigma2_plus_r2_over_12(sigma_counts):
    """With q uniform modulo r the quantisation error is uniform on [-r/2, r/2] and
    independent of the noise: var(z - q) = sigma^2 + r^2 / 12 exactly, mean 0."""
    r = 1e-6
    q = _slow_ramp(resolution=r)
    sensor = SensorModel(name="test", resolution=r, noise_std=sigma_counts * r, rate="observer")
    noise = sensor.noise(q.shape[0], 1, np.random.default_rng(7))
    err = (_read(q, noise, r) - q)[:, 0]
    expected_var = sensor.noise_std**2 + r**2 / 12
    n = err.size
    assert abs(err.mean()) < 5 * np.sqrt(expected_var / n)
    # The sample variance's standard error is about var sqrt(2 / n) (0.3 % here).
    assert err.var() == pytest.approx(expected_var, rel=5 * np.sqrt(2 / n))
    if sigma_counts == 0:
        assert np.abs(err).max() <= r / 2 * (1 + 1e-9)


def test_zero_resolution_reads_the_noisy_value_unquantised():
    q = np.full((5, 3), 0.3)
    noise = np.arange(15.0).reshape(5, 3) * 1e-7
    np.testing.assert_array_equal(_read(q, noise, 0.0), q + noise)


def test_noise_is_seeded():
    sensor = SensorModel(name="test", resolution=1e-6, noise_std=1e-6, rate="observer")
    a = sensor.noise(1000, 3, np.random.default_rng(3))
    b = sensor.noise(1000, 3, np.random.default_rng(3))
    c = sensor.noise(1000, 3, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a.std() == pytest.approx(1e-6, rel=0.05)


# -- the rate observer (Eq. S2) ----------------------------------------------------------


def _state_matrices(alpha, beta):
    """x_k = A x_{k-1} + B z_k for x = (q_hat, v): Eq. S2 written as a linear system."""
    A = np.array([[1 - alpha, (1 - alpha) * T], [-beta / T, 1 - beta]])
    B = np.array([alpha, beta / T])
    return A, B


@pytest.mark.parametrize("bandwidth_hz", [10.0, 50.0, 200.0])
def test_observer_has_a_double_pole_at_the_bandwidth(bandwidth_hz):
    A, _ = _state_matrices(*observer_gains(bandwidth_hz, T))
    np.testing.assert_allclose(np.linalg.eigvals(A), np.exp(-2 * np.pi * bandwidth_hz * T), rtol=1e-6)


def test_observer_rate_of_a_ramp_is_exact_after_the_transient():
    t = np.arange(2001) * T
    b = np.array([0.02, -0.05, 0.0])  # m/s
    z = 0.3 + t[:, None] * b
    v = _observe(z, 50.0)
    # Double pole at exp(-2 pi 50 T) = 0.73 per sample: the start-up error is gone by 0.5 s.
    np.testing.assert_allclose(v[500:], np.broadcast_to(b, v[500:].shape), rtol=0, atol=1e-12)


@pytest.mark.parametrize("freq_hz", [1.0, 5.0, 20.0])
def test_observer_rate_of_a_sinusoid_matches_its_frequency_response(freq_hz):
    """Steady state: v = |H| A w cos(w t + arg H) ... with H = C (I - A e^-jwT)^-1 B from
    the state matrices, an independent evaluation of the recursion."""
    bandwidth = 50.0
    alpha, beta = observer_gains(bandwidth, T)
    Am, Bm = _state_matrices(alpha, beta)
    w = 2 * np.pi * freq_hz
    H = np.array([0.0, 1.0]) @ np.linalg.solve(np.eye(2) - Am * np.exp(-1j * w * T), Bm)
    t = np.arange(4001) * T
    amp = 1e-3
    v = _observe((0.3 + amp * np.sin(w * t))[:, None], bandwidth)[:, 0]
    expected = amp * np.abs(H) * np.sin(w * t + np.angle(H))
    tail = t > 1.0
    np.testing.assert_allclose(v[tail], expected[tail], rtol=0, atol=1e-9 * amp * w)
    # Well below the bandwidth it is the continuous observer's s w_o^2 / (s + w_o)^2: the
    # derivative, lagging by 2 atan(f / f_o) (within 1 degree).
    if freq_hz <= 5.0:
        assert np.abs(H) / w == pytest.approx(1.0, abs=0.02)
        assert -np.angle(H / (1j * w)) == pytest.approx(2 * np.arctan(freq_hz / bandwidth), abs=0.02)


def test_observer_rate_noise_on_a_resting_leg_is_bounded_by_the_readings():
    """A leg at rest read with 1 um counts and 0.5 um noise: the rate estimate averages to 0
    and its spread stays within a few counts per sample period."""
    sensor = sensor_from_config(load_group_yaml("sensing", "realistic"))
    n = 20_000
    z = _read(np.full((n, 1), 0.3000004), sensor.noise(n, 1, np.random.default_rng(0)), sensor.resolution)
    v = _observe(z, sensor.observer_bandwidth_hz)[1000:, 0]
    assert abs(v.mean()) < 5 * v.std() / np.sqrt(v.size / 50)
    assert 0 < v.std() < 3 * sensor.resolution / T


# -- configuration -------------------------------------------------------------------------


def test_presets_load_and_the_ideal_one_is_ideal():
    assert sensor_from_config(load_group_yaml("sensing", "ideal")).ideal
    realistic = sensor_from_config(load_group_yaml("sensing", "realistic"))
    assert not realistic.ideal and realistic.rate == "observer" and realistic.resolution > 0


@pytest.mark.parametrize(
    "cfg, message",
    [
        pytest.param({"resolution": -1e-6}, "sensing.resolution", id="negative-resolution"),
        pytest.param({"noise_std": float("nan")}, "sensing.noise_std", id="nan-noise"),
        pytest.param({"rate": "velocity"}, "sensing.rate", id="unknown-rate"),
        pytest.param({"observer_bandwidth_hz": 0.0}, "sensing.observer_bandwidth_hz", id="zero-bandwidth"),
        pytest.param({"resolutoin": 1e-6}, "resolutoin", id="typo"),
    ],
)
def test_bad_sensing_config_names_the_key(cfg, message):
    with pytest.raises(ValueError, match=message):
        sensor_from_config(cfg)


def test_observer_above_nyquist_is_refused():
    with pytest.raises(ValueError, match="Nyquist"):
        SensorModel(observer_bandwidth_hz=600.0).gains(T)
