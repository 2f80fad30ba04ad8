"""The five schemes: which gains each takes, checked and packed into its gains record.

PID (Eq. 14), SMC (Eq. 15, Eq. 16, Eq. 17, Eq. 18), F-PD (section 5.4.2), F-SMC (Eq. 20) and the
computed-torque baseline the paper lacks (CTC). The laws are in ``lt.control.laws``.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from lt.control.base import Controller, axis_gain
from lt.control.laws import CTCGains, FPDGains, FSMCGains, PIDGains, SMCGains

__all__ = ["PIDController", "SMCController", "FPDController", "FSMCController", "CTCController"]


class PIDController(Controller):
    """u = Kp e + Ki int(e) + Kd filtered(ed), per axis, with conditional integration.

    Gains: ``kp`` (N/m or N m/rad), ``ki`` (per s), ``kd`` (per rad/s), and
    ``derivative_filter_s``, the time constant of the first-order filter on the error
    rate (s). The rate comes from the measured pose rate, so a reference step gives no
    derivative kick.
    """

    scheme = "pid"

    def _pack(self, gains: Mapping, n: int, where: str) -> PIDGains:
        tf = float(gains.get("derivative_filter_s", 0.0))
        if not (np.isfinite(tf) and tf >= 0):
            raise ValueError(f"{where}.derivative_filter_s must be >= 0, got {tf}")
        return PIDGains(*(axis_gain(gains, k, n, where=where) for k in ("kp", "ki", "kd")), tf)


def _smc_params(gains: Mapping, n: int, where: str) -> SMCGains:
    disturbance = gains.get("disturbance", {}) or {}
    use = bool(gains.get("paper_disturbance_term", False))
    amp = float(disturbance.get("amplitude", 0.0))
    freq = float(disturbance.get("frequency_hz", 0.0))
    if use and not (np.isfinite(amp) and np.isfinite(freq) and freq >= 0):
        raise ValueError(f"{where}.disturbance needs a finite amplitude and frequency_hz >= 0")
    reaching = gains.get("reaching", "mass_weighted")
    if reaching not in ("mass_weighted", "paper"):
        raise ValueError(f"{where}.reaching must be 'mass_weighted' or 'paper', got {reaching!r}")
    return SMCGains(
        lam=axis_gain(gains, "lam", n, positive=True, where=where),
        k=axis_gain(gains, "k", n, positive=True, where=where),
        boundary_layer=axis_gain(gains, "boundary_layer", n, positive=True, where=where),
        disturbance_amplitude=amp, disturbance_frequency_hz=freq, paper_disturbance_term=use,
        mass_weighted=reaching == "mass_weighted",
    )


class SMCController(Controller):
    """Sliding mode, Eq. 15, Eq. 16, Eq. 17, Eq. 18, with s = ed + lambda e and a boundary layer.

    ``reaching: mass_weighted`` (default): u = M (xdd_d + lambda ed + K sat(s / Phi)) + h,
    k in m/s^2 or rad/s^2; each axis then obeys sdot_i = -k_i sat(s_i / Phi_i), so the
    sliding condition holds axis by axis. ``reaching: paper``: Eq. 18 as printed,
    u = M (xdd_d + lambda ed) + h + K sat(s / Phi), k in N or N m; its reaching term goes
    through M^-1, which couples the axes, and sampled at 1 kHz it can lock into a
    limit cycle outside the boundary layer (tests/test_control.py shows one).

    Gains: ``lam`` (1/s), ``k``, ``boundary_layer`` Phi (the width of the linear band of
    sat, in the units of s). With ``paper_disturbance_term: true`` the law adds the
    paper's p(t) K_p, i.e. it knows the disturbance p(t) (``disturbance``).
    """

    scheme = "smc"

    def _pack(self, gains: Mapping, n: int, where: str) -> SMCGains:
        return _smc_params(gains, n, where)


class FPDController(Controller):
    """Fuzzy PD (Mamdani, Tables 1 and 2): u_i = Ku f(Ke e_i, Kde ed_i).

    Gains: ``ke`` (1/rad or 1/m), ``kde`` (s/rad or s/m) map the error and its rate onto
    the normalised universe; ``ku`` (N m or N) scales the normalised output.
    """

    scheme = "fpd"
    needs_rules = True

    def _pack(self, gains: Mapping, n: int, where: str) -> FPDGains:
        if len(self.rule_base.inputs) != 2:
            raise ValueError(f"{where}.rules: F-PD needs a two-input rule base, got {len(self.rule_base.inputs)}")
        return FPDGains(*(axis_gain(gains, k, n, positive=True, where=where) for k in ("ke", "kde", "ku")),
                        self.rule_base.compiled)


class FSMCController(Controller):
    """Fuzzy sliding mode, Eq. 20: the SMC law plus w_i = Kw f(Ks s_paper,i).

    The rule base (NB -> PB ... PB -> NB) reads the paper's sliding variable, built on
    x - x_d, which is -s here. Gains: the SMC's, plus ``ks`` and ``kw``; w joins the
    switching term, so it goes through M with ``reaching: mass_weighted`` (kw in
    rad/s^2 or m/s^2) and is added as a force as printed (kw in N m or N).
    """

    scheme = "fsmc"
    needs_rules = True

    def _pack(self, gains: Mapping, n: int, where: str) -> FSMCGains:
        if len(self.rule_base.inputs) != 1:
            raise ValueError(f"{where}.rules: F-SMC needs a one-input rule base, got {len(self.rule_base.inputs)}")
        return FSMCGains(_smc_params(gains, n, where), axis_gain(gains, "ks", n, positive=True, where=where),
                         axis_gain(gains, "kw", n, where=where), self.rule_base.compiled)


class CTCController(Controller):
    """Computed torque: u = M (xdd_d + Kd ed + Kp e) + h, the model-based baseline.

    Gains ``kp`` (1/s^2) and ``kd`` (1/s) act on accelerations; with the exact model
    each axis follows e'' + Kd e' + Kp e = 0.
    """

    scheme = "ctc"

    def _pack(self, gains: Mapping, n: int, where: str) -> CTCGains:
        return CTCGains(*(axis_gain(gains, k, n, positive=True, where=where) for k in ("kp", "kd")))
