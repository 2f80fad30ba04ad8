"""The compiled closed loop against MuJoCo on the same mechanisms, and one step's cost.

    python benchmarks/bench_mujoco.py [--repeats 5] [--duration 2] [--study-draws 2]

Three tables:

1. Real-time factor (simulated s per wall s) of MuJoCo stepping a 3-SPS-1S-like and a
   6-PUS-like closed chain from a Python loop at 1 kHz with RK4 (``mj_step``, a PD law on
   the actuator lengths in numpy each step), and of ``lt.sim.simulate`` on the same
   mechanism for every controller, each with the scaled tracking task and the floor
   vibration; interleaved, median of ``--repeats``. The ratio is ours over MuJoCo's;
   "us/step" is ours per controller step, and "10x needs" the us per step of a loop ten
   times as fast as MuJoCo.
2. One controller step of the compiled loop, by part, in microseconds per step, each
   part timed in a compiled loop of many calls: forward kinematics (IK, Newton-Raphson,
   the measured rate), the controller (``controller_step``: the model for the model-based
   laws, the law, the actuator stage), the plant's four RK4 stages (no disturbance), the
   disturbance at the four stages, the physical-limit checks of the reference and the
   pose, and storing the sample. "loop" is the whole compiled loop's wall time per step,
   "no law" the sum without the controller: what a step costs before any law runs, to
   set beside table 1's "10x needs".
3. Throughput of the robustness study (``experiment=robustness``: 10 s of the lock task,
   the tuned gains, realistic encoders): draws per second on one core, mixed over both
   robots and the five controllers, and what that makes 10,000 draws.

The MuJoCo models: the wrist's platform hangs on a ball joint at P, each leg is a ball
joint at A_i carrying a prismatic joint whose tip is welded to B_i by a ``connect``
equality; the 6-PUS's sliders are prismatic joints along z at a_i, each carrying a rod on
a ball joint (for the U joint) whose tip connects to the free-floating platform. Masses
and inertias are the robots' presets; the legs get 0.25 kg halves, the 6-PUS rods 10 g.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from numba import njit

from lt.config import compose
from lt.control.step import controller_step
from lt.integrate import rk4_step, rk4_work
from lt.robots import kernels
from lt.rotations import mv, solve_small
from lt.sim.experiment import build
from lt.sim.simulate import disturbance_record
from common import machine, parallel_ceiling

CONTROLLERS = ("pid", "smc", "fpd", "fsmc", "ctc")


def _vec(v) -> str:
    return " ".join(f"{c:.6g}" for c in v)


def _z_to(direction) -> str:
    """The quaternion (w x y z) turning +z onto ``direction``."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    axis = np.cross([0.0, 0.0, 1.0], d)
    s, c = np.linalg.norm(axis), d[2]
    if s < 1e-12:
        return "1 0 0 0"
    angle = np.arctan2(s, c)
    axis = axis / s
    return _vec([np.cos(angle / 2), *(np.sin(angle / 2) * axis)])


def wrist_xml(robot) -> str:
    p = robot.params
    P = robot.center
    legs, eq, act = [], [], []
    for i, (a, b) in enumerate(zip(robot.base_joints, robot.platform_joints)):
        B = P + b
        length = float(np.linalg.norm(B - a))
        legs.append(f"""
    <body name="leg{i}" pos="{_vec(a)}" quat="{_z_to(B - a)}">
      <joint name="base{i}" type="ball"/>
      <inertial pos="0 0 {length / 4:.6g}" mass="0.25" diaginertia="0.004 0.004 0.0001"/>
      <body name="rod{i}">
        <joint name="slide{i}" type="slide" axis="0 0 1"/>
        <inertial pos="0 0 {3 * length / 4:.6g}" mass="0.25" diaginertia="0.004 0.004 0.0001"/>
      </body>
    </body>""")
        eq.append(f'<connect body1="rod{i}" body2="platform" anchor="0 0 {length:.6g}"/>')
        act.append(f'<motor joint="slide{i}" ctrlrange="{-p.force_limit} {p.force_limit}" ctrllimited="true"/>')
    inertia = np.diag(np.asarray(p.platform_inertia))
    return f"""<mujoco model="3sps">
  <option timestep="0.001" integrator="RK4" gravity="{_vec(p.gravity)}"/>
  <worldbody>
    <body name="platform" pos="{_vec(P)}">
      <joint name="center" type="ball"/>
      <inertial pos="{_vec(p.com_offset)}" mass="{p.platform_mass}" diaginertia="{_vec(inertia)}"/>
    </body>{''.join(legs)}
  </worldbody>
  <equality>{''.join(eq)}</equality>
  <actuator>{''.join(act)}</actuator>
</mujoco>"""


