"""The verdict: can this robot, under this controller, do a laser tracker's job?

``run_verdict(cfg)`` is what ``lt-run experiment=tracker`` calls for each robot x
controller. It runs the closed loop on the lock task (the beam follows the SMR on the
welding arm, ``conf/task/tracker_lock.yaml``) through the ordinary experiment runner,
measures the miss at the SMR itself, at its true range, and computes lock. Then, for the
robot as the instrument and for the commercial reference, it measures the MPE
(``lt.tracker.accuracy``), calibrates the drifted welding arm and finds the detection
limits (``lt.tracker.arm_job``). One row per instrument goes to
``<results_dir>/verdict/<robot>_<ctrl>.parquet`` (the columns of the shared SCHEMAS).

``limiting_factor`` names what stops the instrument doing the job (the calibrated arm's
largest held-out error within ``calibration.arm_tolerance_mm``): ``servo`` when it holds
lock less than ``required_lock_fraction`` of the time; otherwise ``none`` when the job
is done, else ``sensing`` or ``geometry``, whichever alone gives the larger transverse
MPE at the calibration's mean range (the robot's MPE again with the geometric errors
off, and with the sensor, detector and range noise off). ``accuracy_limit`` says which
of the two it is regardless of lock, with both MPEs in ``mpe_sensing_only_um`` and
``mpe_geometry_only_um``. The commercial row's lock columns are empty: its own servo is
not modelled, it is taken to hold lock.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from lt.io import atomic_open
from lt.rotations import rotation_matrix
from lt.tracker.accuracy import measure_mpe
from lt.tracker.arm_job import calibrate_arm, detection_limits
from lt.tracker.calibration import ARM_PARAMETERS
from lt.tracker.instrument import CommercialInstrument, RobotInstrument
from lt.tracker.lock import lock_metrics
from lt.tracker.settings import DetectorSpec, DistanceMeterSpec, GeometrySpec, SensorSpec, tracker_from_config

__all__ = ["VERDICT_COLUMNS", "run_verdict", "miss_at_smr", "verdict_path", "limiting_factor"]

log = logging.getLogger("lt.tracker")

VERDICT_COLUMNS = (
    "robot", "ctrl", "instrument", "status", "lock_fraction", "lock_losses", "longest_loss_s", "time_to_lock_s",
    "miss_rms_mm", "miss_max_mm", "mpe_a_um", "mpe_b_um_per_m", "mpe_radial_a_um", "mpe_radial_b_um_per_m",
    "arm_error_before_mean_mm", "arm_error_before_max_mm", "arm_error_after_mean_mm", "arm_error_after_max_mm",
    "detection_limit_joint_deg", "detection_limit_link_mm", "limiting_factor", "lock_radius_mm", "seed",
)


def verdict_path(results_dir, robot: str, ctrl: str) -> Path:
    return Path(results_dir) / "verdict" / f"{robot}_{ctrl}.parquet"


def miss_at_smr(instrument: RobotInstrument, poses, smr) -> np.ndarray:
    """Distance (m) from the SMR to the beam ray per sample, NaN where the pose is not finite.

    poses : (n, n_dof) absolute poses; smr : (n, 3) true SMR positions, world frame, m.
    """
    poses = np.asarray(poses, dtype=float)
    out = np.full(len(poses), np.nan)
    ok = np.all(np.isfinite(poses), axis=1)
    if not ok.any():
        return out
    p = poses[ok]
    angles = p[:, 3:] if p.shape[1] == 6 else p
    b = rotation_matrix(angles) @ instrument.beam_unit
    d = smr[ok] - instrument.beam_origin(p)
    s = np.sum(d * b, -1)
    perp = np.linalg.norm(d - s[:, None] * b, axis=-1)
    out[ok] = np.where(s >= 0, perp, np.linalg.norm(d, axis=-1))
    return out


def _smr_positions(exp, t) -> np.ndarray:
    """The true SMR positions (len(t), 3) of the experiment's arm run, m."""
    from lt.tasks.arm_sim import smr_trajectory
    from lt.tasks.serial_arm import arm_from_config

    dist = exp.disturbance if exp.disturbance.kind != "none" else None
    tr = smr_trajectory(arm_from_config(exp.config.get("arm")), exp.task.duration, disturbance=dist)
    return np.stack([np.interp(t, tr.t, tr.position[:, i]) for i in range(3)], -1)


def _config_hash(config: dict) -> str:
    from lt import store

    return store.run_id({k: config.get(k) for k in ("robot", "ctrl", "task", "disturbance", "sim", "arm",
                                                     "tracker", "seed")})


