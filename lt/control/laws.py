"""The control laws as compiled kernels, one per scheme, chosen by the type of the gains.

Every law has the same signature, so that the compiled controller step
(``lt.control.step``) serves the simulation loop and the Python ``Controller`` alike:

    u = control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h)

``gains`` is the scheme's NamedTuple below (its type selects the law while numba types
the caller, so a loop compiled for PID holds PID's code only), ``memory`` (2n + 1,) what
the law remembers between samples, updated in place, ``dt`` the sample period in s, and
``M``, ``h`` the controller's model of the plant M xdd + h = u (read only by the laws
whose ``needs_model`` is true). n is the number of pose coordinates.

Errors follow the paper's Eq. 14: e = x_d - x, and ed = xd_d - xd.

The PID memory is [integral of e (n), filtered ed (n), saturated flag (1)]; the other
schemes use only the flag (index 2n), which the actuator stage sets when it clipped.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core.errors import TypingError
from numba.extending import overload

from lt.control.fuzzy_inference import CompiledRuleBase, evaluate_one
from lt.rotations import all_finite, condition_number, mv, solve_small

__all__ = ["PIDGains", "SMCGains", "FPDGains", "FSMCGains", "CTCGains", "control_law", "needs_model",
           "actuator_stage", "memory_size"]


class PIDGains(NamedTuple):
    """Eq. 14 with a filtered derivative: kp, ki, kd (n,) per axis, and the filter's time
    constant derivative_filter_s (s)."""

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    derivative_filter_s: float


class SMCGains(NamedTuple):
    """Eq. 15, Eq. 16, Eq. 17, Eq. 18: lam (n,) 1/s, k (n,) and boundary_layer Phi (n,); the paper's p(t) K_p
    term (disturbance_amplitude, disturbance_frequency_hz, used when
    paper_disturbance_term); mass_weighted: the reaching term goes through M."""

    lam: np.ndarray
    k: np.ndarray
    boundary_layer: np.ndarray
    disturbance_amplitude: float
    disturbance_frequency_hz: float
    paper_disturbance_term: bool
    mass_weighted: bool


class FPDGains(NamedTuple):
    """Section 5.4.2: input scalings ke, kde (n,), output scaling ku (n,), two-input rules."""

    ke: np.ndarray
    kde: np.ndarray
    ku: np.ndarray
    rules: CompiledRuleBase


class FSMCGains(NamedTuple):
    """Eq. 20: the SMC's gains plus the fuzzy term's input and output scalings ks, kw (n,)
    and its one-input rules."""

    smc: SMCGains
    ks: np.ndarray
    kw: np.ndarray
    rules: CompiledRuleBase


class CTCGains(NamedTuple):
    """Computed torque: kp (n,) 1/s^2, kd (n,) 1/s, acceleration gains."""

    kp: np.ndarray
    kd: np.ndarray


def memory_size(n: int) -> int:
    """Length of every scheme's memory for n pose coordinates."""
    return 2 * n + 1


@njit(cache=True)
def _sat(v):
    return min(1.0, max(-1.0, v))


@njit(cache=True)
def _pid(g, state, dt, e, ed):
    n = e.shape[0]
    tf = g.derivative_filter_s
    # A first-order filter on the measured error rate: the "filtered derivative".
    alpha = dt / (tf + dt)
    kp, ki, kd = g.kp, g.ki, g.kd  # once: each read of an array field takes a reference count
    u = np.empty(n)
    saturated = state[2 * n] > 0.5
    for i in range(n):
        state[n + i] += alpha * (ed[i] - state[n + i])
        # Conditional integration (anti-windup): hold the integral while the actuators
        # are clipped, unless the error would unwind it.
        if not saturated or e[i] * state[i] < 0:
            state[i] += e[i] * dt
        u[i] = kp[i] * e[i] + ki[i] * state[i] + kd[i] * state[n + i]
    return u


@njit(cache=True)
def _reaching(g, e, ed):
    """The SMC's switching term k sat(s / Phi), per axis, with Eq. 15 and Eq. 16's sliding
    variable s = ed + lambda e."""
    n = e.shape[0]
    reach = np.empty(n)
    k, lam, phi = g.k, g.lam, g.boundary_layer
    for i in range(n):
        reach[i] = k[i] * _sat((ed[i] + lam[i] * e[i]) / phi[i])
    return reach


