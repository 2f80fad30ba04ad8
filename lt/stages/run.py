"""``lt-run``: the project's main job, a thin Hydra main around ``run(cfg)``."""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

import lt.robots
from lt.config import conf_dir
from lt.integrate import simulate_free

__all__ = ["run", "main"]


def demo_summary(cfg: DictConfig) -> dict:
    """Exercise one robot model and return the figures a reader would check first."""
    robot_cfg = OmegaConf.to_container(cfg.robot, resolve=True)
    robot = lt.robots.from_config(robot_cfg)
    demo = cfg.demo
    started = time.perf_counter()
    ws = robot.workspace(n=int(demo.workspace_grid))
    sing = robot.singularities(n=int(demo.workspace_grid) | 1)
    x = robot.sample_workspace(int(demo.fk_poses), seed=int(demo.seed))
    q = robot.inverse_kinematics(x)
    fk = robot.solve_forward_kinematics(q, branch=robot.branch_of(x))
    free = robot.replace(gravity=(0.0, 0.0, 0.0))
    xd0 = np.full(robot.n_dof, 0.5)
    xs, xds = simulate_free(free, x[0], xd0, float(demo.free_motion_s))
    energy = free.kinetic_energy(xs, xds)
    return {
        "robot": robot_cfg.get("name", robot.kind),
        "dynamics": robot.params.dynamics,
        "workspace_volume": ws.volume,
        "workspace_unit": ws.volume_unit,
        "workspace_fraction": float(ws.inside.mean()),
        "rejections": ws.rejection_counts(),
        "singular_fraction": float(sing.singular.mean()),
        "fk_success_rate": float(np.mean(fk.converged & (np.abs(fk.x - x).max(-1) < 1e-8))),
        "fk_median_iterations": float(np.median(fk.iterations)),
        "fk_max_residual_m": float(fk.residual.max()),
        "energy_drift_relative": float(np.max(np.abs(energy - energy[0])) / energy[0]),
        "wall_time_s": time.perf_counter() - started,
    }


def _write_json_atomic(path: Path, payload: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(payload, fh, indent=2)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run(cfg: DictConfig) -> dict:
    """Run the main job for a composed config and write its summary under results_dir."""
    summary = demo_summary(cfg)
    out = Path(cfg.results_dir) / f"demo_{summary['robot']}.json"
    _write_json_atomic(out, summary)
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        print(f"{key:<{width}}  {value}")
    print(f"written: {out}")
    return summary


@hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="config")
def _hydra_main(cfg: DictConfig) -> None:
    run(cfg)


def main() -> None:
    """Console entry point of ``lt-run``."""
    _hydra_main()