def _ctrl_label(config: dict, scheme: str) -> str:
    """The controller preset's name (``ctrl=pid_tuned`` gives ``pid_tuned``), else its scheme."""
    try:
        from hydra.core.hydra_config import HydraConfig

        choice = HydraConfig.get().runtime.choices.get("ctrl")
        if choice:
            return str(choice)
    except ValueError:  # not inside a Hydra app (a config from compose)
        pass
    return str(config["ctrl"].get("name", scheme))


def _is_done(path: Path, key: str) -> bool:
    if not path.is_file():
        return False
    try:
        return set(pq.read_table(path, columns=["config_hash"]).column(0).to_pylist()) == {key}
    except (OSError, KeyError, pa.ArrowException):  # unreadable (truncated) or older: not done
        return False


def limiting_factor(lock_fraction: float, required_lock_fraction: float, after_max_mm: float,
                    tolerance_mm: float, sensing_m: float, geometry_m: float) -> str:
    """What limits an instrument most: ``servo``, ``none``, ``geometry`` or ``sensing``.

    ``servo`` when lock is held less than required (NaN counts as not held); else
    ``none`` when the calibrated arm's largest held-out error is within the tolerance;
    else whichever of sensing alone and geometry alone gives the larger MPE (m).
    """
    if not (lock_fraction >= required_lock_fraction):
        return "servo"
    if after_max_mm <= tolerance_mm:
        return "none"
    return "geometry" if geometry_m > sensing_m else "sensing"


def _instrument_row(inst, robot_inst, arm_cfg, settings, seed, offsets, lock_fraction) -> dict:
    rng_mpe, rng_cal, rng_det, rng_parts = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4))
    mpe = measure_mpe(inst, robot_inst, settings.accuracy, rng_mpe, offsets)
    check = calibrate_arm(inst, robot_inst, arm_cfg, settings.calibration, rng_cal, mpe, offsets)
    limits = detection_limits(inst, robot_inst, arm_cfg, settings.calibration, rng_det, mpe, offsets)
    joints = [v for k, v in limits.items() if k.startswith("joint_offset")]
    links = [v for k, v in limits.items() if k.startswith("link_length")]
    after_max_mm = float(check.error_after_m.max() * 1e3)
    c = settings.calibration
    box_centre = np.array([np.mean(c.reach_m), 0.0, arm_cfg.shoulder_height + np.mean(c.height_m)])
    mean_range = float(np.linalg.norm(box_centre - np.asarray(robot_inst.tracker_base)))
    tol = settings.calibration.arm_tolerance_mm
    if isinstance(inst, RobotInstrument):
        sens = replace(inst, geometry=GeometrySpec(0.0, 0.0, 0.0))
        geo = replace(inst, sensors=SensorSpec(0.0, 0.0), detector=DetectorSpec(0.0), adm=DistanceMeterSpec(0.0, 0.0))
        s_m = measure_mpe(sens, robot_inst, settings.accuracy, rng_parts, offsets).at(mean_range)[0]
        g_m = measure_mpe(geo, robot_inst, settings.accuracy, rng_parts, offsets).at(mean_range)[0]
        factor = limiting_factor(lock_fraction, settings.required_lock_fraction, after_max_mm, tol, s_m, g_m)
        accuracy_limit = "geometry" if g_m > s_m else "sensing"
    else:
        # The commercial budget is all "sensing": its geometry is inside its specification.
        s_m, g_m = mpe.at(mean_range)[0], float("nan")
        factor = limiting_factor(lock_fraction, settings.required_lock_fraction, after_max_mm, tol, s_m, 0.0)
        accuracy_limit = "sensing"
    return {
        "mpe_a_um": mpe.a_m * 1e6, "mpe_b_um_per_m": mpe.b * 1e6,
        "mpe_radial_a_um": mpe.radial_a_m * 1e6, "mpe_radial_b_um_per_m": mpe.radial_b * 1e6,
        "arm_error_before_mean_mm": float(check.error_before_m.mean() * 1e3),
        "arm_error_before_max_mm": float(check.error_before_m.max() * 1e3),
        "arm_error_after_mean_mm": float(check.error_after_m.mean() * 1e3),
        "arm_error_after_max_mm": after_max_mm,
        # The largest over the joints (links): a drift this size on any of them is detected.
        "detection_limit_joint_deg": math.degrees(float(np.max(joints))) if joints else float("nan"),
        "detection_limit_link_mm": float(np.max(links)) * 1e3 if links else float("nan"),
        **{f"detection_limit_{n}_{'rad' if n.startswith('joint') else 'm'}": float(v) for n, v in limits.items()},
        "limiting_factor": factor,
        "accuracy_limit": accuracy_limit,
        "calibration_range_m": mean_range,
        "mpe_at_calibration_range_um": mpe.at(mean_range)[0] * 1e6,
        "mpe_sensing_only_um": s_m * 1e6,
        "mpe_geometry_only_um": g_m * 1e6,
        "calibration_rank": check.result.identifiability.rank,
        "calibration_condition": check.result.identifiability.condition,
        "calibration_o1": check.result.identifiability.o1,
        **{f"drift_{n}": float(v) for n, v in zip(ARM_PARAMETERS, check.truth)},
        **{f"estimate_{n}": float(v) for n, v in zip(check.result.names, check.result.estimate)},
        **{f"stderr_{n}": float(v) for n, v in zip(check.result.names, check.result.standard_errors)},
    }