def pus_xml(robot) -> str:
    p = robot.params
    home = np.asarray(robot.home_pose)
    d_home = robot.inverse_kinematics(home)
    sliders, eq, act = [], [], []
    for i, (a, b, d) in enumerate(zip(robot.base_joints, robot.platform_joints, d_home)):
        s = a + d * np.array([0.0, 0.0, 1.0])
        tip = home[:3] + b
        rod = tip - s
        sliders.append(f"""
    <body name="slider{i}" pos="{_vec(s)}">
      <joint name="slide{i}" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="rod{i}" quat="{_z_to(rod)}">
        <joint name="u{i}" type="ball"/>
        <inertial pos="0 0 {np.linalg.norm(rod) / 2:.6g}" mass="0.01" diaginertia="1e-5 1e-5 1e-7"/>
      </body>
    </body>""")
        eq.append(f'<connect body1="rod{i}" body2="platform" anchor="0 0 {np.linalg.norm(rod):.6g}"/>')
        act.append(f'<motor joint="slide{i}" ctrlrange="{-p.force_limit} {p.force_limit}" ctrllimited="true"/>')
    inertia = np.diag(np.asarray(p.platform_inertia))
    return f"""<mujoco model="6pus">
  <option timestep="0.001" integrator="RK4" gravity="{_vec(p.gravity)}"/>
  <worldbody>
    <body name="platform" pos="{_vec(home[:3])}">
      <freejoint/>
      <inertial pos="{_vec(p.com_offset)}" mass="{p.platform_mass}" diaginertia="{_vec(inertia)}"/>
    </body>{''.join(sliders)}
  </worldbody>
  <equality>{''.join(eq)}</equality>
  <actuator>{''.join(act)}</actuator>
</mujoco>"""


