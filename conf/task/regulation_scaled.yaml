# Regulation with amplitudes that stay inside the workspace of every robot we model
# (3sps, 3sps_offset60, 6pus) along the whole reference: phi = 0.25 1(t), psi = 0.25 sat(t).
#
# Measured with lt.tasks.feasibility (omega = 0.01, the psi ramp 0 -> plateau at phi = step):
#   6pus:          the tightest. Its Euler limits are +-0.3 rad, so the step and the
#                  plateau must both stay below 0.3 rad (0.3 / 0.3 is still feasible,
#                  0.35 fails euler_limits); joint_cones would allow psi up to 0.63 rad.
#   3sps_offset60: at a 0.25 rad step, psi up to 0.76 rad (then joint_cones).
#   3sps:          at a 0.25 rad step, psi up to 1.8 rad (then joint_cones), but its
#                  singular band (cond(J_w) > 100) lies at psi < 0.005 rad for steps
#                  below about 0.45 rad and is crossed later in the ramp for larger ones
#                  (phi = 1: at psi = 0.23 rad). A small step therefore starts inside it
#                  (the first 0.04 s here) and leaves it at once, which
#                  allow_singular_start tolerates; a larger step would meet it mid-ramp.
# Chosen: 0.25 rad for both, a 0.05 rad margin to the 6-PUS limit (about 17 %).
defaults:
  - regulation
  - _self_
name: regulation_scaled
type: regulation             # the task this preset sets
scaled: true
scaled_phi_scale: 0.25      # phi step, rad
scaled_psi_amplitude: 0.25  # psi plateau, rad
allow_singular_start: true  # the 3sps starts in its singular band at psi = 0 (see above)
