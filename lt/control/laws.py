"""The control laws as compiled kernels, one per scheme, chosen by the type of the gains.

Every law has the same signature, so that the compiled controller step
(``lt.control.step``) serves the simulation loop and the Python ``Controller`` alike:

    control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u)

``gains`` is the scheme's NamedTuple below (its type selects the law while numba types
the caller, so a loop compiled for PID holds PID's code only), ``memory`` (2n + 1,) what
the law remembers between samples, updated in place, ``dt`` the sample period in s, and
``M``, ``h`` the controller's model of the plant M xdd + h = u (read only by the laws
whose ``needs_model`` is true). The law writes u (n,), using the scratch arrays of
``work`` (a ``LawWork``), so that a sample allocates nothing. n is the number of pose
coordinates.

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

from lt.control.fuzzy_inference import CompiledRuleBase, evaluate_into
from lt.rotations import all_finite, condition_number_into, mv_into, solve_in_place

__all__ = ["PIDGains", "SMCGains", "FPDGains", "FSMCGains", "CTCGains", "control_law", "needs_model",
           "actuator_stage", "actuator_stage_into", "LawWork", "law_work", "memory_size"]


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
def _pid_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    """Eq. 14 with a filtered derivative."""
    n = x.shape[0]
    # A first-order filter on the measured error rate: the "filtered derivative".
    alpha = dt / (g.derivative_filter_s + dt)
    kp, ki, kd = g.kp, g.ki, g.kd  # once: each read of an array field takes a reference count
    saturated = state[2 * n] > 0.5
    for i in range(n):
        e = x_d[i] - x[i]
        ed = xd_d[i] - xd[i]
        state[n + i] += alpha * (ed - state[n + i])
        # Conditional integration (anti-windup): hold the integral while the actuators
        # are clipped, unless the error would unwind it.
        if not saturated or e * state[i] < 0:
            state[i] += e * dt
        u[i] = kp[i] * e + ki[i] * state[i] + kd[i] * state[n + i]


@njit(cache=True)
def _reaching(g, x, xd, x_d, xd_d, reach):
    """reach = the SMC's switching term k sat(s / Phi), per axis, with Eq. 15 and Eq. 16's
    sliding variable s = ed + lambda e."""
    k, lam, phi = g.k, g.lam, g.boundary_layer
    for i in range(x.shape[0]):
        reach[i] = k[i] * _sat(((xd_d[i] - xd[i]) + lam[i] * (x_d[i] - x[i])) / phi[i])


@njit(cache=True)
def _smc(g, t, xd, xd_d, xdd_d, M, h, reach, a, u):
    """u by Eq. 18 in the sign convention e = x_d - x, s = ed + lambda e (a: scratch).

    Mass-weighted reaching: u = M (xdd_d + lambda ed + reach) + h, so that with the exact
    model every axis obeys sdot_i = -reach_i and s . sdot < 0 outside the boundary
    layer. As printed: u = M (xdd_d + lambda ed) + h + reach, whose reaching term goes
    through M^-1 and couples the axes. ``reach`` is K sat(s / Phi), plus the fuzzy term
    w of Eq. 20 for the F-SMC.
    """
    n = xd.shape[0]
    weighted = g.mass_weighted
    lam = g.lam
    for i in range(n):
        a[i] = xdd_d[i] + lam[i] * (xd_d[i] - xd[i]) + (reach[i] if weighted else 0.0)
    mv_into(M, a, u)
    amp, freq = g.disturbance_amplitude, g.disturbance_frequency_hz
    # The paper's p(t) K_p term: only when the controller is told the disturbance.
    scale = 1.0 + (amp * np.sin(2 * np.pi * freq * t) if g.paper_disturbance_term else 0.0)
    for i in range(n):
        u[i] += scale * h[i] + (0.0 if weighted else reach[i])


@njit(cache=True)
def _smc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    reach = work.a
    _reaching(g, x, xd, x_d, xd_d, reach)
    _smc(g, t, xd, xd_d, xdd_d, M, h, reach, work.b, u)


@njit(cache=True)
def _fpd_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    """Section 5.4.2: u_i = ku_i F(ke_i e_i, kde_i ed_i), F the two-input rule base."""
    z, scratch = work.z, work.fuzzy  # z: the two inputs
    # The records' fields once, not per axis: each read of a record holding arrays takes
    # a reference to every one of them.
    ke, kde, ku, rules = g.ke, g.kde, g.ku, g.rules
    for i in range(x.shape[0]):
        z[0] = ke[i] * (x_d[i] - x[i])
        z[1] = kde[i] * (xd_d[i] - xd[i])
        u[i] = ku[i] * evaluate_into(rules, z, scratch)


@njit(cache=True)
def _fsmc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    """Eq. 20: the SMC law with the fuzzy term w added to its switching term."""
    smc = g.smc
    reach, z, scratch = work.a, work.z[:1], work.fuzzy  # z: the one input
    _reaching(smc, x, xd, x_d, xd_d, reach)
    ks, kw, lam, rules = g.ks, g.kw, smc.lam, g.rules  # once, as in _fpd_law
    for i in range(x.shape[0]):
        # The rule base reads the paper's s, built on x - x_d (the signs of Eq. 15 and Eq. 18).
        z[0] = -ks[i] * ((xd_d[i] - xd[i]) + lam[i] * (x_d[i] - x[i]))
        reach[i] += kw[i] * evaluate_into(rules, z, scratch)
    _smc(smc, t, xd, xd_d, xdd_d, M, h, reach, work.b, u)


@njit(cache=True)
def _ctc_law(g, state, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    """Inverse dynamics plus PD on the error."""
    a = work.a
    kp, kd = g.kp, g.kd
    for i in range(x.shape[0]):
        a[i] = xdd_d[i] + kd[i] * (xd_d[i] - xd[i]) + kp[i] * (x_d[i] - x[i])
    mv_into(M, a, u)
    for i in range(x.shape[0]):
        u[i] += h[i]


#: gains type -> (law, whether it reads the model M, h)
_LAWS = {PIDGains: (_pid_law, False), SMCGains: (_smc_law, True), FPDGains: (_fpd_law, False),
         FSMCGains: (_fsmc_law, True), CTCGains: (_ctc_law, True)}


def _law_of(gains_type):
    cls = getattr(gains_type, "instance_class", None)
    if cls not in _LAWS:
        known = ", ".join(c.__name__ for c in _LAWS)
        raise TypingError(f"lt.control.laws: no control law for gains of type {gains_type}; known: {known}")
    return _LAWS[cls]


def control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    """u (n,) := the generalised force (N or N m per pose coordinate) of one sample
    (compiled callers; ``work`` a ``LawWork``)."""
    raise NotImplementedError("lt.control.laws.control_law is called from compiled code (lt.control.step)")


def needs_model(gains) -> bool:
    """Whether the law of ``gains`` (a gains record, or its numba type while typing)
    reads the model (M, h)."""
    return _law_of(gains)[1] if hasattr(gains, "instance_class") else _LAWS[type(gains)][1]


@overload(control_law, strict=False)
def _control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, M, h, work, u):
    # The law itself, not a function calling it: a call level takes a reference to every
    # array among its arguments.
    return _law_of(gains)[0].py_func


class LawWork(NamedTuple):
    """The scratch arrays of one controller sample, made once per controller (``law_work``).

    M (n, n), h (n,), J (n_act, n): the controller's model (M, h) for the laws that
    read it, and the Jacobian that its dynamics kernel writes too; a, b (n,): the laws'
    vectors; z (2,): the fuzzy inputs; fuzzy: the rule base's scratch
    (``lt.control.fuzzy_inference.evaluate_into``); G (n, n), d, e (n,): cond(J)
    (``lt.rotations.condition_number_into``); JT (n_act, n_act): J^T, solved in place.
    """

    M: np.ndarray
    h: np.ndarray
    J: np.ndarray
    a: np.ndarray
    b: np.ndarray
    z: np.ndarray
    fuzzy: np.ndarray
    G: np.ndarray
    d: np.ndarray
    e: np.ndarray
    JT: np.ndarray


#: Long enough for the scratch of any rule base with up to 16 sets per variable and two inputs.
FUZZY_SCRATCH = 2 * 2 * 16 + 2 * 2 + 13 * 16


def law_work(n: int, m: int) -> LawWork:
    """The scratch of a controller with n pose coordinates and m actuators."""
    return LawWork(np.zeros((n, n)), np.zeros(n), np.zeros((m, n)), np.empty(n), np.empty(n), np.empty(2),
                   np.empty(FUZZY_SCRATCH), np.empty((n, n)), np.empty(n), np.empty(n), np.empty((m, m)))


@njit(cache=True)
def actuator_stage(J, u, force_limit, max_condition):
    """tau = J^-T u, clipped to the actuator limits.

    Returns (tau, clipped, condition): ``condition`` is cond(J). Beyond
    ``max_condition`` the step is not taken (tau = 0) and the caller must treat the pose
    as singular: J^-T would turn a bounded u into unbounded forces.
    """
    n, m = J.shape[1], J.shape[0]
    tau = np.empty(m)
    clipped, cond = actuator_stage_into(J, u, force_limit, max_condition, tau, np.empty((n, n)), np.empty(n),
                                        np.empty(n), np.empty((m, m)))
    return tau, clipped, cond


@njit(cache=True)
def actuator_stage_into(J, u, force_limit, max_condition, tau, G, d, e, JT):
    """``actuator_stage`` into tau (m,), with the scratch of ``LawWork`` (G, d, e, JT):
    returns (clipped, condition)."""
    m = J.shape[0]
    # A pose where J is not finite (a 6-PUS rod that cannot reach) is as singular as it gets.
    cond = condition_number_into(J, G, d, e) if all_finite(J) else np.inf
    if not cond <= max_condition:
        for i in range(m):
            tau[i] = 0.0
        return False, cond
    for i in range(m):
        tau[i] = u[i]
        for j in range(m):
            JT[i, j] = J[j, i]
    solve_in_place(JT, tau)
    clipped = False
    for i in range(m):
        if tau[i] > force_limit[i]:
            tau[i] = force_limit[i]
            clipped = True
        elif tau[i] < -force_limit[i]:
            tau[i] = -force_limit[i]
            clipped = True
    return clipped, cond
