"""What a user meets at the command line: bad input, gains, provenance, timing and progress."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from numba import njit

import lt.control
from lt import jit_cache, store
from lt.config import compose, load_group_yaml
from lt.sim.experiment import build, run_built
from lt.stages.run import progress_line, summary_line

REPO = Path(__file__).resolve().parent.parent


def lt_run(*args, cwd):
    """``lt-run`` from this checkout, as a subprocess (no install needed)."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "lt.stages.run", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=900)


@pytest.mark.parametrize(
    "override, names",
    [
        ("task.duration=abc", "task.duration"),
        ("+nokey=3", "nokey"),
        ("+ctrl.gains.kpp=5", "ctrl.gains.kpp"),
        ("+ctrl.lam=0.5", "ctrl.lam"),
        ("disturbance=floor_5hz disturbance.amplitude=abc", "disturbance.amplitude"),
        ("+sim.foo=3", "sim.foo"),
    ],
    ids=["text-duration", "unknown-top-key", "unknown-gain-table", "gain-outside-the-table", "text-amplitude",
         "unknown-sim-key"],
)
def test_bad_input_is_one_line_naming_the_key_and_leaves_nothing(tmp_path, override, names):
    results = tmp_path / "results"
    proc = lt_run(f"results_dir={results}", *override.split(), cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lt-run: error:") and names in lines[0], proc.stderr
    assert not results.exists(), "a failed start must leave no folder behind"


def test_bad_value_in_a_sweep_fails_before_any_folder(tmp_path):
    results = tmp_path / "results"
    proc = lt_run("-m", f"results_dir={results}", "ctrl=pid,smc", "task.duration=1,abc", cwd=tmp_path)
    assert proc.returncode == 2
    assert "task.duration must be a number, got 'abc'" in proc.stderr
    assert not results.exists()


@pytest.mark.parametrize("mode", [[], ["-m", "ctrl=pid,smc"]], ids=["run", "multirun"])
def test_results_dir_that_is_a_file(tmp_path, mode):
    target = tmp_path / "results"
    target.write_text("not a folder")
    proc = lt_run(*mode, f"results_dir={target}", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"lt-run: error: results_dir {str(target)!r}: {str(target)!r} is a "
                                                "file, not a folder"]
    assert target.read_text() == "not a folder"


def test_gains_per_robot_from_the_command_line_store_only_the_value_used():
    cfg = compose(["ctrl=smc", "ctrl.gains={3sps: {lam: 0.5}}", "results_dir=unused"])
    exp = build(cfg)
    assert exp.controller.gains["lam"] == 0.5
    stored = exp.config["ctrl"]
    assert list(stored["gains"]) == ["3sps"], "only the gains of the robot that ran"
    assert stored["gains"]["3sps"]["lam"] == 0.5 and "lam" not in stored
    # The same gain set through the file gives the same run: the hash holds what ran.
    other = build(compose(["ctrl=smc", "ctrl.gains={6pus: {lam: 0.9}}", "results_dir=unused"]))
    assert other.run_id == build(compose(["ctrl=smc", "results_dir=unused"])).run_id


def test_a_gain_the_scheme_does_not_have_is_refused():
    cfg = load_group_yaml("ctrl", "pid")
    cfg["gains"]["3sps"]["kpp"] = 1.0
    with pytest.raises(ValueError, match="ctrl.gains.3sps.kpp is not a gain of pid"):
        lt.control.resolve_config(cfg, "3sps")


def test_compile_timer_counts_compiling_only():
    @njit
    def fresh(x):
        return np.sin(x) + 1.0

    with jit_cache.compile_timer() as first:
        fresh(0.5)
    with jit_cache.compile_timer() as second:
        fresh(0.7)
    assert first.seconds > 0.0 and second.seconds == 0.0


def test_rows_time_the_simulation_apart_from_compiling():
    exp = build(compose(["task=regulation_scaled", "task.duration=0.5", "results_dir=unused"]))
    outcome = run_built(exp, feasibility=False)
    row, result = outcome.row, outcome.result
    assert row["compile_s"] >= 0.0 and np.isfinite(row["compile_s"])
    assert row["wall_time_s"] == pytest.approx(result.wall_time_s)
    assert row["rtf"] == pytest.approx(result.duration / result.wall_time_s)
    assert row["total_time_s"] >= row["wall_time_s"] + row["compile_s"] - 1e-6


def test_lt_kernels_are_cached_under_the_cache_dir_by_source_hash():
    from lt.sim import loop

    folder = Path(loop.closed_loop._cache._cache_path)
    assert folder.is_relative_to(jit_cache.kernel_cache_dir())
    assert jit_cache.kernel_cache_dir().parent == jit_cache.cache_root() / "numba"


_CALLER = """
import numpy as np
from numba import njit
{imports}


@njit(cache=True)
def angle_sum(x):
    return x.sum(){call}


if __name__ == "__main__":
    print(angle_sum(np.array([0.1, 0.2, 0.3])), angle_sum.stats.cache_hits.total(), angle_sum._cache._cache_path)
"""


@pytest.mark.parametrize("imports_lt", [True, False])
def test_kernels_outside_lt_that_import_it_are_cached_by_lt_sources_hash(tmp_path, imports_lt):
    """A benchmark's kernel that calls lt's kernels must not keep old lt machine code: its
    cache sits under lt's source-hash folder; a module without lt keeps numba's cache."""
    imports, call = ("from lt.rotations import rot_rows_one", " + rot_rows_one(x)[0][0]") if imports_lt else ("", "")
    (tmp_path / "caller.py").write_text(_CALLER.format(imports=imports, call=call))
    env = {**os.environ, "LT_CACHE_DIR": str(tmp_path / "cache")}
    # lt is imported first in both cases, so that its locators are installed and decide.
    command = [sys.executable, "-c", "import lt, runpy; runpy.run_path('caller.py', run_name='__main__')"]
    runs = [subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, check=True).stdout.split()
            for _ in range(2)]
    assert [r[1] for r in runs] == ["0", "1"]  # compiled, then loaded from the cache
    assert float(runs[1][0]) == pytest.approx(0.6 + (np.cos(0.2) * np.cos(0.3) if imports_lt else 0.0))
    folder = Path(runs[1][2])
    if imports_lt:
        assert folder.parent == tmp_path / "cache" / "numba" / jit_cache.sources_hash() / "callers"
    else:
        assert not folder.is_relative_to(tmp_path / "cache")


