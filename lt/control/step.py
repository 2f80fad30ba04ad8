"""One sample of the digital controller, compiled: hold, law, actuator stage, clipping.

``controller_step`` is the only implementation of the controller's behaviour; the
closed loop (``lt.sim.loop``) calls it at every sample and ``lt.control.Controller``
calls it from Python. Its parameters travel as a ``ControllerRecord`` and what it
remembers as a ``ControllerState``, both NamedTuples read by name.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from lt.control.laws import LawWork, actuator_stage_into, control_law, law_work, memory_size, needs_model
from lt.robots import kernels

__all__ = ["ControllerRecord", "ControllerState", "new_state", "controller_step"]


class ControllerRecord(NamedTuple):
    """What the compiled step needs of a controller.

    gains : a gains record of ``lt.control.laws`` (its type selects the law);
    sample_time : s; model_scale : the model is model_scale x (M, h) of ``model``
    (mismatch studies); force_limit : (n_act,) N; max_condition : cond(J) beyond which no
    force is applied.
    """

    gains: tuple
    sample_time: float
    model_scale: float
    force_limit: np.ndarray
    max_condition: float


class ControllerState(NamedTuple):
    """What the controller remembers, updated in place by ``controller_step``.

    memory : (2n + 1,) the law's memory (``lt.control.laws``); u : (n,) the held
    generalised force; tau : (n_act,) the held actuator forces, N; condition : (1,)
    cond(J) of the last sample; counters : int64 (3,) the index of the next sample
    instant, the samples taken and the samples whose forces were clipped; work : the
    scratch of a sample (``lt.control.laws.LawWork``), which holds nothing between
    samples.
    """

    memory: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    condition: np.ndarray
    counters: np.ndarray
    work: LawWork


NEXT_SAMPLE, SAMPLES, CLIPPED_SAMPLES = 0, 1, 2


def new_state(n_dof: int, n_act: int) -> ControllerState:
    """A controller state at rest: nothing remembered, zero output, no sample taken."""
    return ControllerState(np.zeros(memory_size(n_dof)), np.zeros(n_dof), np.zeros(n_act), np.zeros(1),
                           np.zeros(3, dtype=np.int64), law_work(n_dof, n_act))


def _law_model(gains, model, x, xd, scale, work):
    """work.M, work.h := (scale M, scale h) of the controller's model at (x, xd) for a law
    that reads them; nothing for one that does not (compiled callers: the choice is made
    while typing, so a PID step holds no dynamics code)."""
    raise NotImplementedError("lt.control.step._law_model is called from compiled code")


@overload(_law_model)
def _law_model_typed(gains, model, x, xd, scale, work):
    if needs_model(gains):
        def terms(gains, model, x, xd, scale, work):
            M, h = work.M, work.h
            kernels.dynamics_into(model, x, xd, M, h, work.J)
            for i in range(h.shape[0]):
                h[i] = scale * h[i]
                for j in range(h.shape[0]):
                    M[i, j] = scale * M[i, j]
    else:
        def terms(gains, model, x, xd, scale, work):
            pass
    return terms


@njit(cache=True)
def controller_step(ctrl, model, state, t, x, xd, x_d, xd_d, xdd_d, J, u_ff):
    """Take a sample if t has reached the next sample instant; otherwise hold.

    Parameters
    ----------
    ctrl : ControllerRecord
    model : a robot model record (``lt.robots.kernels``)
        The controller's model of the plant, used by the laws that need (M, h).
    state : ControllerState
        Updated in place: memory, held u and tau, condition and counters.
    t : float, s
    x, xd : ndarray (n,)
        The measured pose and rate.
    x_d, xd_d, xdd_d : ndarray (n,)
        The reference.
    J : ndarray (n_act, n)
        The actuator Jacobian at the measured pose.
    u_ff : ndarray (n,)
        A feedforward added to the law's u, the same for every scheme (the gravity
        feedforward of ``lt.control.gravity``; zeros for none), N or N m.

    Returns
    -------
    bool
        Whether a sample was taken. ``state.u`` and ``state.tau`` hold the output:
        tau = J^-T u clipped to the force limits, or 0 when cond(J) exceeds
        ``max_condition`` (then ``state.condition[0]`` says so and the caller treats the
        pose as singular).
    """
    dt = ctrl.sample_time
    counters = state.counters
    if t + 1e-9 * dt < counters[NEXT_SAMPLE] * dt:
        return False
    n = x.shape[0]
    # Each field once: a read of a field holding arrays takes a reference count per array.
    gains, memory, u, tau, work = ctrl.gains, state.memory, state.u, state.tau, state.work
    _law_model(gains, model, x, xd, ctrl.model_scale, work)
    control_law(gains, memory, dt, t, x, xd, x_d, xd_d, xdd_d, work.M, work.h, work, u)
    for i in range(n):
        u[i] += u_ff[i]
    clipped, cond = actuator_stage_into(J, u, ctrl.force_limit, ctrl.max_condition, tau, work.G, work.d, work.e,
                                        work.JT)
    memory[2 * n] = 1.0 if clipped else 0.0
    state.condition[0] = cond
    counters[NEXT_SAMPLE] = int(np.floor(t / dt + 1e-9)) + 1
    counters[SAMPLES] += 1
    if clipped:
        counters[CLIPPED_SAMPLES] += 1
    return True
