"""When two scores tie: the resolution a ranking can honestly claim.

Two values tie when they differ by less than the larger of the sensor resolution mapped
to the pose (when the runs' config describes a sensor with a resolution) and 1 % of the
larger value. The sensor's resolution dq (m per count, the same on every actuator) maps
to the pose through the inverse actuator Jacobian at the home pose: the worst-case pose
step of one count on every actuator is |J^-1| @ (dq, ..., dq) (qdot = J xdot), taken
over the angle axes (rad) or the position axes (m).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["RELATIVE", "pose_resolution", "sensor_resolution_m", "tie_resolution", "ties"]

#: The relative part of the tie rule: 1 %.
RELATIVE = 0.01

_UNITS = {"_m": 1.0, "_mm": 1e-3, "_um": 1e-6, "_nm": 1e-9}


def sensor_resolution_m(cfg: dict) -> float | None:
    """The actuator sensor's resolution (m) from a run's resolved config, or None.

    Looks for a ``sensing`` mapping (top level or under ``sim``) that is not ideal and
    holds a key with "resolution" in its name; its unit is the key's suffix (``_m``,
    ``_mm``, ``_um``, ``_nm``; none means m).
    """
    for sensing in (cfg.get("sensing"), (cfg.get("sim") or {}).get("sensing")):
        if not isinstance(sensing, dict):
            continue
        if str(sensing.get("kind", sensing.get("mode", sensing.get("name", "")))) == "ideal":
            return None
        for key, value in sensing.items():
            if "resolution" not in key:
                continue
            try:
                v = float(value)
            except (TypeError, ValueError):
                continue
            scale = next((s for suffix, s in _UNITS.items() if key.endswith(suffix)), 1.0)
            if math.isfinite(v) and v > 0:
                return v * scale
    return None


def pose_resolution(robot, dq: float) -> tuple[float, float]:
    """(angle resolution in rad, position resolution in m; NaN without such axes) of a
    sensor resolution ``dq`` (m) on every actuator, at the robot's home pose."""
    x = np.asarray(robot.home_pose, float)
    J = np.asarray(robot.jacobian(x), float)
    step = np.abs(np.linalg.inv(J)) @ np.full(J.shape[0], dq)
    names = list(robot.pose_names)
    ang = [step[i] for i, n in enumerate(names) if n in ("omega", "phi", "psi")]
    pos = [step[i] for i, n in enumerate(names) if n in ("x", "y", "z")]
    return (max(ang) if ang else math.nan), (max(pos) if pos else math.nan)


def tie_resolution(a: float, b: float, absolute: float = 0.0) -> float:
    """The difference below which ``a`` and ``b`` tie: max(absolute, 1 % of the larger)."""
    return max(float(absolute) if math.isfinite(absolute) else 0.0, RELATIVE * max(abs(a), abs(b)))


def ties(a: float, b: float, absolute: float = 0.0) -> bool:
    """True when two finite values are equal or differ by less than ``tie_resolution``."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    return a == b or abs(a - b) < tie_resolution(a, b, absolute)
