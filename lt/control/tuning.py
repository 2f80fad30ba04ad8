"""The documented, reproducible choice of the gains the paper does not give.

Every scheme is tuned to the same closed-loop bandwidth w = 2 pi f (``conf/tuning.yaml``)
on the decoupled small-signal model m_i e'' = u_i, where m_i is the i-th diagonal entry
of the mass matrix at a representative pose:

* PID: a triple pole at -w, (s + w)^3: kp = 3 w^2 m, ki = w^3 m, kd = 3 w m; the
  derivative filter sits a decade above, 1 / (10 w).
* Computed torque: a double pole at -w on the linearised error: kp = w^2, kd = 2 w.
* F-PD: the input gain ke = 1 / error_range, so an error of error_range saturates the
  universe; then ku and kde make the rule surface's slopes at the origin (measured by
  central differences on the compiled rule base) equal a critically damped PD with a
  double pole at -w: ku s_e ke = w^2 m, ku s_de kde = 2 w m. A fuzzy PD has no integral
  and no model, so its largest output ku f_max must also hold the static load at the
  tuning pose (gravity, h(x, 0)) with ``static_margin``: where that needs a larger ku,
  ke shrinks to keep the same small-signal slope.
* F-SMC: ks = 1 / (lambda error_range), the sliding variable of a full-range error;
  kw = k, so the fuzzy term may add as much as the switching term.

The SMC keeps the paper's lambda and k.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from lt.config import conf_dir, load_group_yaml
from lt.control.fuzzy import evaluate

__all__ = ["tune", "surface_slopes", "load_tuning"]


def load_tuning() -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(conf_dir() / "tuning.yaml"), resolve=True)


def surface_slopes(rule_base, step: float = 0.1) -> np.ndarray:
    """d f / d input_j at the origin of a rule base, by central differences, (n_inputs,)."""
    n = len(rule_base.inputs)
    slopes = np.empty(n)
    for j in range(n):
        probe = np.zeros((2, n))
        probe[0, j], probe[1, j] = step, -step
        f = evaluate(rule_base.compiled, probe)
        slopes[j] = (f[0] - f[1]) / (2 * step)
    return slopes


def _round(values) -> list[float]:
    return [float(f"{v:.6g}") for v in np.atleast_1d(values)]


def tune(robot, settings: Mapping, bandwidth_hz: float) -> dict[str, dict]:
    """Gains for pid, ctc, fpd and fsmc for one robot; see the module docstring.

    Returns a mapping scheme -> gains, each gain a per-axis list.
    """
    from lt.control.registry import load_rules

    if not bandwidth_hz > 0:
        raise ValueError(f"tuning.bandwidth_hz must be > 0, got {bandwidth_hz}")
    pose = robot.home_pose if settings["pose"] == "home" else np.asarray(settings["pose"], float)
    rng = np.broadcast_to(np.asarray(settings["error_range"], float), (robot.n_dof,))
    if np.any(rng <= 0):
        raise ValueError(f"tuning.robots.{robot.kind}.error_range must be > 0, got {rng}")
    m = np.diag(robot.mass_matrix(pose))
    w = 2 * np.pi * bandwidth_hz
    out = {
        "pid": {"kp": _round(3 * w**2 * m), "ki": _round(w**3 * m), "kd": _round(3 * w * m),
                "derivative_filter_s": float(f"{1 / (10 * w):.6g}")},
        "ctc": {"kp": _round(np.full(robot.n_dof, w**2)), "kd": _round(np.full(robot.n_dof, 2 * w))},
    }
    fpd_cfg, smc_cfg = load_group_yaml("ctrl", "fpd"), load_group_yaml("ctrl", "smc")
    rules = load_rules(fpd_cfg["rules"][robot.kind])
    s_e, s_de = surface_slopes(rules)
    f_max = float(np.max(np.abs(evaluate(rules.compiled, np.array([[1.0, 1.0], [-1.0, -1.0]])))))
    static = np.abs(robot.bias_force(pose, np.zeros(robot.n_dof)))
    margin = float(settings.get("static_margin", 1.5))
    ku = np.maximum(w**2 * m / (s_e / rng), margin * static / f_max)
    ke = w**2 * m / (s_e * ku)
    kde = 2 * w * m / (ku * s_de)
    out["fpd"] = {"ke": _round(ke), "kde": _round(kde), "ku": _round(ku)}
    smc = {**smc_cfg["gains"].get("default", {}), **smc_cfg["gains"][robot.kind]}
    lam = np.broadcast_to(np.asarray(smc["lam"], float), (robot.n_dof,))
    k = np.broadcast_to(np.asarray(smc["k"], float), (robot.n_dof,))
    out["fsmc"] = {"ks": _round(1 / (lam * rng)), "kw": _round(k)}
    return out
