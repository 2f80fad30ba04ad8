"""``lt-optimize``: the genetic-algorithm design stage (paper section 3.1, Fig. 3).

A thin Hydra main around ``run_optimize(cfg)``. For the robot preset named by
``optimize.robot`` it maximises the normalised workspace volume minus the weighted
distance from the desired parameters (``lt.optimize.objective``) and writes, under
``<results_dir>/optimize/<robot>/``:

``ga_history.parquet``
    One row per generation: best, mean and worst fitness, the best design's volume,
    volume ratio and distance, cumulative evaluations, elapsed seconds and the best
    parameters as columns.
``<robot>_optimized.yaml``
    The best design as a robot preset (``defaults: [<robot>, _self_]``); copied to
    ``conf/robot/`` only when ``optimize.write_preset`` is true.
``workspaces.parquet``, ``workspaces.png``
    The inside points of the conventional and the optimised workspace on the fine report
    grid (column ``design``), and Fig. 3 drawn from them.
``summary.json``, ``config.yaml``
    The headline numbers, and the resolved config that produced them.

    lt-optimize                       # the wrist, default settings
    lt-optimize optimize=6pus         # the 6-PUS
    lt-optimize optimize.seed=3 optimize.population=40
"""

from __future__ import annotations

import io
import json
import sys
import time
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from lt.config import conf_dir
from lt.io import write_bytes_atomic
from lt.optimize import (
    Objective,
    OptimizeSettings,
    evaluate_batch,
    plot_workspaces,
    preset_mapping,
    preset_yaml,
    workspace_frame,
    write_parquet_atomic,
)
from lt.optimize.ga import run_ga

__all__ = ["history_frame", "main", "run_optimize"]


def _progress_enabled(mode: str) -> bool:
    if mode == "auto":
        return sys.stdout.isatty()
    return mode == "always"


def history_frame(result, lookup, names, elitism, elapsed):
    """The per-generation table of a GA run.

    Parameters
    ----------
    result : GAResult
    lookup : callable
        Maps a design (d,) to its ``Evaluation``.
    names : sequence of str
        The design variables, in the order of the design vector.
    elitism : int
        Elites per generation (they are not re-evaluated).
    elapsed : sequence of float
        Seconds since the start at the end of each generation.
    """
    import pandas as pd

    rows = []
    for g, (pop, fit) in enumerate(zip(result.populations, result.fitness)):
        best = pop[int(np.argmax(fit))]
        ev = lookup(best)
        finite = fit[np.isfinite(fit)]
        row = {
            "generation": g,
            "best_fitness": float(fit.max()),
            "mean_fitness": float(finite.mean()) if finite.size else float("nan"),
            "worst_fitness": float(fit.min()),
            "best_volume": ev.volume,
            "best_volume_ratio": ev.volume_ratio,
            "best_distance": ev.distance,
            "evaluations": int(pop.shape[0] + g * (pop.shape[0] - elitism)),
            "elapsed_s": float(elapsed[g]),
        }
        row.update({name: float(v) for name, v in zip(names, best)})
        rows.append(row)
    return pd.DataFrame(rows)


