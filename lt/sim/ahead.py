"""A cold closed loop compiled on two cores.

Compiling ``lt.sim.loop.closed_loop`` for a new robot x controller takes tens of seconds,
nearly all of it in its callees, which numba compiles one after the other. On a machine
with a spare core, ``compile_parts`` forks a process that compiles the plant's side
(the RK4 step with the plant's dynamics, the encoders, the physical-limit check) while
this process compiles the controller's side (the controller step, the sensor's forward
kinematics): two halves of about equal cost. Both write numba's cache; the loop then
loads the forked process's kernels from it instead of compiling them again. Each part
is compiled by calling it with the loop's own argument types (rows of the loop's
arrays), so the cached specialisation is the one the loop asks for.

A run may give the forked process more to compile once its half is done (``alongside``):
``lt.sim.experiment.run_built`` gives it the feasibility check, which then compiles while
this process compiles the loop's own module.

Nothing depends on the forked process: if it fails, the loop compiles what is missing.
Only a process that owns both cores should fork (``spare_core``): a single ``lt-run``,
not a worker of a pool whose other workers are busy.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
from contextlib import contextmanager

import numpy as np
from numba.core.compiler_lock import global_compiler_lock

from lt.control.step import controller_step, new_state
from lt.integrate import rk4_step, rk4_work
from lt.jit_cache import kernel_cache_dir
from lt.robots import kernels
from lt.sim import loop, sensing

__all__ = ["spare_core", "alongside", "loop_types", "loaded", "prepare", "mark_compiled", "compile_parts",
           "reap"]

_ALLOWED = [False]
_AFTER: list = []  # what a forked compile also runs after its half (``alongside``)
_RUNNING: list = []  # forked compiles still running those


@contextmanager
def spare_core():
    """Let the loops started in the block fork a compiling process when they are cold."""
    before = _ALLOWED[0]
    _ALLOWED[0] = _cores() >= 2 and "fork" in multiprocessing.get_all_start_methods()
    try:
        yield
    finally:
        _ALLOWED[0] = before


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _marker(types: tuple):
    digest = hashlib.sha256(str(types).encode()).hexdigest()[:16]
    return kernel_cache_dir() / "loops" / digest


def loaded(types: tuple) -> bool:
    """Whether this process holds the loop compiled for ``types`` (``loop_types``)."""
    return types in loop.closed_loop.overloads


def loop_types(args) -> tuple:
    """The numba types of ``closed_loop``'s arguments ``args``."""
    return tuple(loop.closed_loop.typeof_pyval(a) for a in args)


def prepare(args) -> None:
    """Before ``closed_loop(*args)``: in a ``spare_core`` block, compile the loop's parts
    on two cores (``compile_parts``) when the loop was never compiled for these types
    into the cache of these kernel sources (no marker file, ``mark_compiled``). Outside
    the block it reads nothing."""
    if not _ALLOWED[0]:
        return
    types = loop_types(args)
    if not loaded(types) and not _marker(types).is_file():
        compile_parts(*args[:3], *args[4:])


def mark_compiled(types: tuple) -> None:
    """Record that the loop for ``types`` is in the kernel cache (best effort); called
    after a call that compiled or loaded it."""
    path = _marker(types)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    except OSError:  # a read-only cache only loses the marker
        pass


def compile_parts(plant, model, ctrl, x_d, xd_d, xdd_d, u_ff, dist, x0, xd0, settings, sensor, limits) -> bool:
    """Compile the loop's callees on two cores (the loop's arguments, as ``closed_loop``'s).

    Returns whether the forked process compiled its part. The controller's state is not
    touched: the controller step runs on a scratch state. Inside ``alongside``, the
    forked process goes on with what it was given there, and the block's end reaps it.
    """
    n, m = x0.shape[0], ctrl.force_limit.shape[0]
    done_r, done_w = os.pipe()
    try:
        pid = os.fork()
    except OSError:  # no process to spare: the loop compiles everything here
        os.close(done_r)
        os.close(done_w)
        return False
    if pid == 0:
        code = 1
        try:
            os.close(done_r)
            rk4_step(plant, x0.copy(), xd0.copy(), np.zeros(m), 0.0, ctrl.sample_time / settings.substeps, dist,
                     rk4_work(n, m))
            q = kernels.system_one(plant, x0.copy(), np.zeros(m))[0]
            z = np.zeros(m)
            sensing.read_encoders(q, sensor.noise[0], sensor.resolution, z)
            kernels.first_limit(limits, x_d[0], x0.copy())
            sensing.observer_reset(np.zeros(m), np.zeros(m), z)
            sensing.observer_update(np.zeros(m), np.zeros(m), z, sensor.alpha, sensor.beta, ctrl.sample_time)
            os.write(done_w, b"1")
            os.close(done_w)
            for fn in _AFTER:  # while the loop compiles its own module
                fn()
            code = 0
        finally:
            os._exit(code)
    os.close(done_w)
    J = np.ascontiguousarray(np.eye(m, n))
    controller_step(ctrl, model, new_state(n, m), 0.0, x0.copy(), xd0.copy(), x_d[0], xd_d[0], xdd_d[0], J, u_ff[0])
    kernels.newton_batch(model, np.zeros((1, m)), x0.copy()[None], settings.fk_tolerance, settings.fk_max_iterations)
    with global_compiler_lock, os.fdopen(done_r, "rb") as done:
        compiled = done.read(1) == b"1"  # b"" when the forked process ended without its half
    if _AFTER:
        _RUNNING.append(pid)
    else:
        reap(pid)
    return compiled


def reap(pid: int) -> None:
    """Wait for the forked compile ``pid`` to end. The wait holds numba's compiler lock,
    so that ``lt.jit_cache.compile_timer`` counts it as compiling, which it is, and not
    as the simulation that follows."""
    with global_compiler_lock:
        os.waitpid(pid, 0)


@contextmanager
def alongside(fn):
    """Let a forked compile started in the block also call ``fn()`` once its half is
    done, while this process compiles the loop's own module; the block's end waits for
    it, so that ``fn``'s kernels are in the cache for the code after the block."""
    _AFTER.append(fn)
    try:
        yield
    finally:
        _AFTER.remove(fn)
        while _RUNNING:
            reap(_RUNNING.pop())