def mujoco_rtf(model_xml: str, q_ref: np.ndarray, kp: float, kd: float, dist_amp: float) -> float:
    """RTF of a Python loop: PD on the actuator lengths, a 5 Hz force on every actuator, mj_step."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(model_xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    q0 = data.actuator_length.copy()
    target = q0 + (q_ref - q_ref[0])
    n = q_ref.shape[0]
    log = np.empty((n, q0.size))
    started = time.perf_counter()
    for k in range(n):
        t = k * 1e-3
        data.ctrl[:] = kp * (target[k] - data.actuator_length) - kd * data.actuator_velocity \
            + dist_amp * np.sin(2 * np.pi * 5.0 * t)
        mujoco.mj_step(model, data)
        log[k] = data.actuator_length
    wall = time.perf_counter() - started
    if not np.all(np.isfinite(log)):
        raise RuntimeError("the MuJoCo model diverged")
    return n * 1e-3 / wall


def rtf_table(repeats: int, duration: float) -> None:
    print(f"\n1. Real-time factor at 1 kHz with RK4, {duration:g} s of tracking_scaled + floor_5hz, "
          f"median of {repeats}, interleaved")
    print(f"{'robot':6} {'ctrl':5} {'ours':>8} {'MuJoCo':>8} {'ratio':>7} {'us/step':>8} {'10x needs':>10}")
    for robot_name, xml_of, kp, kd in (("3sps", wrist_xml, 4000.0, 200.0), ("6pus", pus_xml, 20000.0, 800.0)):
        exps = {c: build(compose([f"robot={robot_name}", f"ctrl={c}", "task=tracking_scaled", "disturbance=floor_5hz",
                                  f"task.duration={duration}"])) for c in CONTROLLERS}
        robot = exps["pid"].robot
        x_ref = exps["pid"].reference.evaluate(np.arange(int(round(duration * 1000))) * 1e-3)[0]
        x_ref = x_ref + np.where([n in ("x", "y", "z") for n in robot.pose_names], robot.home_pose, 0.0)
        q_ref = robot.inverse_kinematics(x_ref)
        xml = xml_of(robot)
        ours = {c: [] for c in CONTROLLERS}
        theirs = []
        from lt.sim.simulate import simulate

        for c, e in exps.items():   # compile and warm up
            simulate(e.robot, e.controller, e.reference, e.disturbance, e.settings)
        mujoco_rtf(xml, q_ref[:50], kp, kd, 0.1)
        for _ in range(repeats):
            theirs.append(mujoco_rtf(xml, q_ref, kp, kd, 0.1))
            for c, e in exps.items():
                ours[c].append(simulate(e.robot, e.controller, e.reference, e.disturbance, e.settings).real_time_factor)
        mj = statistics.median(theirs)
        for c in CONTROLLERS:
            r = statistics.median(ours[c])
            # At 1 kHz a real-time factor r is 1000 / r us per step; 10x MuJoCo's rate is 100 / mj.
            print(f"{robot_name:6} {c:5} {r:8.0f} {mj:8.0f} {r / mj:7.2f} {1000 / r:8.2f} {100 / mj:10.2f}")


# -- one step, by part -------------------------------------------------------------------
@njit(cache=True)
def _fk_part(n, plant, m, x, xd, tol, max_iter):
    acc = 0.0
    xm = x.copy()
    qm, Jm = kernels.system(plant, xm, np.zeros(m))
    for k in range(n):
        xk = x + 1e-7 * (k % 5)
        q, J = kernels.system(plant, xk, np.zeros(m))
        xm, it, _, st, Jm, qm = kernels.measure(plant, q, xm, qm, Jm, tol, max_iter)
        xdm = solve_small(Jm, mv(J, xd))[0]
        acc += xdm[0]
    return acc


@njit(cache=True)
def _controller_part(n, t0, ctrl, model, state, x, xd, xr, J):
    z = np.zeros(x.shape[0])
    acc = 0.0
    for k in range(n):
        # Every call is a new sample instant (t runs on across calls), so the law runs each time.
        controller_step(ctrl, model, state, t0 + k * ctrl.sample_time, x + 1e-7 * (k % 5), xd, xr, z, z, J, z)
        acc += state.tau[0]
    return acc


@njit(cache=True)
def _plant_part(n, plant, x, xd, tau, dist):
    work = rk4_work(x.shape[0], tau.shape[0])
    x2, xd2 = x.copy(), xd.copy()
    acc = 0.0
    for k in range(n):
        for i in range(x.shape[0]):
            x2[i] = x[i] + 1e-7 * (k % 5)
            xd2[i] = xd[i]
        rk4_step(plant, x2, xd2, tau, k * 1e-3, 1e-3, dist, work)
        acc += x2[0]
    return acc


@njit(cache=True)
def _disturbance_part(n, amplitude, frequency, phase, weights):
    acc = np.zeros(weights.shape[0])
    for k in range(n):
        for stage in range(4):
            s = amplitude * np.sin(2.0 * np.pi * frequency * (k * 1e-3 + stage * 5e-4) + phase)
            acc += s * weights
    return acc[0]


@njit(cache=True)
def _limits_part(n, limits, x):
    acc = 0
    for k in range(n):
        xk = x + 1e-7 * (k % 5)
        acc += kernels.first_limit(limits, xk, xk)[0]
    return acc


@njit(cache=True)
def _storage_part(n, d, m):
    X = np.full((n, d), np.nan)
    XD = np.full((n, d), np.nan)
    XM = np.full((n, d), np.nan)
    XDM = np.full((n, d), np.nan)
    U = np.full((n, d), np.nan)
    TAU = np.full((n, m), np.nan)
    Q = np.full((n, m), np.nan)
    CL = np.zeros(n, dtype=np.bool_)
    CO = np.full(n, np.nan)
    IT = np.zeros(n, dtype=np.int64)
    v = np.ones(d)
    w = np.ones(m)
    for k in range(n):
        X[k] = v
        XD[k] = v
        XM[k] = v
        XDM[k] = v
        U[k] = v
        TAU[k] = w
        Q[k] = w
        CL[k] = True
        CO[k] = 1.0
        IT[k] = 3
    return X[n - 1, 0] + TAU[n - 1, 0] + IT[n - 1]


def _per_call_us(fn, n: int, repeats: int) -> float:
    fn(10)
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn(n)
        times.append(time.perf_counter() - started)
    return 1e6 * statistics.median(times) / n


def breakdown_table(repeats: int, duration: float) -> None:
    print(f"\n2. One controller step by part, us per step (median of {repeats}; parts timed in compiled loops)")
    print(f"{'robot':6} {'ctrl':5} {'FK':>6} {'ctrl':>6} {'dyn x4':>7} {'dist':>6} {'limits':>6} {'store':>6} "
          f"{'sum':>7} {'loop':>7} {'no law':>7}")
    n = 20000
    from lt.sim.simulate import simulate

    for robot_name in ("3sps", "6pus"):
        for c in CONTROLLERS:
            e = build(compose([f"robot={robot_name}", f"ctrl={c}", "task=tracking_scaled", "disturbance=floor_5hz",
                               f"task.duration={duration}"]))
            r, ctrl = e.robot, e.controller
            x = np.asarray(r.home_pose, float) + 0.01
            xd = np.full(r.n_dof, 0.05)
            dist = disturbance_record(r, e.disturbance)
            m = len(r.actuator_names)
            tau = np.full(m, 1.0)
            J = r.jacobian(x)
            fk = _per_call_us(lambda k: _fk_part(k, r.model, m, x, xd, 1e-10, 20), n, repeats)
            ctrl.reset()
            clock = [0.0]

            def law_calls(k):
                _controller_part(k, clock[0], ctrl.record, ctrl.robot.model, ctrl.state, x, xd, x + 0.01, J)
                clock[0] += k * ctrl.sample_time

            law = _per_call_us(law_calls, n, repeats)
            quiet = dist._replace(amplitude=0.0)
            plant = _per_call_us(lambda k: _plant_part(k, r.model, x, xd, tau, quiet), n, repeats)
            disturb = _per_call_us(lambda k: _disturbance_part(k, dist.amplitude, dist.frequency_hz, dist.phase,
                                                               np.asarray(dist.weights, float)), n, repeats)
            limits = _per_call_us(lambda k: _limits_part(k, r.limits, x), n, repeats)
            store = _per_call_us(lambda k: _storage_part(k, r.n_dof, len(r.actuator_names)), n, repeats)
            simulate(r, ctrl, e.reference, e.disturbance, e.settings)
            runs = [simulate(r, ctrl, e.reference, e.disturbance, e.settings) for _ in range(repeats)]
            # A run that stops at a limit simulates fewer steps: the cost is per simulated step.
            whole = 1e6 * statistics.median(run.wall_time_s / max(round(run.stop_time / ctrl.sample_time), 1)
                                            for run in runs)
            total = fk + law + plant + disturb + limits + store
            print(f"{robot_name:6} {c:5} {fk:6.2f} {law:6.2f} {plant:7.2f} {disturb:6.2f} {limits:6.2f} {store:6.2f} "
                  f"{total:7.2f} {whole:7.2f} {total - law:7.2f}")


def throughput_table(draws_per_cell: int) -> None:
    from lt.robust.batch import RobustnessSettings, simulate_draw

    print(f"\n3. Robustness throughput: {draws_per_cell} draws x 2 robots x 5 tuned controllers of experiment=robustness "
          "(10 s of the lock task, realistic encoders), one process (set-up once per cell, as in a batch job)")
    total_draws, total_wall, setup = 0, 0.0, 0.0
    for robot_name in ("3sps", "6pus"):
        for c in CONTROLLERS:
            started = time.perf_counter()
            cfg = compose(["experiment=robustness", f"robot={robot_name}", f"ctrl={c}_tuned", "hydra.mode=RUN"])
            e = build(cfg)
            from omegaconf import OmegaConf

            settings = RobustnessSettings.from_config(OmegaConf.to_container(cfg.robustness, resolve=True), 0)
            simulate_draw(e, settings, 0)   # warm-up (compiled code loaded)
            setup += time.perf_counter() - started
            started = time.perf_counter()
            for i in range(1, draws_per_cell + 1):
                simulate_draw(e, settings, i)
            total_wall += time.perf_counter() - started
            total_draws += draws_per_cell
    rate = total_draws / total_wall
    ceilings = [parallel_ceiling() for _ in range(3)]
    measured = statistics.median(one / two for one, two in ceilings)
    print(f"draws: {total_draws}, wall {total_wall:.1f} s, {rate:.2f} draws/s per core "
          f"({1 / rate:.3f} s per draw; set-up {setup / 10:.2f} s per cell, paid once per cell and worker)")
    for speedup, what in ((2.0, "two free cores"), (measured, "this machine's 2-process ceiling, measured now")):
        print(f"10,000 draws on 2 cores at a {speedup:.2f}x 2-worker speed-up ({what}): "
              f"{10000 / (rate * speedup) / 60:.1f} min")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated s per timed run")
    parser.add_argument("--study-draws", type=int, default=2, help="draws per robot x controller for table 3")
    parser.add_argument("--tables", default="123", help="which tables to print, e.g. 2 or 13")
    args = parser.parse_args()
    for name in ("repeats", "study_draws"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    if not args.duration > 0:
        parser.error(f"--duration must be positive, got {args.duration}")
    if not set(args.tables) <= set("123") or not args.tables:
        parser.error(f"--tables takes digits among 1, 2 and 3, got {args.tables!r}")
    print(machine())
    if "1" in args.tables:
        rtf_table(args.repeats, args.duration)
    if "2" in args.tables:
        breakdown_table(args.repeats, args.duration)
    if "3" in args.tables:
        throughput_table(args.study_draws)


if __name__ == "__main__":
    main()