def run_optimize(cfg: DictConfig) -> dict:
    """Run the design stage for a composed ``optimize_config`` and write its outputs.

    Returns
    -------
    dict
        The summary also written to ``summary.json``: volumes (robot unit), fitness,
        the optimised parameters, evaluations, wall time and the output paths.

    Raises
    ------
    ValueError
        For a bad ``optimize`` config, naming the key, before any evaluation.
    """
    started = time.perf_counter()
    settings = OptimizeSettings.from_config(OmegaConf.to_container(cfg.optimize, resolve=True))
    results_dir = Path(str(cfg.results_dir))
    space = settings.space
    out_dir = results_dir / "optimize" / space.preset
    show = _progress_enabled(settings.progress)

    conventional = space.build(space.preset_values())
    reference = conventional.workspace(n=settings.grid).volume
    if reference <= 0:
        raise ValueError(f"optimize.robot: preset {space.preset!r} has no workspace on a {settings.grid}-point grid")
    objective = Objective(space, settings.grid, reference, settings.penalty)

    # The fitness is deterministic, so one evaluation per distinct design suffices; the
    # cache also lets the history look up the best design's volume.
    cache: dict[bytes, object] = {}

    def fitness(X: np.ndarray) -> np.ndarray:
        todo = {x.tobytes(): x for x in X if x.tobytes() not in cache}
        if todo:
            for key, ev in zip(todo, evaluate_batch(objective, np.array(list(todo.values())), settings.n_jobs)):
                cache[key] = ev
        return np.array([cache[x.tobytes()].fitness for x in X])

    elapsed: list[float] = []

    def report(g, pop, fit):
        elapsed.append(time.perf_counter() - started)
        if show:
            # Overwrite one line on a terminal; one line per generation in a log file.
            tty = sys.stderr.isatty()
            lead = "\r" if tty else ""
            print(f"{lead}generation {g:>3}/{settings.ga.generations}  best {fit.max():+.4f}  "
                  f"mean {np.mean(fit[np.isfinite(fit)]):+.4f}  {elapsed[-1]:6.1f} s",
                  end="\n" if g == settings.ga.generations or not tty else "", file=sys.stderr, flush=True)

    # The desired design goes into the initial population: with elitism the result is
    # then never worse than it.
    result = run_ga(fitness, space.bounds, settings.ga, initial=space.desired[None], callback=report)
    history = history_frame(result, lambda x: cache[np.asarray(x).tobytes()], space.names,
                            settings.ga.elitism, elapsed)
    write_parquet_atomic(history, out_dir / "ga_history.parquet")

    # The preset carries rounded values (1e-6 m by default); everything reported from
    # here on is about that rounded design, which is what a user will build.
    best_x = space.bounds.clip(np.round(result.best_x, settings.preset_decimals))
    best = objective(best_x)
    preset = preset_mapping(space, best_x, settings.preset_decimals)
    optimized = space.build(best_x)
    ws0 = conventional.workspace(n=settings.report_grid)
    ws1 = optimized.workspace(n=settings.report_grid)
    header = (
        f"{preset['name']}: written by lt-optimize (genetic algorithm, seed {settings.ga.seed}, "
        f"population {settings.ga.population}, {settings.ga.generations} generations).\n"
        f"Workspace {ws1.volume:.6g} {ws1.volume_unit} against {ws0.volume:.6g} {ws0.volume_unit} of "
        f"{space.preset} ({settings.report_grid}-point grid, all five checks);\n"
        f"fitness {best.fitness:.6g} = volume ratio {best.volume_ratio:.6g} - distance {best.distance:.6g} "
        f"({settings.grid}-point grid)."
    )
    text = preset_yaml(preset, header)
    preset_path = out_dir / f"{space.preset}_optimized.yaml"
    write_bytes_atomic(preset_path, text.encode())
    written = [preset_path]
    if settings.write_preset:
        conf_copy = conf_dir() / "robot" / preset_path.name
        write_bytes_atomic(conf_copy, text.encode())
        written.append(conf_copy)

    frame = workspace_frame({"conventional": ws0, "optimized": ws1}, conventional.pose_names)
    write_parquet_atomic(frame, out_dir / "workspaces.parquet")
    fig = plot_workspaces(ws0, ws1, labels=conventional.workspace_labels)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    write_bytes_atomic(out_dir / "workspaces.png", buf.getvalue())
    write_bytes_atomic(out_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True).encode())

    summary = {
        "robot": space.preset,
        "kind": space.kind,
        "volume_unit": ws0.volume_unit,
        "conventional_volume": ws0.volume,
        "optimized_volume": ws1.volume,
        "volume_gain": ws1.volume / ws0.volume if ws0.volume > 0 else float("nan"),
        "report_grid": settings.report_grid,
        "ga_grid": settings.grid,
        "best_fitness": best.fitness,
        "best_volume_ratio": best.volume_ratio,
        "best_distance": best.distance,
        "conventional": dict(zip(space.names, map(float, space.preset_values()))),
        "desired": dict(zip(space.names, map(float, space.desired))),
        "optimized": dict(zip(space.names, map(float, best_x))),
        "evaluations": result.n_evaluations,
        "degenerate_designs": int(sum(ev.status != "ok" for ev in cache.values())),
        "wall_time_s": time.perf_counter() - started,
        "outputs": [str(p) for p in [out_dir / "ga_history.parquet", *written, out_dir / "workspaces.parquet",
                                     out_dir / "workspaces.png"]],
    }
    write_bytes_atomic(out_dir / "summary.json", json.dumps(summary, indent=2).encode())
    width = max(len(k) for k in summary)
    for key, value in summary.items():
        print(f"{key:<{width}}  {value}")
    return summary


@hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name="optimize_config")
def _hydra_main(cfg: DictConfig) -> None:
    run_optimize(cfg)


def main() -> None:
    """Console entry point of ``lt-optimize``."""
    _hydra_main()


if __name__ == "__main__":
    sys.exit(main())
