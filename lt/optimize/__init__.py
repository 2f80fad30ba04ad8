"""Design optimisation (paper section 3.1): a real-coded genetic algorithm and the
robot-design objective it maximises.

>>> from lt.optimize import Bounds, GAConfig, run_ga
>>> result = run_ga(lambda X: -(X**2).sum(axis=1), Bounds(("a",), (-1.0,), (1.0,)),
...                 GAConfig(population=8, generations=5))

The ``lt-optimize`` stage (``lt.stages.optimize``) runs it on a robot preset.
"""

from lt.optimize.ga import Bounds, GAConfig, GAResult, run_ga
from lt.optimize.objective import Evaluation, Objective, OptimizeSettings, evaluate_batch
from lt.optimize.outputs import plot_workspaces, preset_mapping, preset_yaml, workspace_frame, write_parquet_atomic
from lt.optimize.space import DERIVED, DesignSpace, ParameterSpec

__all__ = [
    "DERIVED",
    "Bounds",
    "DesignSpace",
    "Evaluation",
    "GAConfig",
    "GAResult",
    "Objective",
    "OptimizeSettings",
    "ParameterSpec",
    "evaluate_batch",
    "plot_workspaces",
    "preset_mapping",
    "preset_yaml",
    "run_ga",
    "workspace_frame",
    "write_parquet_atomic",
]
