# The serial welding arm carrying the SMR (paper section 2): a base yaw sweeping from side
# to side (kinematic, prescribed) and a planar two-link arm with rigid-body dynamics
# M(q) qdd + C(q, qd) qd + g(q) = tau, in the standard two-link benchmark
# parametrisation p = [2.9, 0.76, 0.87, 3.04, 0.87] with g = 9.8 m/s^2
# (M = [[p1 + p2 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]], g = [p4 g c1 + p5 g c12, p5 g c12]);
# M > 0 and Mdot - 2C skew are checked in tests/test_tasks.py.
# Link lengths are ours: p3 / p5 = l1, so l1 = 1.0 m; l2 = 0.8 m is a plausible forearm.
# r(t) = amplitude sin(2 pi frequency t) is read as the end effector's height above the
# shoulder (reading: height) at a fixed reach, the paper's "up-down sinusoid motion for
# its end effector"; reading: shoulder uses it as the shoulder angle instead.
name: welding
p: [2.9, 0.76, 0.87, 3.04, 0.87]   # kg m^2 (p1..p3), kg m (p4, p5)
gravity: 9.8              # m/s^2
link_lengths: [1.0, 0.8]  # m
shoulder_height: 0.8      # shoulder above the arm base, m
yaw_amplitude: 0.1        # base yaw sweep, rad
yaw_frequency: 0.1        # Hz
yaw_offset: 0.0           # rad
reading: height           # height | shoulder
amplitude: 0.5            # r(t) amplitude: m (height) or rad (shoulder)
frequency: 0.5            # Hz
reach: 1.2                # m, horizontal reach from the shoulder (height reading)
height: 0.0               # m, mean wrist height above the shoulder (height reading)
elbow: up                 # inverse-kinematics branch
joint_mean: [0.3, -0.6]   # rad (shoulder reading)
dt: 0.001                 # RK4 step and controller period, s (zero-order hold)
initial_joint_error: [0.0, 0.0]   # q(0) - q_d(0), rad
kp: 100.0                 # demo computed-torque gains (tests/demos only), 1/s^2
kd: 20.0                  # 1/s
# Joint drive limit, N m: about twice the largest torque the reference needs (46 N m at
# the shoulder, mostly gravity), leaving room for the reaching term and the floor.
force_limit: 100.0
# The arm's controller: the paper's F-SMC (Eq. 20) from lt.control, the code that drives
# the parallel robots, on the plant lt.tasks.serial_arm.ArmPlant (kind "arm", J = I, so
# tau = u). Gains by a simple rule, read in the mass-weighted form, where each joint
# obeys sdot = -k sat(s / Phi) - w with s = ed + lam e:
#   lam = 10 1/s: the sliding surface's time constant 1 / lam = 0.1 s, a twentieth of
#     the reference's 2 s period, so the error dies out well within a period;
#   k = 5 rad/s^2 and boundary_layer Phi = 0.05 rad/s: inside the layer s decays at
#     k / Phi = 100 1/s, ten times faster than e on the surface (the two loops separate),
#     and 100 1/s is far below the 1 kHz sample rate; k is large next to the floor
#     torque seen as an acceleration, |M^-1 p| <= 0.1 N m / 0.56 kg m^2 = 0.18 rad/s^2;
#   ks = 1 / Phi = 20 s/rad: the fuzzy input saturates where sat(s / Phi) does;
#   kw = k / 2 = 2.5 rad/s^2: the fuzzy term adds up to half the reaching gain.
# The rule base is the 3-SPS-1S one (NB -> PB ... PB -> NB, the paper's Eq. 20 rules).
# Measured: with the floor disturbance, the joint error after 2 s has an RMS of about
# 2e-5 rad (tests/test_tasks.py bounds it by 1e-4 rad).
controller:
  scheme: fsmc
  rate_hz: 1000.0
  model_mismatch: 1.0
  max_condition: 1.0e4
  rules:
    arm: fsmc_3sps
  gains:
    default: {reaching: mass_weighted, paper_disturbance_term: false}
    arm: {lam: 10.0, k: 5.0, boundary_layer: 0.05, ks: 20.0, kw: 2.5}
drift:                    # decalibration: the true SMR uses these, the controller does not
  joint_offsets: [0.0, 0.0, 0.0]    # (yaw, q1, q2), rad
  link_length_errors: [0.0, 0.0]    # m
