"""The control laws as compiled kernels, one per scheme, behind one switch.

Every law has the same signature, so that a compiled simulation loop and the Python
``Controller`` call the very same code:

    u = control_law(scheme, p, state, rules, dt, t, x, xd, x_d, xd_d, xdd_d, M, h)

``p`` packs the gains (layouts below, n = number of pose coordinates), ``state`` holds
what the law remembers between samples and is updated in place, ``rules`` is a
``CompiledRuleBase`` (ignored by the crisp schemes), ``dt`` the sample period in s, and
``M``, ``h`` the controller's model of the plant M xdd + h = u (ignored by PID and F-PD).

Errors follow the paper's Eq. 14: e = x_d - x, and ed = xd_d - xd.

=======  ==================================================================
scheme   p
=======  ==================================================================
PID      Kp (n), Ki (n), Kd (n), derivative filter time constant (1)
SMC      lambda (n), k (n), boundary layer Phi (n), disturbance amplitude,
         frequency (Hz) and switch (3): the paper's p(t) K_p term, then the
         reaching form (1): 1 = mass-weighted, 0 = as printed
F-PD     Ke (n), Kde (n), Ku (n)
F-SMC    the SMC layout, then Ks (n), Kw (n)
CTC      Kp (n), Kd (n), both in 1/s^2 and 1/s (acceleration gains)
=======  ==================================================================

The PID state is [integral of e (n), filtered ed (n), saturated flag (1)]; the other
schemes keep only the flag (index 2n), which the actuator stage sets when it clipped.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lt.control.fuzzy import evaluate_one
from lt.rotations import condition_number, mv, solve_small

__all__ = ["PID", "SMC", "FPD", "FSMC", "CTC", "SCHEMES", "control_law", "actuator_stage", "state_size"]

PID, SMC, FPD, FSMC, CTC = 0, 1, 2, 3, 4
SCHEMES = {"pid": PID, "smc": SMC, "fpd": FPD, "fsmc": FSMC, "ctc": CTC}


def state_size(n: int) -> int:
    """Length of the state vector of every scheme for n pose coordinates."""
    return 2 * n + 1


@njit(cache=True)
def _sat(v):
    return min(1.0, max(-1.0, v))


@njit(cache=True)
def _pid(p, state, dt, e, ed):
    n = e.shape[0]
    tf = p[3 * n]
    # A first-order filter on the measured error rate: the "filtered derivative".
    alpha = dt / (tf + dt)
    u = np.empty(n)
    saturated = state[2 * n] > 0.5
    for i in range(n):
        state[n + i] += alpha * (ed[i] - state[n + i])
        # Conditional integration (anti-windup): hold the integral while the actuators
        # are clipped, unless the error would unwind it.
        if not saturated or e[i] * state[i] < 0:
            state[i] += e[i] * dt
        u[i] = p[i] * e[i] + p[n + i] * state[i] + p[2 * n + i] * state[n + i]
    return u


@njit(cache=True)
def _reaching(p, e, ed):
    """The SMC's switching term k sat(s / Phi), per axis."""
    n = e.shape[0]
    reach = np.empty(n)
    for i in range(n):
        reach[i] = p[n + i] * _sat((ed[i] + p[i] * e[i]) / p[2 * n + i])
    return reach


@njit(cache=True)
def _smc(p, t, ed, xdd_d, M, h, reach):
    """Eq. 18 in the sign convention e = x_d - x, s = ed + lambda e.

    Mass-weighted reaching: u = M (xdd_d + lambda ed + reach) + h, so that with the exact
    model every axis obeys sdot_i = -reach_i and s . sdot < 0 outside the boundary
    layer. As printed: u = M (xdd_d + lambda ed) + h + reach, whose reaching term goes
    through M^-1 and couples the axes. ``reach`` is K sat(s / Phi), plus the fuzzy term
    w of Eq. 20 for the F-SMC.
    """
    n = ed.shape[0]
    weighted = p[3 * n + 3] > 0.5
    a = np.empty(n)
    for i in range(n):
        a[i] = xdd_d[i] + p[i] * ed[i] + (reach[i] if weighted else 0.0)
    u = mv(M, a)
    amp, freq, use_p = p[3 * n], p[3 * n + 1], p[3 * n + 2]
    # The paper's p(t) K_p term: only when the controller is told the disturbance.
    scale = 1.0 + (amp * np.sin(2 * np.pi * freq * t) if use_p > 0.5 else 0.0)
    for i in range(n):
        u[i] += scale * h[i] + (0.0 if weighted else reach[i])
    return u


@njit(cache=True)
def control_law(scheme, p, state, rules, dt, t, x, xd, x_d, xd_d, xdd_d, M, h):
    """The generalised force u (N or N m per pose coordinate) of one sample."""
    n = x.shape[0]
    e = x_d - x
    ed = xd_d - xd
    if scheme == PID:
        return _pid(p, state, dt, e, ed)
    if scheme == SMC:
        return _smc(p, t, ed, xdd_d, M, h, _reaching(p, e, ed))
    if scheme == FPD:
        u = np.empty(n)
        z = np.empty(2)
        for i in range(n):
            z[0] = p[i] * e[i]
            z[1] = p[n + i] * ed[i]
            u[i] = p[2 * n + i] * evaluate_one(rules, z)
        return u
    if scheme == FSMC:
        reach = _reaching(p, e, ed)
        base = 3 * n + 4
        z = np.empty(1)
        for i in range(n):
            # The rule base reads the paper's s, built on x - x_d (Eq. 15, 18 signs).
            z[0] = -p[base + i] * (ed[i] + p[i] * e[i])
            reach[i] += p[base + n + i] * evaluate_one(rules, z)
        return _smc(p, t, ed, xdd_d, M, h, reach)
    # CTC: inverse dynamics plus PD on the error.
    a = np.empty(n)
    for i in range(n):
        a[i] = xdd_d[i] + p[n + i] * ed[i] + p[i] * e[i]
    return mv(M, a) + h


@njit(cache=True)
def actuator_stage(J, u, force_limit, max_condition):
    """tau = J^-T u, clipped to the actuator limits.

    Returns (tau, clipped, condition): ``condition`` is cond(J). Beyond
    ``max_condition`` the step is not taken (tau = 0) and the caller must treat the pose
    as singular: J^-T would turn a bounded u into unbounded forces.
    """
    cond = condition_number(J)
    m = J.shape[0]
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
