"""The robustness study: seeding, batching invariance, resume after kill -9, exact
intervals against scipy, and a degradation curve that must fall to zero."""

import dataclasses
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from scipy.stats import binomtest

from lt.config import compose
from lt.robust import stats
from lt.robust.batch import KILL_AFTER_ENV, KILL_BATCH_ENV, STATUSES, batch_path, load_rows, run_job
from lt.robust.draws import PARAMETERS, ParameterRange, UncertaintySpec, draw, draw_rng

REPO = Path(__file__).resolve().parent.parent
# Short runs: 0.6 s of the scaled tracking task, metrics after 0.3 s.
SHORT = ["experiment=robustness", "hydra.mode=RUN", "task.duration=0.6", "metrics.transient_s=0.3"]
TIMING = ["wall_time_s"]


def _cfg(results, *overrides):
    return compose([*SHORT, f"results_dir={results}", *overrides])


def _lt_run(args, env=None, timeout=600):
    env = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    return subprocess.run([sys.executable, str(REPO / "pipelines" / "run.py"), *args], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _lt_popen(args, env=None):
    env = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    return subprocess.Popen([sys.executable, str(REPO / "pipelines" / "run.py"), *args], cwd=REPO, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _rows(results) -> pd.DataFrame:
    return load_rows(results).drop(columns=TIMING)


# -- draws -------------------------------------------------------------------------------
def test_draw_generator_is_the_spawned_child():
    # Draw i: child i of the seed's fourth stream (lt.seeds.STREAMS: sensing, mismatch, search, robustness).
    children = np.random.SeedSequence(7).spawn(4)[3].spawn(12)
    for i in (0, 5, 11):
        expected = np.random.default_rng(children[i]).random(4)
        np.testing.assert_array_equal(draw_rng(7, i).random(4), expected)


def test_no_draw_shares_a_stream_with_the_runs_of_its_seed():
    from lt.seeds import streams

    runs = {name: rng.random(4) for name, rng in streams(7).items()}
    for i in range(8):
        numbers = draw_rng(7, i).random(4)
        assert not any(np.array_equal(numbers, other) for other in runs.values()), i


def _spec(**changes):
    cfg = compose(["experiment=robustness"])
    params = {k: dict(v) for k, v in cfg.robustness.parameters.items()}
    params.update(changes)
    return UncertaintySpec.from_config(params, {"low": 0.0, "high": 1.0})


def test_level_zero_is_the_nominal_world():
    spec = _spec()
    zero = UncertaintySpec(**{n: getattr(spec, n) for n in PARAMETERS}, level_low=0.0, level_high=0.0)
    d = draw(zero, 3, 4)
    for name in PARAMETERS:
        assert getattr(d, name) == getattr(spec, name).nominal, name


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_full_level_reaches_both_ends_and_stays_inside(scale):
    r = ParameterRange(low=1.0, nominal=5.0, high=20.0, scale=scale, name="f")
    assert r.value(1.0, 1.0) == pytest.approx(20.0) and r.value(1.0, -1.0) == pytest.approx(1.0)
    u = np.linspace(-1, 1, 41)
    values = np.array([r.value(0.5, v) for v in u])
    assert np.all(np.diff(values) >= 0) and values.min() >= 1.0 and values.max() <= 20.0


@pytest.mark.parametrize("entry, message", [
    ({"low": 2.0, "nominal": 1.0, "high": 3.0}, "low <= nominal <= high"),
    ({"low": 0.0, "nominal": 1.0, "high": 2.0, "scale": "log"}, "needs low > 0"),
    ({"low": 1.0, "nominal": 1.0}, "needs ['high']"),
    ({"low": 1.0, "nominal": 1.0, "high": 1.0, "spread": 2}, "unknown robustness.parameters.mass_scale key"),
], ids=["order", "log-zero", "missing", "unknown-key"])
def test_bad_ranges_name_the_key(entry, message):
    with pytest.raises(ValueError, match="robustness.parameters.mass_scale") as info:
        _spec(mass_scale=entry)
    assert message in str(info.value)


def test_bad_batch_index_names_the_key(tmp_path):
    with pytest.raises(ValueError, match=r"robustness.batch must be in 0..1"):
        run_job(_cfg(tmp_path, "robustness.draws=4", "robustness.batch_size=2", "robustness.batch=2"))
    # In a sweep, the batches after the first of a cell take its composed config with their
    # own index (hydra_plugins/lt_sweeper), and the one past the end still fails the check.
    proc = _lt_run(["experiment=robustness", "robot=3sps,6pus", "ctrl=pid", "task.duration=0.6",
                    "metrics.transient_s=0.3", "robustness.draws=4", "robustness.batch_size=2",
                    "robustness.batch=range(0,3)", f"results_dir={tmp_path}/sweep"])
    assert proc.returncode != 0
    assert proc.stderr.strip().splitlines()[-1] == ("lt-run: error: robustness.batch must be in 0..1 "
                                                    "(4 draws in batches of 2), got 2")
    assert not (tmp_path / "sweep").exists()


def test_a_transient_past_the_task_end_names_both_keys(tmp_path):
    with pytest.raises(ValueError, match=r"transient \(0.6 s.*must end before the task \(0.6 s, task.duration\)"):
        run_job(_cfg(tmp_path, "robustness.draws=2", "robustness.batch_size=2", "metrics.transient_s=0.6"))
    assert not (tmp_path / "robustness").exists()
    # A sweep checks it before launching (and compiles its kernels on a shortened task all the same).
    proc = _lt_run(["experiment=robustness", "robot=3sps", "ctrl=pid", "task.duration=0.6", "metrics.transient_s=0.6",
                    "robustness.draws=4", "robustness.batch_size=2", "robustness.batch=range(0,2)",
                    f"results_dir={tmp_path}/sweep"])
    assert proc.returncode != 0
    assert proc.stderr.strip().splitlines()[-1].startswith("lt-run: error: robustness: the transient (0.6 s")
    assert not (tmp_path / "sweep").exists()


@pytest.mark.parametrize("override, message", [
    ("~robustness.success.lock_fraction", r"robustness.success needs exactly lock_radius_mm, lock_fraction"),
    ("robustness.success.lock_radius_mm=0.0", r"robustness.success.lock_radius_mm must be > 0"),
    ("robustness.success.lock_fraction=1.5", r"robustness.success.lock_fraction must be in \(0, 1\]"),
], ids=["missing", "radius", "fraction"])
def test_bad_success_criteria_name_the_key(tmp_path, override, message):
    with pytest.raises(ValueError, match=message):
        run_job(_cfg(tmp_path, "robustness.draws=2", "robustness.batch_size=2", override))


# -- statistics --------------------------------------------------------------------------
@pytest.mark.parametrize("k, n", [(0, 10), (1, 10), (5, 10), (10, 10), (37, 1000), (999, 1000), (3, 7)],
                         ids=lambda v: str(v))
def test_clopper_pearson_matches_scipy(k, n):
    low, high = stats.clopper_pearson(k, n)
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    assert low == pytest.approx(ci.low, abs=1e-12) and high == pytest.approx(ci.high, abs=1e-12)


def test_clopper_pearson_rejects_impossible_counts():
    with pytest.raises(ValueError, match="0 <= successes <= trials"):
        stats.clopper_pearson(11, 10)


def _synthetic():
    # 2 controllers x 40 draws; "a" always succeeds, "b" succeeds only at level < 0.5.
    level = np.tile((np.arange(40) + 0.5) / 40, 2)
    ctrl = np.repeat(["a", "b"], 40)
    return pd.DataFrame({"robot": "3sps", "ctrl": ctrl, "level": level, "status": "ok",
                         "success": (ctrl == "a") | (level < 0.5), "p_mass_scale": 0.7 + 0.6 * level,
                         "p_dist_amp_scale": 2.0 * level, "rmse_after_angles_mrad": np.tile(np.arange(40.0), 2),
                         "miss_rms_mm": 1.0})


def test_degradation_curve_counts_per_bin():
    curve = stats.degradation_curve(_synthetic(), "level", edges=(0.0, 0.5, 1.0))
    b = curve[curve.ctrl == "b"]
    assert list(b.n) == [20, 20] and list(b.successes) == [20, 0]
    assert list(curve[curve.ctrl == "a"].rate) == [1.0, 1.0]
    assert b.ci_high.iloc[1] == pytest.approx(binomtest(0, 20).proportion_ci(method="exact").high)


def _prcc_by_residuals(X, y):
    """PRCC as defined: the correlation of the residuals of rank(x_j) and rank(y), each
    regressed (least squares, with an intercept) on the ranks of the other inputs."""
    from scipy.stats import rankdata

    R = np.column_stack([rankdata(c) for c in X.T])
    ry = rankdata(y)
    out = []
    for j in range(X.shape[1]):
        A = np.column_stack([np.ones(len(y)), np.delete(R, j, axis=1)])
        res_x = R[:, j] - A @ np.linalg.lstsq(A, R[:, j], rcond=None)[0]
        res_y = ry - A @ np.linalg.lstsq(A, ry, rcond=None)[0]
        out.append(np.corrcoef(res_x, res_y)[0, 1])
    return np.array(out)


def test_partial_rank_correlation_matches_its_definition_and_removes_a_confounder():
    from scipy.stats import spearmanr

    rng = np.random.default_rng(4)
    n = 2000
    level = rng.uniform(0, 1, n)
    # Every input grows with a shared level, as the study's one-sided parameters do;
    # the output depends on x0 (monotonically, not linearly) and on x2, not on x1.
    X = np.column_stack([level * rng.uniform(0, 1, n), level * rng.uniform(0, 1, n), rng.uniform(-1, 1, n)])
    y = -np.exp(3 * X[:, 0]) + 0.5 * X[:, 2] + 0.05 * rng.normal(size=n)
    r = stats.partial_rank_correlation(X, y)
    np.testing.assert_allclose(r, _prcc_by_residuals(X, y), rtol=0, atol=1e-12)
    assert r[0] < -0.9 and r[2] > 0.5 and abs(r[1]) < 0.1
    # A plain rank correlation credits x1 with x0's effect through the shared level.
    assert spearmanr(X[:, 1], y).statistic < -0.3
    # Ranks only: a monotone change of an input changes nothing.
    np.testing.assert_allclose(stats.partial_rank_correlation(np.column_stack([np.exp(X[:, 0]), X[:, 1:]]), y), r,
                               rtol=0, atol=1e-12)


def test_partial_rank_correlation_rejects_what_it_cannot_define():
    X = np.random.default_rng(0).uniform(size=(40, 3))
    assert np.all(np.isnan(stats.partial_rank_correlation(X, np.ones(40))))        # constant output
    assert np.all(np.isnan(stats.partial_rank_correlation(X, 2 * X[:, 1] + 1)))    # output is an input
    with pytest.raises(ValueError, match="constant"):
        stats.partial_rank_correlation(np.column_stack([X, np.ones(40)]), X[:, 0])
    with pytest.raises(ValueError, match="at least 6 samples"):
        stats.partial_rank_correlation(X[:5], X[:5, 0])
    with pytest.raises(ValueError, match="finite"):
        stats.partial_rank_correlation(np.where(X > 0.99, np.nan, X), X[:, 0])
    with pytest.raises(ValueError, match="shape|need inputs"):
        stats.partial_rank_correlation(X, X[:30, 0])


def test_sensitivity_names_what_each_cells_time_in_lock_depends_on():
    rng = np.random.default_rng(7)
    frames = []
    for ctrl, driver in (("a", "p_geometry_mm"), ("b", "p_dist_amp_scale")):
        n = 300
        p = {"p_geometry_mm": rng.uniform(0, 0.05, n), "p_dist_amp_scale": rng.uniform(0, 2, n),
             "p_mass_scale": rng.uniform(0.7, 1.3, n), "p_noise_scale": np.ones(n)}
        lock = 1.0 - p[driver] / p[driver].max() + 0.05 * rng.uniform(size=n)
        status = np.where(np.arange(n) < 20, "diverged", "ok")
        # Counted, the diverged draws would weaken the driver's PRCC to about -0.85 (and make n 300).
        lock = np.where(status == "ok", lock, 1.0 + p[driver])
        frames.append(pd.DataFrame({"robot": "6pus", "ctrl": ctrl, "status": status, "lock_fraction": lock, **p}))
    frames.append(frames[0].iloc[:25].assign(ctrl="few"))
    table = stats.sensitivity(pd.concat(frames, ignore_index=True))
    assert set(table["ctrl"]) == {"a", "b"}                      # "few" has 5 finished draws
    assert set(table["parameter"]) == {"geometry_mm", "dist_amp_scale", "mass_scale"}  # noise_scale is constant
    assert (table["n"] == 280).all()
    for ctrl, driver in (("a", "geometry_mm"), ("b", "dist_amp_scale")):
        cell = table[table["ctrl"] == ctrl].set_index("parameter")["prcc"]
        assert cell[driver] < -0.9 and cell.drop(driver).abs().max() < 0.2
    with pytest.raises(ValueError, match="no column 'miss'"):
        stats.sensitivity(frames[0], output="miss")


def test_success_map_cells_partition_the_draws():
    grid = stats.success_map(_synthetic())
    assert grid.groupby("ctrl").n.sum().tolist() == [40, 40]
    assert set(grid.columns) >= {"x_low", "x_high", "y_low", "y_high", "rate", "ci_low", "ci_high"}


def test_percentiles_are_numpys_over_ok_draws():
    rows = _synthetic()
    rows.loc[0, "status"] = "diverged"
    table = stats.percentiles(rows)
    a = table[table.ctrl == "a"].iloc[0]
    assert a.n_ok == 39
    assert a.rmse_after_angles_mrad_p95 == pytest.approx(np.percentile(np.arange(1.0, 40), 95))


# -- the study ---------------------------------------------------------------------------
def _check_rows(rows, n_draws):
    assert list(rows.draw) == list(range(n_draws))
    assert set(rows.status) <= set(STATUSES)
    assert rows.lock_fraction.between(0.0, 1.0).all()
    assert (rows.success == ((rows.status == "ok") & (rows.lock_fraction >= 0.99))).all()
    ok = rows[rows.status == "ok"]
    assert np.isfinite(ok[["rmse_after_angles_mrad", "max_error_after_angles_mrad", "miss_rms_mm"]]).all().all()
    assert (ok.max_error_after_angles_mrad >= ok.rmse_after_angles_mrad).all()
    for name in PARAMETERS:
        # The 6-PUS's sliders are massless (conf/robot/6pus.yaml): scaling them changes nothing.
        ignored = (rows.robot == "6pus") if name == "leg_inertia_scale" else np.zeros(len(rows), bool)
        column = rows[f"p_{name}"]
        assert column[ignored].isna().all() and column[~ignored].notna().all(), name


@pytest.fixture(scope="module")
def reference_rows(tmp_path_factory):
    results = tmp_path_factory.mktemp("reference")
    run_job(_cfg(results, "robot=6pus", "ctrl=fsmc", "robustness.draws=9", "robustness.batch_size=50"))
    return _rows(results)


def test_every_row_column_is_documented(reference_rows):
    import re

    import lt.robust.batch as batch

    table = batch.__doc__.split("A row's columns:")[1].split("\n\n")[1]
    names = set()
    for line in table.splitlines()[1:-1]:
        names.update(re.findall(r"``(\w+|p_<parameter>)``", line.split("  ")[0]))
    names = (names - {"p_<parameter>"}) | {f"p_{n}" for n in PARAMETERS}
    assert names == set(reference_rows.columns) | set(TIMING)


@pytest.mark.parametrize("batch_size", [1, 7], ids=["batch1", "batch7"])
def test_rows_do_not_depend_on_the_batch_size(tmp_path, reference_rows, batch_size):
    run_job(_cfg(tmp_path, "robot=6pus", "ctrl=fsmc", "robustness.draws=9", f"robustness.batch_size={batch_size}"))
    assert len(list((tmp_path / "robustness" / "6pus_fsmc").glob("batch_*.parquet"))) == -(-9 // batch_size)
    rows = _rows(tmp_path)
    _check_rows(rows, 9)
    pd.testing.assert_frame_equal(rows, reference_rows)


def test_rows_do_not_depend_on_the_workers(tmp_path, reference_rows):
    """Two joblib workers through lt-run, one job per batch of 3. The experiment's sweep
    derives its batches from the draws and the batch size: 9 draws in 3s are 3 jobs."""
    proc = _lt_run(["experiment=robustness", "robot=6pus", "ctrl=fsmc", "task.duration=0.6", "metrics.transient_s=0.3",
                    "robustness.draws=9", "robustness.batch_size=3", "hydra.launcher.n_jobs=2",
                    f"results_dir={tmp_path}"])
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "3/3 jobs" in proc.stderr
    files = sorted(p.name for p in (tmp_path / "robustness" / "6pus_fsmc").glob("batch_*.parquet"))
    assert files == ["batch_0.parquet", "batch_1.parquet", "batch_2.parquet"]
    pd.testing.assert_frame_equal(_rows(tmp_path), reference_rows)


def test_the_studys_sweep_covers_every_batch_of_any_size():
    from lt.schema import n_batches

    assert [n_batches(d, b) for d, b in ((1000, 100), (1001, 100), (9, 3), (10, 3), (1, 50))] == [10, 11, 3, 4, 1]
    # Not a study: one batch, whose job's settings then refuse the value by name.
    assert [n_batches(d, b) for d, b in ((0, 10), (10, 0), (2.5, 1), ("10", 1), (True, 1))] == [1] * 5
    # What the sweeper reads: its params, resolved in the composed config.
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from lt.config import conf_dir
    from lt.schema import register_schemas

    register_schemas()
    with initialize_config_dir(config_dir=str(conf_dir()), version_base="1.3"):
        cfg = hydra_compose("config", overrides=["experiment=robustness", "robustness.draws=250",
                                                 "robustness.batch_size=30"], return_hydra_config=True)
    assert cfg.hydra.sweeper.params["robustness.batch"] == "range(0,9)"


@pytest.mark.parametrize("override, message", [
    ("robustness.draws=2.5", "robustness.draws must be an integer, got 2.5"),
    ("robustness.batch_size=many", "robustness.batch_size must be an integer, got 'many'"),
    ("robustness.batch=1.5", "robustness.batch must be an integer, got 1.5"),
])
def test_a_count_that_is_not_an_integer_is_refused_not_rounded(tmp_path, override, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        run_job(_cfg(tmp_path, override))


def test_a_workers_later_batches_reuse_the_cell_and_match_a_fresh_build(tmp_path):
    """A process builds a cell's experiment once: its second batch runs on the experiment
    built for the first, with its own config, and gives the rows a fresh build gives."""
    import json

    import lt.robust.batch as batch

    cell = ["robot=3sps", "ctrl=pid_tuned", "robustness.draws=6", "robustness.batch_size=3"]
    batch._CELLS.clear()
    run_job(_cfg(tmp_path / "reused", *cell, "robustness.batch=0"))
    first = next(iter(batch._CELLS.values()))
    run_job(_cfg(tmp_path / "reused", *cell, "robustness.batch=1"))
    assert len(batch._CELLS) == 1 and next(iter(batch._CELLS.values())) is first
    batch._CELLS.clear()
    run_job(_cfg(tmp_path / "fresh", *cell, "robustness.batch=1"))
    assert next(iter(batch._CELLS.values())) is not first
    reused = pq.read_table(batch_path(tmp_path / "reused", "3sps_pid_tuned", 1))
    fresh = pq.read_table(batch_path(tmp_path / "fresh", "3sps_pid_tuned", 1))
    pd.testing.assert_frame_equal(reused.to_pandas().drop(columns=TIMING), fresh.to_pandas().drop(columns=TIMING))
    stored = json.loads(reused.schema.metadata[b"lt_robustness_config"])
    assert stored["robustness"]["batch"] == 1


def test_resume_after_kill_redoes_only_the_unfinished_batches(tmp_path):
    args = ["experiment=robustness", "hydra.mode=RUN", "robot=3sps", "ctrl=pid", "task.duration=0.6",
            "metrics.transient_s=0.3", "robustness.draws=8", "robustness.batch_size=2", f"results_dir={tmp_path}"]
    killed = _lt_run(args, env={KILL_AFTER_ENV: "5"})
    assert killed.returncode == -9, killed.stderr[-3000:]
    folder = tmp_path / "robustness" / "3sps_pid"
    assert sorted(p.name for p in folder.glob("batch_*.parquet")) == ["batch_0.parquet", "batch_1.parquet"]
    first = {p.name: p.stat().st_mtime_ns for p in folder.glob("batch_*.parquet")}
    # A batch cut short on disk (a truncated file) is redone too.
    data = batch_path(tmp_path, "3sps_pid", 1).read_bytes()
    batch_path(tmp_path, "3sps_pid", 1).write_bytes(data[: len(data) // 2])
    resumed = _lt_run(args)
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert batch_path(tmp_path, "3sps_pid", 0).stat().st_mtime_ns == first["batch_0.parquet"]
    for path in folder.iterdir():
        assert not path.name.startswith("."), f"temporary file left behind: {path}"
        pq.read_table(path)
    rows = _rows(tmp_path)
    _check_rows(rows, 8)
    fresh = tmp_path / "fresh"
    run_job(_cfg(fresh, "robot=3sps", "ctrl=pid", "robustness.draws=8", "robustness.batch_size=8"))
    pd.testing.assert_frame_equal(rows, _rows(fresh))


def _fixed_world(**values):
    """Overrides that pin every drawn parameter to its nominal value, or to ``values``."""
    spec = _spec()
    pinned = {n: values.get(n, getattr(spec, n).nominal) for n in PARAMETERS}
    return [f"robustness.parameters.{n}={{low: {v}, nominal: {v}, high: {v}}}" for n, v in pinned.items()]


def test_a_draw_reads_the_experiments_encoders_at_its_noise_level():
    from lt.robust.world import perturbed_sensor
    from lt.sim.sensing import sensor_from_config

    nominal = sensor_from_config(compose(["experiment=robustness"]).sensing)
    assert nominal.noise_std > 0 and nominal.resolution > 0 and nominal.rate == "observer"
    d = draw(_spec(noise_scale={"low": 3.0, "nominal": 3.0, "high": 3.0}), 5, 2)
    sensor, rng = perturbed_sensor(nominal, d)
    assert (sensor.resolution, sensor.rate) == (nominal.resolution, nominal.rate)
    noise = sensor.record(20000, 3, 1e-3, rng).noise
    # The sample standard deviation of 60,000 normal numbers is within 2 % of sigma (7 sigmas).
    assert np.std(noise) == pytest.approx(3.0 * nominal.noise_std, rel=0.02)
    # The noise is draw (5, 2)'s own stream, whatever the ranges the parameters came from.
    child = np.random.SeedSequence(5).spawn(4)[3].spawn(3)[2].spawn(1)[0]
    expected = 3.0 * nominal.noise_std * np.random.default_rng(child).standard_normal((20000, 3))
    np.testing.assert_array_equal(noise, expected)
    other = draw(_spec(), 5, 2)
    assert other.noise_scale != 3.0
    sensor, rng = perturbed_sensor(nominal, other)
    np.testing.assert_allclose(sensor.record(20000, 3, 1e-3, rng).noise, expected * other.noise_scale / 3.0,
                               rtol=1e-14)


def test_the_encoder_noise_level_of_a_draw_changes_its_error(tmp_path):
    """Two draws of one pinned world, read by encoders with no noise and with 40x the
    nominal noise (20 um, 1 sigma). Without noise the two runs are the same run; with it
    each draw's own noise reaches the loop and the two errors differ."""
    errors = {}
    for scale in (0.0, 40.0):
        results = tmp_path / f"noise{scale:g}"
        run_job(_cfg(results, "robot=3sps", "ctrl=pid", "robustness.draws=2", "robustness.batch_size=2",
                     *_fixed_world(noise_scale=scale)))
        rows = load_rows(results)
        assert (rows.status == "ok").all() and (rows.p_noise_scale == scale).all()
        errors[scale] = rows.rmse_after_angles_mrad.to_numpy()
    assert errors[0.0][0] == errors[0.0][1]
    assert errors[40.0][0] != errors[40.0][1]
    assert np.all(errors[40.0] != errors[0.0][0])


def test_unguarded_unstable_gain_degrades_to_zero(tmp_path):
    """A derivative gain 30x the tuned one, no force limit: stable on the nominal wrist,
    unstable once the platform's inertia drops below about 0.55 of nominal (sampled at 1 kHz,
    kd T / M passes the discrete stability limit). Only the inertia is drawn, and the
    sensing is ideal: the limit is the sampled dynamics', not the noise's. Success here
    is stability: the lock radius is beyond any finite miss, so a draw succeeds when it
    ends ok."""
    fixed = [o for o in _fixed_world() if not o.startswith("robustness.parameters.inertia_scale=")]
    kd = 30 * np.array(compose(["ctrl=pid"]).ctrl.gains["3sps"]["kd"])
    run_job(_cfg(tmp_path, "robot=3sps", "ctrl=pid", "task=tracking_scaled", "sensing=ideal",
                 "robustness.success.lock_radius_mm=1e12", "robot.force_limit=1e9", f"ctrl.gains={{3sps: {{kd: [{','.join(map(str, kd))}], derivative_filter_s: 1e-4}}}}",
                 "robustness.draws=16", "robustness.batch_size=16",
                 "robustness.level={low: 1.0, high: 1.0}",
                 "robustness.parameters.inertia_scale={low: 0.2, nominal: 1.0, high: 1.0}", *fixed))
    rows = load_rows(tmp_path)
    curve = stats.degradation_curve(rows, "p_inertia_scale", edges=(0.2, 0.45, 0.65, 1.0))
    low, high = curve.iloc[0], curve.iloc[-1]
    assert (low.low, high.high) == (0.2, 1.0) and low.n > 0 and high.n > 0
    assert high.rate == 1.0 and low.rate == 0.0
    assert set(rows[rows.p_inertia_scale < 0.45].status) == {"diverged"}


def _slurm_missing() -> str:
    """Why no SLURM job can run here ("" when a controller answers)."""
    if shutil.which("sbatch") is None:
        return "sbatch not found: no SLURM here (scripts/setup_slurm.sh sets one up)"
    try:
        answer = subprocess.run(["sinfo", "-h"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as why:
        return f"sinfo failed ({why}): no SLURM controller answers (scripts/setup_slurm.sh starts one)"
    if answer.returncode != 0:
        return (f"SLURM is installed but no controller answers ({answer.stderr.strip()}); "
                "scripts/setup_slurm.sh starts one")
    return ""


NEEDS_SLURM = pytest.mark.skipif(bool(_slurm_missing()), reason=_slurm_missing() or "SLURM answers")


@NEEDS_SLURM
def test_robustness_study_through_slurm_with_a_killed_job(tmp_path):
    """hydra/launcher=submitit_slurm: one SLURM job per batch. First every batch-1 job kills
    itself mid-batch (the run fails); the rerun redoes exactly those batches, and every row
    matches the same draws simulated in this process."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher", reason="hydra-submitit-launcher (extra: cluster)")
    args = ["-m", "experiment=robustness", "hydra/launcher=submitit_slurm", "robot=3sps,6pus", "ctrl=pid",
            "task.duration=0.6", "metrics.transient_s=0.3", "robustness.draws=4", "robustness.batch_size=2",
            "robustness.batch=range(0,2)", "hydra.launcher.timeout_min=20", "hydra.launcher.cpus_per_task=1",
            f"results_dir={tmp_path}"]
    name = f"lt_test_{os.getpid()}"
    args.append(f"hydra.launcher.name={name}")
    # Without SLURM accounting (sacct), as on the one-node cluster of scripts/setup_slurm.sh,
    # submitit cannot learn that a job died and waits for it: once every job has left the
    # queue, the study is stopped as a user would stop it.
    killed = _lt_popen([*args, f"hydra.sweep.dir={tmp_path}/killed"], env={KILL_AFTER_ENV: "1", KILL_BATCH_ENV: "1"})
    cells = ("3sps_pid", "6pus_pid")
    try:
        deadline = time.monotonic() + 900
        while time.monotonic() < deadline and killed.poll() is None:
            queued = subprocess.run(["squeue", "-h", "-n", name], capture_output=True, text=True).stdout.strip()
            written = [batch_path(tmp_path, c, 0).is_file() for c in cells]
            if all(written) and not queued:
                break
            time.sleep(1)
    finally:
        killed.terminate()
        killed.wait(60)
    assert all(sorted(p.name for p in (tmp_path / "robustness" / c).iterdir()) == ["batch_0.parquet"] for c in cells)
    kept = {c: batch_path(tmp_path, c, 0).stat().st_mtime_ns for c in cells}
    proc = _lt_run([*args, f"hydra.sweep.dir={tmp_path}/resumed"], timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    logs = list((tmp_path / "resumed" / ".submitit").glob("*/*_log.out"))
    assert len(logs) == 4, "one SLURM job per robot x controller x batch"
    assert {c: batch_path(tmp_path, c, 0).stat().st_mtime_ns for c in cells} == kept
    rows = _rows(tmp_path)
    assert len(rows) == 8
    for (robot, ctrl), cell in rows.groupby(["robot", "ctrl"]):
        _check_rows(cell.reset_index(drop=True), 4)
        local = tmp_path / "local" / f"{robot}_{ctrl}"
        run_job(_cfg(local, f"robot={robot}", f"ctrl={ctrl}", "robustness.draws=4", "robustness.batch_size=4"))
        pd.testing.assert_frame_equal(cell.reset_index(drop=True), _rows(local))


def test_summary_tables_are_stored_and_count_every_draw(tmp_path):
    from lt.robust.summary import write_summary

    rows = _synthetic()
    for ctrl, cell in rows.groupby("ctrl"):
        path = batch_path(tmp_path, f"3sps_{ctrl}", 0)
        path.parent.mkdir(parents=True)
        cell.assign(draw=np.arange(len(cell))).to_parquet(path)
    tables = write_summary(tmp_path)
    stored = {p.stem: pd.read_parquet(p) for p in (tmp_path / "robustness_summary").glob("*.parquet")}
    assert set(stored) == {"success", "percentiles", "degradation", "map"}
    for name, table in tables.items():
        pd.testing.assert_frame_equal(stored[name], table)
    assert list(stored["success"].successes) == [40, 20]
    assert stored["degradation"].groupby("ctrl").n.sum().tolist() == [40, 40]
    a = stored["percentiles"].set_index("ctrl").loc["a"]
    for q in (5, 50, 95, 99):
        assert a[f"rmse_after_angles_mrad_p{q}"] == pytest.approx(np.percentile(np.arange(40.0), q))


@pytest.mark.parametrize("low, nominal, high", [(0.0, 0.0, 10.0), (0.2, 1.0, 1.0)], ids=["up", "down"])
def test_one_sided_ranges_use_every_draw(low, nominal, high):
    r = ParameterRange(low=low, nominal=nominal, high=high, name="p")
    values = np.array([r.value(1.0, u) for u in np.linspace(-1, 1, 21)])
    other = high if low == nominal else low
    assert np.all((values - nominal) * (other - nominal) >= 0)
    assert values.min() == pytest.approx(low) and values.max() == pytest.approx(high)
    assert np.sum(values == nominal) == 1


def test_a_parameter_that_changes_nothing_is_recorded_as_nan():
    from lt.robust.world import ignored_parameters, perturbed_disturbance, perturbed_plant
    from lt.sim.experiment import build

    def ignored(*overrides):
        exp = build(compose(["experiment=robustness", *overrides]))
        return exp, ignored_parameters(exp.robot, exp.disturbance, exp.sensor)

    assert ignored("robot=3sps")[1] == ()
    # The 6-PUS's sliders are massless: any scale on them leaves the plant as it was.
    exp, names = ignored("robot=6pus")
    assert names == ("leg_inertia_scale",)
    d = draw(_spec(leg_inertia_scale={"low": 3.0, "nominal": 3.0, "high": 3.0}), 0, 4)
    scaled, unscaled = (perturbed_plant(exp.robot, dataclasses.replace(d, leg_inertia_scale=k)).model
                        for k in (3.0, 1.0))
    assert all(np.array_equal(a, b) for a, b in zip(scaled, unscaled))
    wrist = build(compose(["experiment=robustness", "robot=3sps"])).robot
    scaled, unscaled = (perturbed_plant(wrist, dataclasses.replace(d, leg_inertia_scale=k)).model for k in (3.0, 1.0))
    assert not all(np.array_equal(a, b) for a, b in zip(scaled, unscaled))
    exp, names = ignored("robot=3sps", "disturbance=none", "sensing=ideal")
    assert names == ("dist_amp_scale", "dist_freq_hz", "noise_scale")
    assert perturbed_disturbance(exp.disturbance, d) == exp.disturbance
    columns = d.columns(names)
    assert all(np.isnan(columns[f"p_{n}"]) for n in names)
    assert all(np.isfinite(columns[f"p_{n}"]) for n in PARAMETERS if n not in names)
    with pytest.raises(ValueError, match="unknown drawn parameter"):
        d.columns(("slider_mass",))


def _study_of(path):
    from lt.robust.batch import HASH_KEY

    return pq.read_schema(path).metadata[HASH_KEY].decode()


def test_a_study_with_other_sensing_mismatch_or_gravity_redoes_its_batches(tmp_path):
    cell = ["robot=3sps", "ctrl=pid", "robustness.draws=2", "robustness.batch_size=2"]
    path = batch_path(tmp_path, "3sps_pid", 0)
    run_job(_cfg(tmp_path, *cell))
    first = _study_of(path)
    assert set(_rows(tmp_path)["study"]) == {first}
    seen = {first}
    for change in ("sensing=ideal", "mismatch=default", "gravity=feedforward"):
        run_job(_cfg(tmp_path, *cell, change))
        study = _study_of(path)
        assert study not in seen, change
        seen.add(study)
        assert set(_rows(tmp_path)["study"]) == {study}
    # The batch size is not part of the study: the same draws in other batches are the same study.
    run_job(_cfg(tmp_path / "other", *cell[:2], "robustness.draws=2", "robustness.batch_size=1"))
    assert _study_of(batch_path(tmp_path / "other", "3sps_pid", 1)) == first


def test_a_smaller_study_removes_the_batches_past_its_end(tmp_path):
    cell = ["robot=3sps", "ctrl=pid", "robustness.batch_size=1"]
    run_job(_cfg(tmp_path, *cell, "robustness.draws=4"))
    folder = tmp_path / "robustness" / "3sps_pid"
    assert len(list(folder.glob("batch_*.parquet"))) == 4
    written = {p.name: p.stat().st_mtime_ns for p in folder.glob("batch_*.parquet")}
    # One job of the smaller study (its batch 0) is enough: batches 2 and 3 are not its own.
    run_job(_cfg(tmp_path, *cell, "robustness.draws=2", "robustness.batch=0"))
    assert sorted(p.name for p in folder.glob("batch_*.parquet")) == ["batch_0.parquet", "batch_1.parquet"]
    assert list(_rows(tmp_path)["draw"]) == [0, 1]
    # The number of draws changes no draw's row: batches 0 and 1 were kept, not redone,
    # and a study given more draws again simulates only the new ones.
    # Their rows, down to the loop's wall time, are kept; they now say the study's new
    # size, so no cell reads as incomplete.
    kept = load_rows(tmp_path).drop(columns="study_draws")
    run_job(_cfg(tmp_path, *cell, "robustness.draws=3"))
    rows = load_rows(tmp_path)
    assert list(rows["draw"]) == [0, 1, 2] and set(rows["study_draws"]) == {3}
    pd.testing.assert_frame_equal(rows.iloc[:2].drop(columns="study_draws"), kept)
    now = {p.name: p.stat().st_mtime_ns for p in folder.glob("batch_*.parquet")}
    assert now["batch_2.parquet"] != written["batch_2.parquet"]


def test_a_cell_that_mixes_two_studies_is_refused_by_the_reader_and_the_report(tmp_path, capsys):
    from lt.report.data import StudyError, load_report_data
    from lt.stages import report

    cell = ["robot=3sps", "ctrl=pid", "robustness.draws=2", "robustness.batch_size=1"]
    run_job(_cfg(tmp_path, *cell, "robustness.batch=0"))
    run_job(_cfg(tmp_path, *cell, "robustness.batch=1", "sensing=ideal"))
    with pytest.raises(ValueError, match="3sps_pid holds the draws of 2 different studies"):
        load_rows(tmp_path)
    with pytest.raises(StudyError, match="3sps_pid holds the draws of 2 different studies"):
        load_report_data(tmp_path, allow_study_only=True)
    assert report.main([str(tmp_path), "--out", str(tmp_path / "out"), "--jobs", "1"]) == 2
    assert "2 different studies" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_prcc_p_value_is_spearmans_for_one_input_and_exact_under_the_null():
    from scipy.stats import spearmanr

    rng = np.random.default_rng(3)
    x, y = rng.normal(size=50), rng.normal(size=50)
    y += 0.4 * x
    r = stats.partial_rank_correlation(x[:, None], y)[0]
    assert stats.prcc_p_value(r, 50, 1) == pytest.approx(spearmanr(x, y).pvalue, rel=1e-10)
    # With inputs controlled for, the test has n - 1 - k degrees of freedom: under the null
    # its p-values are uniform, so 5 % fall below 0.05. (n - 2, ignoring the 4 controlled
    # inputs, rejects about 14 % at n = 12: measured on 10,000 p-values.)
    p = np.array([stats.prcc_p_value(stats.partial_rank_correlation(rng.normal(size=(12, 5)), rng.normal(size=12)),
                                     12, 5) for _ in range(1000)]).ravel()
    assert abs(np.mean(p < 0.05) - 0.05) < 0.01  # 5000 p-values: the standard error is 0.003
    with pytest.raises(ValueError, match="no degree of freedom"):
        stats.prcc_p_value(0.5, 6, 5)


def test_map_edges_cover_a_study_drawn_over_wider_ranges():
    assert stats.covering_edges([0.8, 1.2, np.nan], stats.MASS_EDGES) == stats.MASS_EDGES
    edges = stats.covering_edges([0.5, 1.0, 1.6], stats.MASS_EDGES)
    np.testing.assert_allclose(edges, [0.5, 0.775, 1.05, 1.325, 1.6])
    rows = _synthetic()
    rows["p_mass_scale"] = np.linspace(0.5, 1.6, len(rows))
    rows["p_dist_amp_scale"] = np.linspace(0.0, 3.0, len(rows))
    assert stats.map_edges(rows)[0] == edges
    assert stats.success_map(rows)["n"].sum() == len(rows)
    assert stats.success_map(rows, x_edges=stats.MASS_EDGES, y_edges=stats.AMPLITUDE_EDGES)["n"].sum() < len(rows)
