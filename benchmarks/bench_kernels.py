"""Speed of the compiled robot kernels and of the closed loop they serve. Prints one
Markdown table.

    python benchmarks/bench_kernels.py [--repeats 5] [--states 100000]

- ``kernels.dynamics`` (M_x, h, J) and ``kernels.system`` (IK residual and Jacobian) in
  µs per call from compiled code: a small njit loop over random states, per robot and
  per 3-SPS-1S model variant;
- the same for the previous kernels, copied below verbatim (only renamed) as the
  reference measured in the same run, and their agreement with the current kernels
  (max |new - old| / max |old| per output, which must stay below 1e-12);
- the closed-loop real-time factor, 20 s at 1 kHz through ``lt.sim.simulate``, for every
  controller: the 3-SPS-1S on the regulation task, the 6-PUS on the circle.

Each time is the median of ``--repeats`` runs after a warm-up call (numba compilation
excluded). Everything here compiles with ``cache=False``: numba's cache does not notice
when a kernel that a cached function calls has changed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numba import njit

# Measure the working tree, not an installed copy of the package.
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import lt.config
import lt.control
import lt.robots
import lt.sim
from lt.robots import kernels
from lt.rotations import (
    dot,
    euler_rate_derivatives_one,
    euler_rate_one,
    mm,
    mtm,
    mv,
    rot_derivatives_one,
    rot_one,
    skew_one,
)
from lt.tasks.references import make_reference
from common import machine, median_time

AGREEMENT_TOLERANCE = 1e-12
CONTROLLERS = ("pid", "smc", "fpd", "fsmc", "ctc")
CASES = (  # (label, robot name, overrides, whether to time kernels.system too)
    ("3sps lagrange", "3sps", {}, True),
    ("3sps paper", "3sps", {"dynamics": "paper"}, False),
    ("3sps lagrange, com offset", "3sps", {"com_offset": (0.01, -0.02, 0.03)}, False),
    ("6pus", "6pus", {}, True),
    ("6pus, slider mass + com offset", "6pus", {"slider_mass": 0.614, "com_offset": (0.01, -0.015, 0.02)}, False),
)
LOOP_TASKS = (("3sps", "regulation"), ("6pus", "circle"))


# -- the previous kernels, verbatim (renamed) -------------------------------------------
# lt/robots/sps3_kernels.py at commit 84c5294, before the tuple rewrite.


@njit(cache=False)
def _ik_and_jacobian_3sps(x, geom):
    A, Bp, _, P = geom
    R = rot_one(x)
    dR = rot_derivatives_one(x)
    q = np.empty(3)
    J = np.empty((3, 3))
    for i in range(3):
        v = P + mv(R, Bp[i]) - A[i]
        q[i] = np.sqrt(dot(v, v))
        s = v / q[i]
        for k in range(3):
            J[i, k] = dot(s, mv(dR[k], Bp[i]))
    return q, J


@njit(cache=False)
def _system_reference_3sps(x, q, geom):
    qx, J = _ik_and_jacobian_3sps(x, geom)
    return qx - q, J


@njit(cache=False)
def _outer(a, b):
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i] * b[j]
    return out


@njit(cache=False)
def _sandwich(S, Pi, T):
    """S^T Pi T for 3x3 matrices."""
    return mtm(S, mm(Pi, T))


@njit(cache=False)
def _dynamics_reference_3sps(x, xd, geom, mass):
    """M_x, h and J for one pose, with M_x xdd + h = J^T tau (see the module docstring)."""
    A, Bp, _, P = geom
    Ib, Jl, me, g, flags = mass
    paper = flags[0]
    R = rot_one(x)
    dR = rot_derivatives_one(x)
    E = euler_rate_one(x)
    dE = euler_rate_derivatives_one(x)
    eye = np.eye(3)
    IbRt = mm(Ib, R.T)
    M = mm(R, IbRt)
    Iw = M.copy()
    dM = np.zeros((3, 3, 3))
    for k in range(3):
        t = mm(dR[k], IbRt)
        dM[k] = t + t.T
    w = mv(E, xd)
    leg_tip = np.zeros(3)
    J = np.empty((3, 3))
    for i in range(3):
        b = mv(R, Bp[i])
        v = P + b - A[i]
        d = np.sqrt(dot(v, v))
        s = v / d
        Pi = eye - _outer(s, s)
        S = skew_one(b)
        c = Jl[i] / (d * d)
        PiS = mm(Pi, S)
        StPiS = mtm(S, PiS)
        M += c * StPiS
        for k in range(3):
            db = mv(dR[k], Bp[i])
            dd = dot(s, db)
            J[i, k] = dd
            ds = mv(Pi, db) / d
            dP = -(_outer(ds, s) + _outer(s, ds))
            dS = skew_one(db)
            dc = -2.0 * Jl[i] * dd / (d * d * d)
            t = mtm(dS, PiS)
            dM[k] += dc * StPiS + c * (t + t.T + _sandwich(S, dP, S))
        leg_tip += c * mv(S, mv(Pi, np.cross(w, np.cross(w, b))))
    ME = mm(M, E)
    Mx = mtm(E, ME)
    h = np.zeros(3)
    if paper > 0.5:
        Ed = np.zeros((3, 3))
        for k in range(3):
            Ed += dE[k] * xd[k]
        torque_g = np.cross(mv(R, me), g)
        h = mv(E.T, np.cross(w, mv(Iw, w)) + leg_tip - torque_g + mv(M, mv(Ed, xd)))
    else:
        dMx = np.empty((3, 3, 3))
        for k in range(3):
            t = mtm(dE[k], ME)
            dMx[k] = t + t.T + _sandwich(E, dM[k], E)
        for k in range(3):
            h += mv(dMx[k], xd) * xd[k]
        for j in range(3):
            h[j] -= 0.5 * dot(xd, mv(dMx[j], xd))
            h[j] -= dot(g, mv(dR[j], me))
    return Mx, h, J


# lt/robots/pus6_kernels.py at commit 84c5294, before the tuple rewrite.


@njit(cache=False)
def _limbs_6pus(x, geom):
    """Slider positions q (6,), rods rho (6, 3), R b_i (6, 3) and dq/dx (6, 6) for one pose."""
    A, Bp, U, s_ = geom
    r, branch = s_[0], s_[1:]
    R = rot_one(x[3:])
    dR = rot_derivatives_one(x[3:])
    q = np.empty(6)
    rho = np.empty((6, 3))
    Rb = np.empty((6, 3))
    J = np.empty((6, 6))
    for i in range(6):
        b = mv(R, Bp[i])
        Rb[i] = b
        v = x[:3] + b - A[i]
        uv = dot(U[i], v)
        disc = uv * uv - dot(v, v) + r * r
        if disc < 0.0:
            q[i] = np.nan
            rho[i] = np.nan
            J[i] = np.nan
            continue
        q[i] = uv + branch[i] * np.sqrt(disc)
        rho[i] = v - q[i] * U[i]
        # Implicit differentiation of |rho|^2 = r^2: dq = rho.dv / rho.u.
        ru = dot(rho[i], U[i])
        for k in range(3):
            J[i, k] = rho[i, k] / ru
            J[i, 3 + k] = dot(rho[i], mv(dR[k], Bp[i])) / ru
    return q, rho, Rb, J


@njit(cache=False)
def _system_reference_6pus(x, q, geom):
    qx, _, _, J = _limbs_6pus(x, geom)
    return qx - q, J


@njit(cache=False)
def _dynamics_reference_6pus(x, xd, geom, mass):
    """M_x, h and J for one pose, with M_x xdd + h = J^T tau (see the module docstring)."""
    Ib, a_, e, g, c_ = mass
    m, ms = a_[0], c_[0]
    thd = xd[3:]
    R = rot_one(x[3:])
    dR = rot_derivatives_one(x[3:])
    E = euler_rate_one(x[3:])
    dE = euler_rate_derivatives_one(x[3:])
    c = mv(R, e)
    C = skew_one(c)
    # Centre-of-mass velocity v_c = p' - C E thd; angular velocity w = E thd.
    Ac = mm(C, E)
    IbRt = mm(Ib, R.T)
    Iw = mm(R, IbRt)
    IwE = mm(Iw, E)
    M = np.zeros((6, 6))
    for i in range(3):
        M[i, i] = m
    M[:3, 3:] = -m * Ac
    M[3:, :3] = -m * Ac.T
    M[3:, 3:] = m * mtm(Ac, Ac) + mtm(E, IwE)
    h = np.zeros(6)
    dM = np.zeros((6, 6))
    for k in range(3):
        dc = mv(dR[k], e)
        dA = mm(skew_one(dc), E) + mm(C, dE[k])
        t = mm(dR[k], IbRt)
        dIw = t + t.T
        tA = mtm(dA, Ac)
        tE = mtm(dE[k], IwE)
        dM[:3, 3:] = -m * dA
        dM[3:, :3] = -m * dA.T
        dM[3:, 3:] = m * (tA + tA.T) + tE + tE.T + mtm(E, mm(dIw, E))
        # Lagrange: d/dt(M xd) - dT/dx = M xdd + sum_k (dM_k xd) xd_k - xd^T dM xd / 2.
        dMxd = mv(dM, xd)
        h += dMxd * thd[k]
        h[3 + k] -= 0.5 * dot(xd, dMxd) + m * dot(g, dc)
    h[:3] -= m * g
    q, rho, Rb, J = _limbs_6pus(x, geom)  # noqa: RUF059 (verbatim)
    if ms > 0.0:
        # T_s = m_s |J xd|^2 / 2 gives m_s J^T (J xdd + Jdot xd); Jdot xd from
        # differentiating rho.(v' - qdot u) = 0 once more.
        U = geom[2]
        w = mv(E, thd)
        Ed = np.zeros((3, 3))
        for k in range(3):
            Ed += dE[k] * thd[k]
        wd = mv(Ed, thd)
        qd = mv(J, xd)
        bias = np.empty(6)
        for i in range(6):
            b = Rb[i]
            rhod = xd[:3] + np.cross(w, b) - qd[i] * U[i]
            quad = np.cross(wd, b) + np.cross(w, np.cross(w, b))
            bias[i] = (dot(rho[i], quad) + dot(rhod, rhod)) / dot(rho[i], U[i]) - dot(g, U[i])
        M += ms * mtm(J, J)
        h += ms * mv(J.T, bias)
    return M, h, J


# -- timing loops ------------------------------------------------------------------------


def _packed(robot) -> tuple:
    """The positional (geom, mass) tuples the reference kernels above were written for."""
    m = robot.model
    if robot.kind == "3sps":
        geom = (m.base_joints, m.platform_joints, np.zeros((3, 3)), m.center)
        mass = (m.platform_inertia, m.leg_inertia, m.mass_moment, m.gravity,
                np.array([1.0 if m.paper_dynamics else 0.0]))
    else:
        geom = (m.slider_origins, m.platform_joints, m.slider_axes, np.concatenate([[m.rod_length], m.branches]))
        mass = (m.platform_inertia, np.array([m.platform_mass]), m.com_offset, m.gravity, np.array([m.slider_mass]))
    return geom, mass


@njit(cache=True)
def _time_dynamics(model, X, XD):
    acc = 0.0
    for n in range(X.shape[0]):
        M, h, J = kernels.dynamics(model, X[n], XD[n])
        acc += M[0, 0] + h[0] + J[0, 0]
    return acc


@njit(cache=False)
def _time_dynamics_reference_3sps(X, XD, geom, mass):
    acc = 0.0
    for n in range(X.shape[0]):
        M, h, J = _dynamics_reference_3sps(X[n], XD[n], geom, mass)
        acc += M[0, 0] + h[0] + J[0, 0]
    return acc


@njit(cache=False)
def _time_dynamics_reference_6pus(X, XD, geom, mass):
    acc = 0.0
    for n in range(X.shape[0]):
        M, h, J = _dynamics_reference_6pus(X[n], XD[n], geom, mass)
        acc += M[0, 0] + h[0] + J[0, 0]
    return acc


@njit(cache=False)
def _time_system(model, X, Q):
    acc = 0.0
    for n in range(X.shape[0]):
        r, J = kernels.system(model, X[n], Q[n])
        acc += r[0] + J[0, 0]
    return acc


@njit(cache=False)
def _time_system_reference_3sps(X, Q, geom):
    acc = 0.0
    for n in range(X.shape[0]):
        r, J = _system_reference_3sps(X[n], Q[n], geom)
        acc += r[0] + J[0, 0]
    return acc


@njit(cache=False)
def _time_system_reference_6pus(X, Q, geom):
    acc = 0.0
    for n in range(X.shape[0]):
        r, J = _system_reference_6pus(X[n], Q[n], geom)
        acc += r[0] + J[0, 0]
    return acc


REFERENCE_DYNAMICS = {"3sps": _dynamics_reference_3sps, "6pus": _dynamics_reference_6pus}
REFERENCE_SYSTEM = {"3sps": _system_reference_3sps, "6pus": _system_reference_6pus}


def _reference_dynamics_timer(name, X, XD, geom, mass):
    if name == "3sps":
        return lambda: _time_dynamics_reference_3sps(X, XD, geom, mass)
    return lambda: _time_dynamics_reference_6pus(X, XD, geom, mass)


def _reference_system_timer(name, X, Q, geom):
    if name == "3sps":
        return lambda: _time_system_reference_3sps(X, Q, geom)
    return lambda: _time_system_reference_6pus(X, Q, geom)


# -- measurements ----------------------------------------------------------------------


def random_states(robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """n workspace poses (n, n_dof) and normal rates (rad/s, m/s: scale 1 and 0.3)."""
    rng = np.random.default_rng(seed)
    x = np.ascontiguousarray(robot.sample_workspace(n, seed=seed), dtype=float)
    scale = 1.0 if robot.kind == "3sps" else 0.3
    return x, np.ascontiguousarray(rng.normal(scale=scale, size=x.shape))


def agreement(fn_new, fn_old, args) -> np.ndarray:
    """Max over the states of max |new - old| / max |old|, per returned array."""
    worst = None
    for a in args:
        new, old = fn_new(*a), fn_old(*a)
        rel = np.array([np.max(np.abs(n - o)) / max(np.max(np.abs(o)), 1e-300) for n, o in zip(new, old)])
        worst = rel if worst is None else np.maximum(worst, rel)
    return worst


def case_rows(label: str, name: str, overrides: dict, with_system: bool, n_states: int,
              repeats: int) -> tuple[list, bool]:
    """Table rows of one robot variant, and whether new and previous kernels agree."""
    robot = lt.robots.make(name, **overrides)
    model = robot.model
    geom, mass = _packed(robot)
    X, XD = random_states(robot, n_states, seed=1)
    m = min(1000, n_states)  # states for the agreement check
    t_new = median_time(lambda: _time_dynamics(model, X, XD), repeats) / n_states * 1e6
    t_old = median_time(_reference_dynamics_timer(name, X, XD, geom, mass), repeats) / n_states * 1e6
    rel = agreement(lambda x, xd: kernels.dynamics_one(model, x, xd),
                    lambda x, xd: REFERENCE_DYNAMICS[name](x, xd, geom, mass), zip(X[:m], XD[:m]))
    ok = bool(np.all(rel < AGREEMENT_TOLERANCE))
    rows = [(label, "`kernels.dynamics` (M_x, h, J)", f"{t_new:.2f} µs", f"{t_old:.2f} µs",
             f"{t_old / t_new:.1f}x", f"M {rel[0]:.0e}, h {rel[1]:.0e}, J {rel[2]:.0e}")]
    if with_system:
        Q = np.ascontiguousarray(robot.inverse_kinematics(X) + 1e-3)
        t_new = median_time(lambda: _time_system(model, X, Q), repeats) / n_states * 1e6
        t_old = median_time(_reference_system_timer(name, X, Q, geom), repeats) / n_states * 1e6
        rel = agreement(lambda x, q: kernels.system_one(model, x, q),
                        lambda x, q: REFERENCE_SYSTEM[name](x, q, geom), zip(X[:m], Q[:m]))
        ok &= bool(np.all(rel < AGREEMENT_TOLERANCE))
        rows.append((name, "`kernels.system` (IK - q, J)", f"{t_new:.2f} µs", f"{t_old:.2f} µs",
                     f"{t_old / t_new:.1f}x", f"IK - q {rel[0]:.0e}, J {rel[1]:.0e}"))
    return rows, ok


def loop_row(name: str, task: str, ctrl: str, repeats: int) -> tuple:
    """The closed-loop row of one controller: 20 s at 1 kHz, default settings."""
    robot = lt.robots.make(name)
    reference = make_reference(lt.config.load_group_yaml("task", task), robot.pose_names)
    controller = lt.control.make(ctrl, robot)
    result = {}

    def run():
        result["r"] = lt.sim.simulate(robot, controller, reference)

    wall = median_time(run, repeats)
    res = result["r"]
    duration = float(res.t[-1])
    what = f"closed loop `{ctrl}`, {duration:.0f} s at {1.0 / controller.sample_time:.0f} Hz"
    return (f"{name}, {task}", what, f"RTF {duration / wall:.0f}", "—", "—",
            f"{wall * 1e3:.0f} ms per run, status {res.status}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--states", type=int, default=100_000)
    args = parser.parse_args()
    rows, ok = [], True
    for case in CASES:
        case_rows_, case_ok = case_rows(*case, args.states, args.repeats)
        rows += case_rows_
        ok &= case_ok
    rows += [loop_row(name, task, ctrl, args.repeats) for name, task in LOOP_TASKS for ctrl in CONTROLLERS]
    print(f"Machine: {machine()}. Median of {args.repeats} runs after a warm-up; kernels over "
          f"{args.states} random states from compiled code.\n")
    print("| robot / model | measurement | now | previous kernels | speed-up | agreement (rel.) / detail |")
    print("|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    if not ok:
        raise SystemExit(f"the new kernels differ from the previous ones by more than {AGREEMENT_TOLERANCE:g}")


if __name__ == "__main__":
    main()