@njit(cache=True)
def _smc(g, t, ed, xdd_d, M, h, reach):
    """Eq. 18 in the sign convention e = x_d - x, s = ed + lambda e.

    Mass-weighted reaching: u = M (xdd_d + lambda ed + reach) + h, so that with the exact
    model every axis obeys sdot_i = -reach_i and s . sdot < 0 outside the boundary
    layer. As printed: u = M (xdd_d + lambda ed) + h + reach, whose reaching term goes
    through M^-1 and couples the axes. ``reach`` is K sat(s / Phi), plus the fuzzy term
    w of Eq. 20 for the F-SMC.
    """
    n = ed.shape[0]
    weighted = g.mass_weighted
    a = np.empty(n)
    lam = g.lam
    for i in range(n):
        a[i] = xdd_d[i] + lam[i] * ed[i] + (reach[i] if weighted else 0.0)
    u = mv(M, a)
    amp, freq = g.disturbance_amplitude, g.disturbance_frequency_hz
    # The paper's p(t) K_p term: only when the controller is told the disturbance.
    scale = 1.0 + (amp * np.sin(2 * np.pi * freq * t) if g.paper_disturbance_term else 0.0)
    for i in range(n):
        u[i] += scale * h[i] + (0.0 if weighted else reach[i])
    return u


@njit(cache=True)
def _pid_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    """Eq. 14."""
    return _pid(g, state, dt, x_d - x, xd_d - xd)


@njit(cache=True)
def _smc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    e = x_d - x
    ed = xd_d - xd
    return _smc(g, t, ed, xdd_d, M, h, _reaching(g, e, ed))


@njit(cache=True)
def _fpd_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    n = x.shape[0]
    e = x_d - x
    ed = xd_d - xd
    u = np.empty(n)
    z = np.empty(2)
    # The records' fields once, not per axis: each read of a record holding arrays takes
    # a reference to every one of them.
    ke, kde, ku, rules = g.ke, g.kde, g.ku, g.rules
    for i in range(n):
        z[0] = ke[i] * e[i]
        z[1] = kde[i] * ed[i]
        u[i] = ku[i] * evaluate_one(rules, z)
    return u


@njit(cache=True)
def _fsmc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    """Eq. 20: the SMC law with the fuzzy term w added to its switching term."""
    n = x.shape[0]
    e = x_d - x
    ed = xd_d - xd
    smc = g.smc
    reach = _reaching(smc, e, ed)
    z = np.empty(1)
    ks, kw, lam, rules = g.ks, g.kw, smc.lam, g.rules  # once, as in _fpd_law
    for i in range(n):
        # The rule base reads the paper's s, built on x - x_d (the signs of Eq. 15 and Eq. 18).
        z[0] = -ks[i] * (ed[i] + lam[i] * e[i])
        reach[i] += kw[i] * evaluate_one(rules, z)
    return _smc(smc, t, ed, xdd_d, M, h, reach)


@njit(cache=True)
def _ctc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    """Inverse dynamics plus PD on the error."""
    n = x.shape[0]
    e = x_d - x
    ed = xd_d - xd
    a = np.empty(n)
    kp, kd = g.kp, g.kd
    for i in range(n):
        a[i] = xdd_d[i] + kd[i] * ed[i] + kp[i] * e[i]
    return mv(M, a) + h


#: gains type -> (law, whether it reads the model M, h)
_LAWS = {PIDGains: (_pid_law, False), SMCGains: (_smc_law, True), FPDGains: (_fpd_law, False),
         FSMCGains: (_fsmc_law, True), CTCGains: (_ctc_law, True)}


def _law_of(gains_type):
    cls = getattr(gains_type, "instance_class", None)
    if cls not in _LAWS:
        known = ", ".join(c.__name__ for c in _LAWS)
        raise TypingError(f"lt.control.laws: no control law for gains of type {gains_type}; known: {known}")
    return _LAWS[cls]


def control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    """The generalised force u (N or N m per pose coordinate) of one sample (compiled callers)."""
    raise NotImplementedError("lt.control.laws.control_law is called from compiled code (lt.control.step)")


def needs_model(gains) -> bool:
    """Whether the law of ``gains`` (a gains record, or its numba type while typing)
    reads the model (M, h)."""
    return _law_of(gains)[1] if hasattr(gains, "instance_class") else _LAWS[type(gains)][1]


@overload(control_law, strict=False)
def _control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    # The law itself, not a function calling it: a call level takes a reference to every
    # array among its arguments.
    return _law_of(gains)[0].py_func


@njit(cache=True)
def actuator_stage(J, u, force_limit, max_condition):
    """tau = J^-T u, clipped to the actuator limits.

    Returns (tau, clipped, condition): ``condition`` is cond(J). Beyond
    ``max_condition`` the step is not taken (tau = 0) and the caller must treat the pose
    as singular: J^-T would turn a bounded u into unbounded forces.
    """
    m = J.shape[0]
    # A pose where J is not finite (a 6-PUS rod that cannot reach) is as singular as it gets.
    cond = condition_number(J) if all_finite(J) else np.inf
    if not cond <= max_condition:
        return np.zeros(m), False, cond
    tau = solve_small(np.ascontiguousarray(J.T), u)[0]
    clipped = False
    for i in range(m):
        if tau[i] > force_limit[i]:
            tau[i] = force_limit[i]
            clipped = True
        elif tau[i] < -force_limit[i]:
            tau[i] = -force_limit[i]
            clipped = True
    return tau, clipped, cond
