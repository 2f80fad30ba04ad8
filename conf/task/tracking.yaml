# Tracking (paper section 2): omega = 0.01, phi follows the SMR on the welding arm
# (conf/arm/welding.yaml) through the pointing geometry of lt.tasks.pointing, about
# 0.5 sin(2 pi 0.5 t); psi = 3 sat(t) as printed (psi_source: ramp) or psi from the
# geometry so that the beam lands on the SMR (psi_source: pointing).
#
# Placement: the world frame is the arm's base frame (z up). The tracker centre sits
# 1.0 m from the SMR's mean position (1.2, 0, 0.8) along the direction the beam has at
# (omega, phi, psi) = (0, 0, 3): (cos 3, sin 3, 0) = (-0.990, 0.141, 0). So the pointing
# solution has psi near the paper's 3 rad, and the SMR's +-0.5 m vertical sine at 1 m
# gives phi within about +-0.47 rad. The base yaw sweep moves psi by about +-0.12 rad.
# For a 6-PUS, tracker_origin is the beam origin at the home pose.
#
# As printed it is infeasible (lt.tasks.feasibility, measured): for the 3sps the
# singularity check fails at t = 0 (phi = psi = 0 is its home singularity) and
# joint_cones from 0.34 s; for 3sps_offset60 joint_cones from 0.20 s; for the 6pus
# euler_limits from 0.10 s (psi passes 0.3 rad). tracking_scaled.yaml is feasible.
name: tracking
duration: 20.0            # s
dt: 0.001                 # s
omega: 0.01               # rad
phi_scale: 1.0            # factor on the geometric phi (1: the beam follows the SMR)
psi_amplitude: 3.0        # rad, with psi_source: ramp
ramp_time: 1.0            # s
psi_source: ramp          # ramp | pointing
tracker_origin: [2.190, -0.141, 0.800]   # m
beam_axis: [1.0, 0.0, 0.0]               # platform frame; e_x (e_z would ignore psi)
branch_hint: [0.01, 0.0, 3.0]            # rad: the pointing branch nearest to this
scaled: false
scaled_phi_scale: 0.5     # used when scaled: true (tracking_scaled.yaml explains it)
scaled_psi_amplitude: 0.25 # rad, used when scaled: true
allow_singular_start: false  # feasibility: tolerate starting on a singularity