def test_source_hash_follows_kernel_sources_only(tmp_path):
    import shutil

    copy = tmp_path / "lt"
    shutil.copytree(jit_cache.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = jit_cache.sources_hash(copy)
    names = {str(p.relative_to(copy)) for p in jit_cache.kernel_sources(copy)}
    assert {"sim/loop.py", "robots/kernels.py", "rotations.py"} <= names
    assert not any(n.startswith(("report/", "stages/")) for n in names)
    (copy / "report" / "build.py").write_text((copy / "report" / "build.py").read_text() + "\n# edited\n")
    jit_cache.sources_hash.cache_clear()
    assert jit_cache.sources_hash(copy) == before
    (copy / "rotations.py").write_text((copy / "rotations.py").read_text() + "\n# edited\n")
    jit_cache.sources_hash.cache_clear()
    assert jit_cache.sources_hash(copy) != before


def _save_many(folder: str, tag: str, n: int) -> None:
    from numba.core import caching

    jit_cache.install()
    cache = caching.IndexDataCacheFile(folder, "kernel-1.py311", "stamp")
    for k in range(n):
        cache.save((tag, k), f"{tag}-{k}")


def test_processes_saving_one_kernel_at_once_never_mix_their_entries(tmp_path):
    """numba picks a data file by reading the index first: unlocked, two workers could both
    take file 1, and one type's signature then named the other's machine code."""
    import multiprocessing

    from numba.core import caching

    ctx = multiprocessing.get_context("spawn")
    workers = [ctx.Process(target=_save_many, args=(str(tmp_path), tag, 60)) for tag in ("sps3", "pus6")]
    for w in workers:
        w.start()
    for w in workers:
        w.join(120)
        assert w.exitcode == 0
    jit_cache.install()
    cache = caching.IndexDataCacheFile(str(tmp_path), "kernel-1.py311", "stamp")
    index = cache._load_index()
    assert len(index) == 120 and len(set(index.values())) == 120
    for (tag, k) in index:
        assert cache.load((tag, k)) == f"{tag}-{k}"


def test_an_unreadable_index_never_reuses_a_data_file(tmp_path):
    from numba.core import caching

    jit_cache.install()
    cache = caching.IndexDataCacheFile(str(tmp_path), "kernel-1.py311", "stamp")
    cache.save("first", "one")
    index = tmp_path / "kernel-1.py311.nbi"
    index.write_bytes(index.read_bytes()[:-5])  # a type this process cannot unpickle reads the same way
    cache.save("second", "two")
    assert sorted(p.name for p in tmp_path.glob("*.nbc")) == ["kernel-1.py311.1.nbc", "kernel-1.py311.2.nbc"]
    assert cache.load("second") == "two"
    assert cache._load_data("kernel-1.py311.1.nbc") == "one"


_KERNEL_FROM_CACHE = """
import sys
import numpy as np
import lt.robots
from lt.robots import kernels
robot = lt.robots.make("3sps")
x = robot.home_pose + np.array([0.02, -0.03, 0.01])
for op in sys.argv[1:]:
    if op == "ik":
        kernels.ik_batch(robot.model, x[None])
    else:
        J = kernels.jacobian_batch(robot.model, x[None])[0]
        h = 1e-6
        fd = np.stack([(robot.inverse_kinematics(x + h * e) - robot.inverse_kinematics(x - h * e)) / (2 * h)
                       for e in np.eye(3)], axis=1)
        assert J.shape == fd.shape, J.shape
        assert np.allclose(J, fd, atol=1e-6), (J, fd)
"""


@pytest.mark.slow
def test_kernels_compiled_in_different_processes_never_share_a_symbol(tmp_path):
    """numba numbered compiled functions per process, so the inverse-kinematics and
    Jacobian overloads, compiled first each in its own process, got one symbol name; a
    process loading both from the cache then ran IK for the Jacobian (numba issue 10486)."""
    env = {**os.environ, "LT_CACHE_DIR": str(tmp_path), "PYTHONPATH": str(REPO)}
    for ops in (["ik"], ["jac"], ["ik", "jac"]):
        run = subprocess.run([sys.executable, "-c", _KERNEL_FROM_CACHE, *ops], env=env, capture_output=True,
                             text=True, timeout=600)
        assert run.returncode == 0, f"{ops}: {run.stderr[-2000:]}"


def test_provenance_of_a_checkout():
    commit = store.git_commit()
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    assert commit.removesuffix("-dirty") == head.stdout.strip()
    version, _, digest = store.source_hash().rpartition("+")
    assert version == store.package_version() and len(digest) == 16


def test_summary_line_puts_the_status_first_to_three_figures():
    exp = build(compose(["task=regulation", "results_dir=unused"]))
    row = {"status": "diverged", "rmse_after_omega": 7.1234e-10, "rmse_after_phi": 0.0123456, "rmse_after_psi": np.nan,
           "miss_rms_mm": 4.56789, "rtf": 152.345, "compile_s": 12.345}
    line = summary_line(exp, row)
    assert line.startswith("diverged: 3sps pid regulation none")
    assert "omega 7.12e-07, phi 12.3, psi nan" in line and "(mrad)" in line
    assert "miss 4.57 mm" in line and "rtf 152" in line and "compile 12.3 s" in line


def test_progress_line_counts_only_work_for_the_eta():
    line = progress_line(["skipped", "cached", "ok", "ok"], total=10, elapsed=20.0)
    # Two runs took 20 s: 6 jobs left at 10 s each.
    assert line == "[lt-run] 4/10 jobs (1 skipped, 1 done before), 6 to go, ETA 60 s"
    assert progress_line(["skipped"], total=3, elapsed=1.0).endswith("ETA unknown")


def test_sweep_progress_is_written_to_a_log(tmp_path):
    proc = lt_run("-m", f"results_dir={tmp_path / 'r'}", "ctrl=pid,ctc", "task=regulation,circle",
                  "task.duration=0.05", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    progress = [line for line in proc.stderr.splitlines() if line.startswith("[lt-run]")]
    assert len(progress) == 4 and progress[-1].startswith("[lt-run] 4/4 jobs (2 skipped, 0 done before)")
    again = lt_run("-m", f"results_dir={tmp_path / 'r'}", "ctrl=pid,ctc", "task=regulation,circle",
                   "task.duration=0.05", cwd=tmp_path)
    assert "[lt-run] 4/4 jobs (2 skipped, 2 done before), 0 to go" in again.stderr


def test_a_finished_single_run_exits_at_once_with_its_output_and_log_complete(tmp_path):
    results = tmp_path / "r"
    proc = lt_run(f"results_dir={results}", "task.duration=0.5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    output = (proc.stdout + proc.stderr).splitlines()
    summary = [line for line in output if "[lt.run][INFO] - ok: 3sps pid regulation_scaled" in line]
    assert len(summary) == 1, proc.stderr
    (log,) = (results / "hydra").glob("*/run.log")
    assert log.read_text().rstrip().endswith(summary[0].split("[lt.run][INFO] - ", 1)[1])
    runs = store.load_runs(results)
    assert len(runs) == 1 and runs.status.iloc[0] == "ok"


def _results_with_a_corrupt_run(tmp_path) -> Path:
    results = tmp_path / "r"
    proc = lt_run("-m", f"results_dir={results}", "ctrl=pid,ctc", "task.duration=0.2", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    files = sorted((results / "runs").glob("*.parquet"))
    files[0].write_bytes(files[0].read_bytes()[:100])
    return files[0]


def test_lt_check_names_a_truncated_file_as_corrupt(tmp_path, capsys):
    from lt.stages import check

    broken = _results_with_a_corrupt_run(tmp_path)
    assert store.corrupt_files(tmp_path / "r") == [broken]
    thresholds = tmp_path / "t.yaml"
    thresholds.write_text("thresholds:\n  - name: pid runs\n    select: {ctrl: pid}\n    status: ok\n")
    code = check.main([str(tmp_path / "r"), "--thresholds", str(thresholds)])
    err = capsys.readouterr().err
    assert code == 1 and f"corrupt: {broken}" in err


def test_lt_report_names_a_truncated_file_as_corrupt(tmp_path):
    broken = _results_with_a_corrupt_run(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-m", "lt.stages.report", str(tmp_path / "r"), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, env=env, timeout=900)
    assert f"corrupt: {broken}" in proc.stderr, proc.stderr
    pq.read_table(sorted((tmp_path / "r" / "runs").glob("*.parquet"))[-1])


def test_runs_of_different_columns_and_types_read_as_pandas_joins_them(tmp_path):
    """The runs folder is joined as Arrow tables; the frame must be what pandas' own join
    of the files gives, also for a column missing from a file and for types Arrow cannot
    unify (a column written as text by one version and as a number by another)."""
    import pandas as pd

    for name, frames in (("same", [{"run_id": "a", "x": 1.0, "s": "p"}, {"run_id": "b", "x": 2.5}]),
                         ("mixed", [{"run_id": "a", "x": 1.0}, {"run_id": "b", "x": "n/a"}])):
        folder = tmp_path / name / "runs"
        folder.mkdir(parents=True)
        for row in frames:
            pd.DataFrame([row]).to_parquet(folder / f"{row['run_id']}.parquet", index=False)
        (folder / "cut.parquet").write_bytes(b"PAR1 truncated")
        expected = pd.concat([pd.DataFrame([row]) for row in frames], ignore_index=True)
        got = store.load_runs(tmp_path / name)
        assert list(got.columns) == list(expected.columns)
        assert got.astype(str).equals(expected.astype(str)), (got, expected)


_COLD_LOOP = """
import json, sys
import numpy as np
from numba.core import event
from lt.config import compose
from lt.sim import ahead
from lt.sim.experiment import build, run_built

compiled = []

class Names(event.Listener):
    def on_start(self, e):
        compiled.append(e.data["dispatcher"].py_func.__qualname__)

    def on_end(self, e):
        pass

event.register("numba:compile", Names())
exp = build(compose(sys.argv[1:]))
with ahead.spare_core():
    result = run_built(exp).result
np.savez("cold.npz", x=result.x, tau=result.tau, u=result.u)
print(json.dumps({"compiled": compiled, "status": result.status}))
"""


@pytest.mark.slow
@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="one core: a cold loop compiles in one process")
def test_a_cold_loop_compiles_its_plant_on_a_second_core(tmp_path):
    """From an empty cache, the forked process compiles the RK4 plant step; this process
    loads it from the cache instead of compiling it, and the run is the serial run."""
    overrides = ["robot=3sps", "ctrl=smc", "task=regulation_scaled", "task.duration=0.05"]
    env = {**os.environ, "LT_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(REPO)}
    run = subprocess.run([sys.executable, "-c", _COLD_LOOP, *overrides], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["status"] == "ok", out["status"]
    compiled = set(out["compiled"])
    assert {"closed_loop", "controller_step"} <= compiled, sorted(compiled)
    assert not {"rk4_step", "read_encoders", "first_limit", "physical_batch"} & compiled, sorted(compiled)
    assert list((tmp_path / "cache" / "numba").glob("*/loops/*")), "no marker of the compiled loop"
    serial = run_built(build(compose(overrides))).result
    cold = np.load(tmp_path / "cold.npz")
    for name in ("x", "tau", "u"):
        assert np.array_equal(cold[name], getattr(serial, name), equal_nan=True), name


def test_only_a_cold_loop_with_a_spare_core_forks(monkeypatch):
    from lt.sim import ahead

    forks = []
    monkeypatch.setattr(ahead, "compile_parts", lambda *args: forks.append(args))
    exp = build(compose(["robot=3sps", "ctrl=pid", "task=regulation_scaled", "task.duration=0.01"]))
    run_built(exp)
    assert not forks  # no spare core granted
    monkeypatch.setattr(ahead, "_cores", lambda: 2)
    with ahead.spare_core():
        run_built(exp)
    assert not forks  # compiled in this process already
    monkeypatch.setattr(ahead, "_cores", lambda: 1)
    with ahead.spare_core():
        assert not ahead._ALLOWED[0]
    assert not ahead._ALLOWED[0]


def test_waiting_for_a_forked_compile_counts_as_compiling():
    from lt.sim import ahead

    pid = os.fork()
    if pid == 0:
        time.sleep(0.5)
        os._exit(0)
    with jit_cache.compile_timer() as waited:
        ahead.reap(pid)
    assert waited.seconds >= 0.45, waited.seconds


def test_the_sweep_marker_names_the_kernel_choices_only(monkeypatch):
    from lt.stages.run import sweep_marker

    groups = [[["robot=3sps", "ctrl=pid", "results_dir=a", "hydra.sweep.dir=x", "task=circle"]]]
    marker = sweep_marker(groups)
    # Where results go, the sweep folder and the task change no kernel: the same marker.
    assert sweep_marker([[["robot=3sps", "ctrl=pid", "results_dir=b", "hydra.sweep.dir=y", "task=letter_m"]]]) == marker
    assert sweep_marker([[["robot=3sps", "ctrl=fpd", "results_dir=a", "hydra.sweep.dir=x", "task=circle"]]]) != marker
    assert sweep_marker([[["robot=3sps", "ctrl=pid"], ["robot=6pus", "ctrl=pid"]]]) != marker
    # An edit of any source or config file asks for the kernel jobs' configs again.
    monkeypatch.setattr(store, "source_hash", lambda: "0.0+edited")
    assert sweep_marker(groups) != marker


def test_a_finished_sweep_stops_its_workers_and_leaves_nothing_behind(tmp_path):
    """A sweep that finished ends at once (``lt.stages.run.main``): its pool's workers are
    stopped and joblib's temporary folders removed, with every run stored."""
    results = tmp_path / "r"
    marker = f"lt-test-{os.getpid()}-{time.time_ns()}"
    env = {**os.environ, "PYTHONPATH": str(REPO), "LT_TEST_SWEEP": marker}
    proc = subprocess.Popen([sys.executable, "-m", "lt.stages.run", "-m", f"results_dir={results}", "ctrl=pid,smc,ctc",
                             "task.duration=0.2", "hydra.launcher.n_jobs=2"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, stderr = proc.communicate(timeout=900)
    assert proc.returncode == 0, stderr[-3000:]
    assert "leaked" not in stderr and "Traceback" not in stderr, stderr[-3000:]
    runs = store.load_runs(results)
    assert sorted(runs.ctrl) == ["ctc", "pid", "smc"] and set(runs.status) == {"ok"}

    def marked() -> list[str]:
        found = []
        for environ in Path("/proc").glob("[0-9]*/environ"):
            try:
                if marker.encode() in environ.read_bytes():
                    found.append(environ.parent.name)
            except OSError:
                pass
        return found

    assert marked() == [], "a worker of the sweep outlived it"
    assert not list(Path("/dev/shm").glob(f"joblib_memmapping_folder_{proc.pid}_*"))
