"""Lock metrics on hand-made miss signals (lt.tracker.lock)."""

import numpy as np
import pytest

from lt.tracker.lock import lock_metrics

T = np.arange(0, 10.0, 0.01)   # 1000 samples at 100 Hz


def test_always_locked():
    m = lock_metrics(T, np.full(T.size, 0.5), 0.9)
    assert m.lock_fraction == 1.0
    assert m.lock_losses == 0
    assert m.longest_loss_s == 0.0
    assert m.time_to_lock_s == 0.0


def test_never_locked():
    m = lock_metrics(T, np.full(T.size, 2.0), 0.9)
    assert m.lock_fraction == 0.0
    assert m.lock_losses == 0
    assert np.isnan(m.longest_loss_s) and np.isnan(m.time_to_lock_s)


def test_acquisition_then_two_dropouts():
    # Out until 1 s, then in, with dropouts [3, 3.5) and [6, 7.2).
    miss = np.where(T < 1.0, 5.0, 0.1)
    miss[(T >= 3.0) & (T < 3.5)] = 1.5
    miss[(T >= 6.0) & (T < 7.2)] = 1.5
    m = lock_metrics(T, miss, 0.9)
    assert m.time_to_lock_s == pytest.approx(1.0)
    assert m.lock_losses == 2
    assert m.longest_loss_s == pytest.approx(1.2)
    assert m.lock_fraction == pytest.approx(1.0 - (1.0 + 0.5 + 1.2) / 10.0)


def test_t_from_counts_only_the_window():
    miss = np.where(T < 1.0, 5.0, 0.1)
    miss[(T >= 3.0) & (T < 3.5)] = 1.5
    m = lock_metrics(T, miss, 0.9, t_from=5.0)
    assert m.lock_fraction == 1.0 and m.lock_losses == 0
    assert m.time_to_lock_s == pytest.approx(1.0)   # always over the whole signal


def test_hold_time_skips_a_brief_touch():
    miss = np.full(T.size, 5.0)
    miss[(T >= 1.0) & (T < 1.05)] = 0.1   # 50 ms in range: not an acquisition with a 0.1 s hold
    miss[T >= 2.0] = 0.1
    assert lock_metrics(T, miss, 0.9, hold_s=0.1).time_to_lock_s == pytest.approx(2.0)
    assert lock_metrics(T, miss, 0.9).time_to_lock_s == pytest.approx(1.0)


def test_nan_is_out_of_lock_and_loss_still_open_at_end():
    miss = np.full(T.size, 0.1)
    miss[T >= 8.0] = np.nan   # a run that stopped at 8 s
    m = lock_metrics(T, miss, 0.9)
    assert m.lock_losses == 1
    assert m.longest_loss_s == pytest.approx(2.0)
    assert m.lock_fraction == pytest.approx(0.8)


@pytest.mark.parametrize("bad", [dict(radius=0.0), dict(radius=np.nan)], ids=["zero", "nan"])
def test_bad_radius(bad):
    with pytest.raises(ValueError, match="radius"):
        lock_metrics(T, np.zeros(T.size), **bad)