def run_verdict(cfg) -> list[dict]:
    """Run the verdict for one robot x controller and write its table; returns the rows."""
    from omegaconf import DictConfig, OmegaConf

    from lt.sim.experiment import build, run_built
    from lt.tasks.serial_arm import arm_from_config

    config = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    settings = tracker_from_config(config.get("tracker"))
    # The file and its key come from the config alone, so a finished job is skipped
    # before anything is built.
    robot_name = str(config["robot"].get("name", config["robot"].get("kind")))
    ctrl = _ctrl_label(config, str(config["ctrl"].get("scheme")))
    path = verdict_path(config["results_dir"], robot_name, ctrl)
    key = _config_hash(config)
    if _is_done(path, key) and not (config.get("store") or {}).get("overwrite", False):
        log.info("verdict done already: %s", path)
        return pd.read_parquet(path).to_dict("records")
    exp = build(config)
    started = time.perf_counter()
    task = exp.task
    if not hasattr(task, "tracker_origin"):
        raise ValueError(f"the verdict needs a tracking task with task.tracker_origin, got task {task.name!r}")
    robot_inst = RobotInstrument(exp.robot, tuple(task.tracker_origin), settings.sensors, settings.geometry,
                                 settings.detector, settings.adm, tuple(exp.beam_axis), float(task.omega),
                                 tuple(task.branch_hint))
    outcome = run_built(exp)
    result = outcome.result
    miss = miss_at_smr(robot_inst, result.x, _smr_positions(exp, result.t))
    radius_m = settings.lock_radius_mm * 1e-3
    lock = lock_metrics(result.t, miss, radius_m, t_from=exp.transient, hold_s=settings.lock_hold_s)
    after = (result.t >= exp.transient) & np.isfinite(miss)
    locked = miss[after & (miss <= radius_m)]
    seed = int(config.get("seed", 0))
    arm_cfg = arm_from_config(config.get("arm"))
    common = {
        "robot": exp.robot_name, "ctrl": ctrl, "scheme": exp.controller.scheme, "status": result.status,
        "miss_rms_mm": float(np.sqrt(np.mean(miss[after] ** 2)) * 1e3) if after.any() else float("nan"),
        "miss_max_mm": float(np.max(miss[after]) * 1e3) if after.any() else float("nan"),
        "lock_radius_mm": settings.lock_radius_mm, "seed": seed, "config_hash": key,
        "task": task.name, "disturbance": config["disturbance"].get("name", exp.disturbance.kind),
        "adm_source": settings.adm.source,
        "feasible": outcome.row.get("feasible"), "infeasible_check": outcome.row.get("infeasible_check", ""),
    }
    rows = []
    for name in settings.instruments:
        if name == "robot":
            inst, lk = robot_inst, lock
        else:
            inst, lk = CommercialInstrument(robot_inst, settings.commercial_noise), None
        row = {**common, "instrument": name}
        row.update({
            "lock_fraction": lk.lock_fraction if lk else float("nan"),
            "lock_losses": lk.lock_losses if lk else None,
            "longest_loss_s": lk.longest_loss_s if lk else float("nan"),
            "time_to_lock_s": lk.time_to_lock_s if lk else float("nan"),
        })
        lock_fraction = lk.lock_fraction if lk else 1.0
        row.update(_instrument_row(inst, robot_inst, arm_cfg, settings, seed, locked, lock_fraction))
        rows.append(row)
    frame = pd.DataFrame(rows)
    frame["lock_losses"] = frame["lock_losses"].astype("Int64")
    frame["wall_time_s"] = time.perf_counter() - started
    frame["config_json"] = json.dumps(config, sort_keys=True, default=str)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as fh:
        frame.to_parquet(fh, index=False)
    log.info("verdict %s %s: lock %.3f, %s", exp.robot_name, ctrl, lock.lock_fraction,
             ", ".join(f"{r['instrument']} MPE {r['mpe_a_um']:.1f} um + {r['mpe_b_um_per_m']:.1f} um/m" for r in rows))
    return rows
