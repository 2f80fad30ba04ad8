# Regulation (paper section 2): omega = 0.01, phi = 1(t), psi = 3 sat(t), t >= 0.
# 1(t) is the right-continuous unit step; its xdot_d and xddot_d are 0 (no impulse), so
# the controller sees only the jump in x_d. sat(t) is the unit ramp clipped at 1 over
# ramp_time: psi reaches psi_amplitude at 1 s, then xdot_d drops from 3 rad/s to 0.
# As printed it is infeasible for every robot we model (lt.tasks.feasibility, measured):
#   3sps:          joint_cones fails at t = 0 (the 1 rad phi step), the singular band at
#                  0.075 s, collisions from 0.81 s;
#   3sps_offset60: joint_cones at t = 0, collisions from 0.47 s;
#   6pus:          joint_cones, euler_limits and singularity_distance at t = 0.
# `scaled: true` swaps in the scaled_* values; regulation_scaled.yaml explains them.
name: regulation
duration: 20.0            # s
dt: 0.001                 # reference grid, s (the simulator samples it at its own rate)
omega: 0.01               # held roll, rad (keeps omega away from the singular omega = 0 locus)
phi_scale: 1.0            # phi step height, rad (paper: 1)
psi_amplitude: 3.0        # psi plateau, rad (paper: 3)
ramp_time: 1.0            # s to reach the plateau
scaled: false
scaled_phi_scale: 0.25    # rad, used when scaled: true
scaled_psi_amplitude: 0.25 # rad, used when scaled: true
allow_singular_start: false  # feasibility: tolerate starting on a singularity (see regulation_scaled)
