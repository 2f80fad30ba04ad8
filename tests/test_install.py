"""The project as a user gets it: the console scripts, and the configs found from a
wheel installed into a fresh virtual environment, used outside the repository."""

import os
import shutil
import subprocess
import sys
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def _run(cmd, **kwargs):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kwargs)


@pytest.mark.skipif(shutil.which("lt-run") is None, reason="lt-run is not installed (pip install .)")
def test_lt_run_console_script(tmp_path):
    proc = _run(
        ["lt-run", f"results_dir={tmp_path}", "demo.workspace_grid=11", "demo.fk_poses=20", "demo.free_motion_s=0.1"],
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert "fk_success_rate" in proc.stdout
    assert (tmp_path / "demo_3sps.json").stat().st_size > 0


@pytest.mark.skipif(shutil.which("lt-run") is None, reason="lt-run is not installed (pip install .)")
def test_lt_run_rejects_an_unknown_robot(tmp_path):
    proc = _run(["lt-run", "robot=hexapod", f"results_dir={tmp_path}"], cwd=tmp_path)
    assert proc.returncode != 0
    assert "hexapod" in proc.stderr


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
    venv.create(env_dir, system_site_packages=True, with_pip=False)
    py = env_dir / "bin" / "python"
    install = _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--force-reinstall",
                    str(wheel)], cwd=tmp_path)
    if install.returncode != 0 and "no such option: --python" in install.stderr:
        pytest.skip("this pip cannot install into another interpreter")
    assert install.returncode == 0, install.stderr
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    script = (
        "import lt, lt.config, lt.robots\n"
        "from hydra import compose, initialize_config_dir\n"
        "print(lt.__file__)\n"
        "print(lt.config.conf_dir())\n"
        "with initialize_config_dir(config_dir=str(lt.config.conf_dir()), version_base='1.3'):\n"
        "    cfg = compose('config', overrides=['robot=3sps_offset60'])\n"
        "print(cfg.robot.platform_angles_deg[0], lt.robots.make('3sps').params.r_b)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = _run([str(py), "-c", script], cwd=outside, env=env)
    assert proc.returncode == 0, proc.stderr
    module_file, conf, values = proc.stdout.strip().splitlines()
    assert str(env_dir) in module_file, "the wheel's package must be the one imported"
    assert str(env_dir) in conf and Path(conf, "robot", "3sps.yaml").is_file()
    assert values.split() == ["150.0", "0.2"]
