"""Batches of uncertain-world runs inside one job, one Parquet file per batch.

A robustness job takes one robot x controller (the composed config, as for any
``lt-run`` job) and one batch index k, or every batch of that cell when
``robustness.batch`` is null. It builds the nominal experiment once
(``lt.sim.experiment.build``), then simulates the batch's draws in this process, one
after another, and writes

    ``<results_dir>/robustness/<robot>_<ctrl>/batch_<k>.parquet``

atomically (``lt.io``): one row per draw (the columns below); the file's metadata holds
the resolved config, the git commit and the package versions. A batch counts as done when its file reads, was
written by the same study (a hash of the config in the file's metadata) and holds
exactly the batch's draws; anything else (missing, truncated, another study's) is
redone, so a killed or cancelled job costs only its own batch. A job also removes the
cell's batch files past the study's last batch (left by a study with more batches), so
a cell's folder holds no draws of another study once its batches have run.

Draw i's numbers depend only on (seed, i) (``lt.robust.draws``), and the controller is
reset before every run, so a row does not depend on the batch size or on the worker.

A row's columns:

================================  ===============================================================
``robot``, ``ctrl``, ``task``     the cell (``ctrl``: the preset's name)
``draw``, ``seed``                the draw's index (not its batch's) and the study's seed
``study``                         the study's hash (``study_hash``), added by ``run_batch``
``study_draws``                   the draws the study has per robot x controller (``robustness.draws``)
``status``                        ``ok``, ``diverged``, ``fk_failed``, ``singular``, ``limit``
``success``                       ``ok`` and ``lock_fraction >= lock_fraction_required``
``lock_fraction``                 the share of samples after the transient in lock
``lock_radius_mm``                the criterion (``robustness.success``)
``lock_fraction_required``        the criterion (``robustness.success``)
``rmse_after_angles_mrad``        RMS of the angle errors after the transient
``max_error_after_angles_mrad``   the largest angle error after the transient
``rmse_after_positions_mm``       the same for positions (NaN for the wrist)
``miss_rms_mm``, ``miss_max_mm``  the beam miss after the transient, at ``metrics.beam_range_m``
``level``, ``p_<parameter>``      the uncertainty level and the drawn parameters (``PARAMETERS``), NaN
                                  for one that changes nothing in the experiment's worlds
``stop_time_s``, ``wall_time_s``  where the run stopped (s) and the loop's wall time
================================  ===============================================================

``LT_ROBUST_KILL_AFTER_DRAWS=k`` makes the process SIGKILL itself after simulating k
draws, before it writes the batch it is in (with ``LT_ROBUST_KILL_BATCH=b``, only while
it simulates batch b): the deterministic fault that the resume tests use.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import signal
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import DictConfig, OmegaConf

from lt import store
from lt.config import reject_unknown
from lt.io import atomic_open
from lt.metrics import after_transient
from lt.robust.draws import UncertaintySpec, draw
from lt.robust.world import (ignored_parameters, initial_pose, perturbed_disturbance, perturbed_plant,
                             perturbed_sensor)
from lt.sim.simulate import simulate
from lt.tracker.lock import lock_metrics

__all__ = ["RobustnessSettings", "batch_path", "cell_name", "study_hash", "read_batch", "check_study", "build_cell",
           "simulate_draw", "run_batch", "run_job", "load_rows", "check_rows", "remove_stale_batches", "KILL_AFTER_ENV",
           "KILL_BATCH_ENV", "STATUSES"]

log = logging.getLogger("lt.robust")

KILL_AFTER_ENV = "LT_ROBUST_KILL_AFTER_DRAWS"
KILL_BATCH_ENV = "LT_ROBUST_KILL_BATCH"
HASH_KEY = b"lt_robustness_study"
STATUSES = ("ok", "diverged", "fk_failed", "singular", "limit")
_SECTION_KEYS = {"draws", "batch_size", "batch", "success", "parameters", "level"}
_SUCCESS_KEYS = ("lock_radius_mm", "lock_fraction")
_draws_simulated = 0
#: Nominal experiments built by this process, by config without ``robustness.batch`` (``build_cell``).
_CELLS: dict[str, object] = {}
_CELLS_KEPT = 2


@dataclass(frozen=True)
class RobustnessSettings:
    """``robustness`` config section: how many draws, how they are batched, what counts as success.

    Parameters
    ----------
    draws : int
        Draws per robot x controller.
    batch_size : int
        Draws per batch (one Parquet file, one job).
    batch : int or None
        The batch this job runs; None: every batch of the cell, in this process.
    seed : int
        The study's seed (the config's top-level ``seed``).
    lock_radius_mm : float
        The tracker's lock radius: a sample is in lock while the beam misses the target
        (at ``metrics.beam_range_m`` along the reference beam) by at most this, mm.
    lock_fraction : float
        A run succeeds when it ends ``ok`` and holds lock for at least this fraction of
        its samples after the transient: the tracker's ``required_lock_fraction`` by
        default, so success means a tracker that keeps measuring.
    uncertainty : UncertaintySpec
    """

    draws: int
    batch_size: int
    batch: int | None
    seed: int
    lock_radius_mm: float
    lock_fraction: float
    uncertainty: UncertaintySpec

    def __post_init__(self):
        for key in ("draws", "batch_size"):
            value = getattr(self, key)
            if int(value) != value or value < 1:
                raise ValueError(f"robustness.{key} must be an integer >= 1, got {value}")
        if self.batch is not None and not (int(self.batch) == self.batch and 0 <= self.batch < self.n_batches):
            raise ValueError(f"robustness.batch must be in 0..{self.n_batches - 1} "
                             f"({self.draws} draws in batches of {self.batch_size}), got {self.batch}")
        if not (np.isfinite(self.lock_radius_mm) and self.lock_radius_mm > 0):
            raise ValueError(f"robustness.success.lock_radius_mm must be > 0, got {self.lock_radius_mm}")
        if not 0.0 < self.lock_fraction <= 1.0:
            raise ValueError(f"robustness.success.lock_fraction must be in (0, 1], got {self.lock_fraction}")

    @classmethod
    def from_config(cls, section, seed: int) -> "RobustnessSettings":
        section = dict(section)
        reject_unknown(section, _SECTION_KEYS, "robustness")
        success = dict(section.get("success") or {})
        if set(success) != set(_SUCCESS_KEYS):
            raise ValueError(f"robustness.success needs exactly {', '.join(_SUCCESS_KEYS)}, got {sorted(success)}")
        batch = section.get("batch")
        for key in ("draws", "batch_size", "batch"):
            value = section.get(key, 0)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                      or int(value) != value):
                raise ValueError(f"robustness.{key} must be an integer, got {value!r}")
        return cls(draws=int(section.get("draws", 0)), batch_size=int(section.get("batch_size", 0)),
                   batch=None if batch is None else int(batch), seed=int(seed),
                   lock_radius_mm=float(success["lock_radius_mm"]), lock_fraction=float(success["lock_fraction"]),
                   uncertainty=UncertaintySpec.from_config(section.get("parameters"), section.get("level")))

    @property
    def n_batches(self) -> int:
        return -(-int(self.draws) // int(self.batch_size))

    def batch_draws(self, k: int) -> range:
        return range(k * self.batch_size, min((k + 1) * self.batch_size, self.draws))


def cell_name(exp) -> str:
    """``<robot>_<ctrl>``: the folder of a robot x controller's batches."""
    return f"{exp.robot_name}_{_ctrl_name(exp)}"


