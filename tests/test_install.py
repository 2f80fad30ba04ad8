"""The project as a user gets it: the console scripts, and the configs found from a
wheel installed into a fresh virtual environment, used outside the repository."""

import json
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from lt import store

REPO = Path(__file__).resolve().parent.parent


def _run(cmd, **kwargs):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kwargs)


NEEDS_LT_RUN = pytest.mark.skipif(shutil.which("lt-run") is None, reason="lt-run is not installed (pip install .)")


@NEEDS_LT_RUN
def test_lt_run_small_grid(tmp_path):
    proc = _run(["lt-run", "-m", f"results_dir={tmp_path}", "robot=3sps,6pus", "ctrl=pid,ctc", "task=regulation,circle",
                 "task.duration=0.5"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    runs = store.load_runs(tmp_path)
    # 2 robots x 2 controllers x 2 tasks, less the circle on the wrist (skipped).
    assert len(runs) == 6 and runs.run_id.is_unique
    assert set(runs.columns) >= {"run_id", "robot", "ctrl", "task", "disturbance", "status", "rmse_phi",
                                 "settling_time_phi", "miss_rms_mm", "wall_time_s", "rtf"}
    log = proc.stdout + proc.stderr
    assert "skip" in log and "no position axes" in log
    ts = store.load_timeseries(tmp_path, runs.run_id.iloc[0])
    assert {"t", "ref_phi", "x_phi", "u_phi", "tau_1"} <= set(ts.columns)


@NEEDS_LT_RUN
def test_lt_run_config_error_exits_non_zero(tmp_path):
    proc = _run(["lt-run", f"results_dir={tmp_path}", "sim.substeps=2"], cwd=tmp_path)
    assert proc.returncode != 0
    assert "substeps" in proc.stderr
    assert not (tmp_path / "runs").exists()


@NEEDS_LT_RUN
def test_killed_sweep_resumes_without_duplicates(tmp_path):
    cmd = ["lt-run", "-m", f"results_dir={tmp_path}", "ctrl=pid,smc,fpd,fsmc,ctc", "disturbance=none,floor_5hz",
           "task.duration=3", "hydra.launcher.n_jobs=2"]
    # The sweep kills its own process group once two runs are stored (lt.stages.run's fault hook).
    env = {**os.environ, "LT_KILL_AFTER_RUNS": "2"}
    proc = subprocess.Popen(cmd, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env)
    assert proc.wait(timeout=600) == -signal.SIGKILL
    runs_dir = tmp_path / "runs"
    first = sorted(runs_dir.glob("*.parquet"))
    assert 2 <= len(first) < 10, "the kill must land in the middle of the sweep"
    # A run whose file was cut short (a crash mid-write on another file system) is not done.
    first[0].write_bytes(first[0].read_bytes()[:100])
    again = _run(cmd, cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert (again.stdout + again.stderr).count("done already") == len(first) - 1
    runs = store.load_runs(tmp_path)
    assert len(runs) == 10 and runs.run_id.is_unique
    assert len(list(runs_dir.glob("*.parquet"))) == 10
    for path in runs_dir.glob("*.parquet"):
        pq.read_table(path)


@pytest.mark.skipif(shutil.which("lt-run") is None, reason="lt-run is not installed (pip install .)")
def test_lt_run_rejects_an_unknown_robot(tmp_path):
    proc = _run(["lt-run", "robot=hexapod", f"results_dir={tmp_path}"], cwd=tmp_path)
    assert proc.returncode != 0
    assert "hexapod" in proc.stderr


def _is_ours(name: str) -> bool:
    """Whether a site-packages entry belongs to an installed lt (package, metadata, editable hook)."""
    return name == "lt" or name.startswith(("lt-", "__editable__.lt-", "__editable___lt_"))


def _view_without_lt(site: Path, view: Path) -> None:
    """``view``: links to everything in ``site`` except lt itself (and its sweeper and launcher plugins)."""
    view.mkdir()
    for entry in site.iterdir():
        if _is_ours(entry.name):
            continue
        if entry.name == "hydra_plugins" and entry.is_dir():
            plugins = view / entry.name
            plugins.mkdir()
            for plugin in entry.iterdir():
                if plugin.name not in ("lt_sweeper", "lt_launcher"):
                    (plugins / plugin.name).symlink_to(plugin)
            continue
        (view / entry.name).symlink_to(entry)


def _site_dirs() -> list[Path]:
    """This interpreter's package folders, in import order (a venv's own, then any it inherits)."""
    found = [Path(sysconfig.get_paths()[key]) for key in ("purelib", "platlib")]
    found += [Path(p) for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    unique = []
    for folder in found:
        if folder.is_dir() and folder.resolve() not in [u.resolve() for u in unique]:
            unique.append(folder)
    return unique


def _venv_over_this_environment(env_dir: Path) -> Path:
    """A fresh venv that also sees this interpreter's packages, except lt; its python.

    A ``.pth`` file names a view of this environment's site-packages, so nothing is
    downloaded, and this works from inside a venv too (``system_site_packages`` would
    expose the base interpreter's packages instead of this venv's). The view leaves out
    any lt installed here: an installed wheel would otherwise win over an editable
    install, whose finder Python consults only after the ordinary path entries.
    """
    venv.create(env_dir, with_pip=False)
    py = env_dir / "bin" / "python"
    site = _run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip()
    views = []
    for i, ours in enumerate(_site_dirs()):
        view = env_dir / f"outer_environment_{i}"
        _view_without_lt(ours, view)
        views.append(str(view))
    Path(site, "outer_environment.pth").write_text("\n".join(views) + "\n")
    return py


def _pip_into(py: Path, *args, cwd):
    proc = _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", *args], cwd=cwd)
    if proc.returncode != 0 and "no such option: --python" in proc.stderr:
        pytest.skip("this pip cannot install into another interpreter")
    return proc


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_finds_its_configs(tmp_path):
    wheels = tmp_path / "wheels"
    build = _run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(wheels), str(REPO)],
        cwd=tmp_path,
    )
    assert build.returncode == 0, build.stderr
    wheel = next(wheels.glob("lt-*.whl"))
    env_dir = tmp_path / "venv"
    py = _venv_over_this_environment(env_dir)
    install = _pip_into(py, "--force-reinstall", str(wheel), cwd=tmp_path)
    assert install.returncode == 0, install.stderr
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    script = (
        "import lt, lt.config, lt.robots, lt.store\n"
        "print(lt.__file__)\n"
        "print(lt.config.conf_dir())\n"
        "cfg = lt.config.compose(['robot=3sps_offset60', 'results_dir=out'])\n"
        "print(cfg.robot.platform_angles_deg[0], lt.robots.make('3sps').params.r_b)\n"
        "print(repr(lt.store.git_commit()), lt.store.source_hash())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = _run([str(py), "-c", script], cwd=outside, env=env)
    assert proc.returncode == 0, proc.stderr
    module_file, conf, values, provenance = proc.stdout.strip().splitlines()
    assert str(env_dir) in module_file, "the wheel's package must be the one imported"
    assert str(env_dir) in conf and Path(conf, "robot", "3sps.yaml").is_file()
    assert values.split() == ["150.0", "0.2"]
    # An installed wheel is no git checkout: its provenance is the version and a hash of
    # its sources and configs, the same as this checkout's when the files are the same.
    commit, source = provenance.split()
    assert commit == "''" and source.startswith(store.package_version() + "+")


@pytest.mark.slow
def test_editable_install_runs_every_console_script_and_reads_the_clone(tmp_path):
    if _run(["git", "rev-parse", "HEAD"], cwd=REPO).returncode != 0:
        pytest.skip("not a git checkout")
    clone = tmp_path / "clone"
    assert _run(["git", "clone", "-q", str(REPO), str(clone)], cwd=tmp_path).returncode == 0
    py = _venv_over_this_environment(tmp_path / "venv")
    install = _pip_into(py, "-e", str(clone), cwd=tmp_path)
    assert install.returncode == 0, install.stderr
    bin_dir = py.parent
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    for script in ("lt-run", "lt-report", "lt-check", "lt-optimize"):
        proc = _run([str(bin_dir / script), "--help"], cwd=tmp_path, env=env)
        assert proc.returncode == 0 and proc.stdout.strip(), f"{script}: {proc.stderr}"
    where = _run([str(py), "-c", "import lt; print(lt.__file__)"], cwd=tmp_path, env=env)
    assert where.stdout.strip() == str(clone / "lt" / "__init__.py"), where.stdout + where.stderr
    # An edit to the clone's conf/ takes effect, and the sweeper plugin is found (-m).
    task = clone / "conf" / "task" / "regulation.yaml"
    task.write_text(task.read_text().replace("omega: 0.01 ", "omega: 0.02 "))
    results = tmp_path / "results"
    proc = _run([str(bin_dir / "lt-run"), "-m", "ctrl=pid", "task.duration=0.05", f"results_dir={results}"],
                cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    row = store.load_runs(results).iloc[0]
    assert json.loads(row.config_json)["task"]["omega"] == 0.02
    head = _run(["git", "rev-parse", "HEAD"], cwd=clone).stdout.strip()
    assert row.git_commit == head + "-dirty", "the edited clone's commit, marked as modified"


@pytest.mark.parametrize("script", ["lt-run", "lt-report", "lt-check", "lt-optimize", "lt-tune"])
def test_every_console_script_starts(script):
    if shutil.which(script) is None:
        pytest.skip(f"{script} is not installed (pip install .)")
    proc = _run([script, "--help"])
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip()


@NEEDS_LT_RUN
def test_lt_run_runs_the_optimised_preset(tmp_path):
    proc = _run(["lt-run", "robot=3sps_optimized", "ctrl=ctc", "task=regulation_scaled", "task.duration=0.5",
                 f"results_dir={tmp_path}"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert store.load_runs(tmp_path).robot.tolist() == ["3sps_optimized"]