def _ctrl_name(exp) -> str:
    return str(exp.config["ctrl"].get("name", exp.controller.scheme))


def batch_path(results_dir, cell: str, k: int) -> Path:
    return Path(results_dir) / "robustness" / cell / f"batch_{int(k)}.parquet"


def study_hash(exp, settings: RobustnessSettings) -> str:
    """Hash of everything that shapes a draw's row: the sections of a run's identity
    (``lt.sim.experiment.IDENTITY_KEYS``: also the sensing, the controller's model
    mismatch and the gravity treatment) and the robustness section, with the package
    version (``lt.store.run_id``). Not the number of draws nor how they are batched,
    which change no draw's row: a study given more draws keeps the batches it finished."""
    from lt.sim.experiment import IDENTITY_KEYS

    section = {k: v for k, v in exp.config["robustness"].items() if k not in ("batch", "batch_size", "draws")}
    identity = {k: exp.config.get(k) for k in IDENTITY_KEYS}
    return store.run_id({**identity, "robustness": section})


def read_batch(path: Path, draws: range, study: str) -> pd.DataFrame | None:
    """The batch's rows if the file is complete and from this study, else None."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException):
        return None
    meta = table.schema.metadata or {}
    if meta.get(HASH_KEY, b"").decode() != study:
        return None
    frame = table.to_pandas()
    if list(frame["draw"]) != list(draws) or "study_draws" not in frame.columns:
        return None
    return frame


def check_study(exp) -> None:
    """Raise ValueError when a draw's success could not be judged: lock is counted after
    the transient, so the transient must end before the task does."""
    end = float(exp.reference.t[-1])
    if not exp.transient < end:
        raise ValueError(f"robustness: the transient ({exp.transient:g} s, task.transient or metrics.transient_s) "
                         f"must end before the task ({end:g} s, task.duration): lock is counted after it")


def build_cell(config: dict):
    """The nominal experiment of a robustness job's (resolved) config.

    The jobs of one robot x controller differ only in ``robustness.batch``, and a worker
    runs them one after another, so the experiment is built once per cell and process
    (the lock task's reference alone takes about 0.25 s) and handed out with the job's
    own config. The last ``_CELLS_KEPT`` cells are kept. A draw changes nothing in the
    experiment: the plant, sensor and disturbance are copies, and the controller is
    reset before every run.
    """
    from lt.sim.experiment import build

    section = dict(config["robustness"])
    key = json.dumps({**config, "robustness": {**section, "batch": None}}, sort_keys=True, default=str)
    exp = _CELLS.pop(key, None)
    if exp is None:
        exp = build(json.loads(key))
    _CELLS[key] = exp
    while len(_CELLS) > _CELLS_KEPT:
        _CELLS.pop(next(iter(_CELLS)))
    return dataclasses.replace(exp, config={**exp.config, "robustness": section})


def simulate_draw(exp, settings: RobustnessSettings, index: int) -> dict:
    """Simulate draw ``index`` of the nominal experiment ``exp``; its row (the module docstring's columns)."""
    from lt.sim.experiment import miss_distance

    d = draw(settings.uncertainty, settings.seed, index)
    plant = perturbed_plant(exp.robot, d)
    sensor, rng = perturbed_sensor(exp.sensor, d)
    result = simulate(plant, exp.controller, exp.reference, perturbed_disturbance(exp.disturbance, d),
                      exp.settings, x0=initial_pose(plant, d), sensor=sensor, rng=rng, gravity=exp.gravity)
    miss = miss_distance(exp, result)
    metrics = after_transient(result, exp.transient, miss)
    locked = lock_metrics(result.t, miss, 1e-3 * settings.lock_radius_mm, t_from=exp.transient).lock_fraction
    names = result.pose_names
    angle_errors = [metrics[f"max_error_after_{n}"] for n in ("omega", "phi", "psi")]
    rmse_angles = 1e3 * metrics["rmse_angles_after"]
    positions = "x" in names
    status = result.status
    return {
        "robot": exp.robot_name,
        "ctrl": _ctrl_name(exp),
        "task": exp.task.name,
        "draw": int(index),
        "seed": int(settings.seed),
        "study_draws": int(settings.draws),
        "status": status,
        "success": bool(status == "ok" and locked >= settings.lock_fraction),
        "lock_fraction": locked,
        "lock_radius_mm": float(settings.lock_radius_mm),
        "lock_fraction_required": float(settings.lock_fraction),
        "rmse_after_angles_mrad": rmse_angles,
        "max_error_after_angles_mrad": 1e3 * float(np.max(angle_errors)),
        "rmse_after_positions_mm": 1e3 * metrics["rmse_positions_after"] if positions else float("nan"),
        "miss_rms_mm": metrics["miss_rms_mm"],
        "miss_max_mm": metrics["miss_max_mm"],
        **d.columns(ignored_parameters(exp.robot, exp.disturbance, exp.sensor)),
        "stop_time_s": float(result.stop_time),
        "wall_time_s": float(result.wall_time_s),
    }


def _count_draw(batch: int) -> None:
    global _draws_simulated
    only = os.environ.get(KILL_BATCH_ENV)
    if only is not None and int(only) != batch:
        return
    _draws_simulated += 1
    limit = os.environ.get(KILL_AFTER_ENV)
    if limit is not None and _draws_simulated >= int(limit):
        os.kill(os.getpid(), signal.SIGKILL)


def run_batch(exp, settings: RobustnessSettings, k: int, results_dir, *, overwrite: bool = False) -> pd.DataFrame:
    """Simulate batch k of the cell (unless it is done) and write its file; its rows.

    A batch done by this study with another number of draws (``study_draws``) is not
    simulated again: its rows get this study's number, and the file is written again.
    """
    path = batch_path(results_dir, cell_name(exp), k)
    draws = settings.batch_draws(k)
    study = study_hash(exp, settings)
    if not overwrite:
        done = read_batch(path, draws, study)
        if done is not None and (done["study_draws"] == settings.draws).all():
            log.info("done already: %s", path)
            return done
        if done is not None:
            done = done.assign(study_draws=int(settings.draws))
            _write_batch(path, done, exp, study)
            log.info("done already: %s (its study now has %d draws)", path, settings.draws)
            return done
    rows = []
    for i in draws:
        rows.append(simulate_draw(exp, settings, i))
        _count_draw(k)
    frame = pd.DataFrame(rows)
    frame.insert(int(frame.columns.get_loc("seed")) + 1, "study", study)
    _write_batch(path, frame, exp, study)
    ok = frame["success"].mean()
    log.info("%s: draws %d-%d, success %.0f %%", path, draws.start, draws.stop - 1, 100 * ok)
    return frame


def _write_batch(path: Path, frame: pd.DataFrame, exp, study: str) -> None:
    """Write a batch's rows atomically, with the study's hash, config and provenance."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    table = table.replace_schema_metadata({
        **(table.schema.metadata or {}), HASH_KEY: study.encode(),
        b"lt_robustness_config": json.dumps(exp.config, sort_keys=True, default=str).encode(),
        b"lt_git_commit": store.git_commit().encode(), b"lt_package_versions": store.package_versions().encode()})
    with atomic_open(path) as fh:
        pq.write_table(table, fh)


def remove_stale_batches(results_dir, cell: str, n_batches: int) -> list[Path]:
    """Delete the cell's ``batch_<k>.parquet`` with k >= n_batches: a study with more
    batches left them, and no job of this study writes them. The removed paths."""
    removed = []
    for path in sorted((Path(results_dir) / "robustness" / cell).glob("batch_*.parquet")):
        index = path.stem.removeprefix("batch_")
        if index.isdigit() and int(index) >= n_batches:
            path.unlink(missing_ok=True)
            removed.append(path)
            log.info("removed %s: past this study's %d batches", path, n_batches)
    return removed


def run_job(cfg) -> dict:
    """One ``lt-run`` robustness job: a batch (or all batches) of one robot x controller."""
    config = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    settings = RobustnessSettings.from_config(config["robustness"], int(config.get("seed", 0)))
    exp = build_cell(config)
    check_study(exp)
    remove_stale_batches(config["results_dir"], cell_name(exp), settings.n_batches)
    batches = range(settings.n_batches) if settings.batch is None else [settings.batch]
    overwrite = bool((config.get("store") or {}).get("overwrite", False))
    frames = [run_batch(exp, settings, k, config["results_dir"], overwrite=overwrite) for k in batches]
    rows = pd.concat(frames, ignore_index=True)
    return {"robot": exp.robot_name, "ctrl": _ctrl_name(exp), "batches": list(batches), "draws": len(rows),
            "successes": int(rows["success"].sum())}


def load_rows(results_dir) -> pd.DataFrame:
    """Every robustness row under ``results_dir``, sorted by robot, ctrl and draw.

    Raises ValueError if a cell holds a draw twice (files of two studies in one folder).
    """
    folder = Path(results_dir) / "robustness"
    files = sorted(folder.glob("*/batch_*.parquet"))
    if not files:
        return pd.DataFrame()
    frames = []
    for path in files:
        try:
            frames.append(pq.read_table(path).to_pandas())
        except (OSError, pa.ArrowException) as exc:
            raise ValueError(f"unreadable robustness batch {path}: {exc}") from exc
    rows = check_rows(pd.concat(frames, ignore_index=True), folder)
    return rows.sort_values(["robot", "ctrl", "draw"], ignore_index=True)


def check_rows(rows: pd.DataFrame, folder) -> pd.DataFrame:
    """``rows`` if each robot x controller holds one study's draws, each once; else
    ValueError naming the cell and what to do. Rows without a ``study`` column (written
    before it existed) are checked for repeated draws only."""
    for (robot, ctrl), cell in rows.groupby(["robot", "ctrl"], sort=True):
        studies = cell["study"].dropna().unique() if "study" in cell.columns else ()
        if len(studies) > 1:
            raise ValueError(f"{folder}: {robot}_{ctrl} holds the draws of {len(studies)} different studies "
                             "(another configuration's batches in the same results_dir); run the study again "
                             "to redo them, or give it a results_dir of its own")
        dup = cell["draw"].duplicated()
        if dup.any():
            raise ValueError(f"{folder}: draw {cell.loc[dup, 'draw'].iloc[0]} of {robot}_{ctrl} appears twice "
                             "(batches of two studies in one results_dir); run the study again or remove the folder")
    return rows
