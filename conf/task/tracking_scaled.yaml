# Tracking with amplitudes that stay inside the workspace of every robot we model
# (3sps, 3sps_offset60, 6pus) along the whole reference: phi = 0.5 x the geometric phi
# (the SMR's +-0.47 rad becomes about +-0.235 rad), psi = 0.25 sat(t).
#
# Measured with lt.tasks.feasibility on the reference with the simulated arm:
#   6pus:          the tightest. Euler limits +-0.3 rad: a phi factor up to 0.6 and a
#                  psi plateau up to 0.3 rad stay feasible; 0.65 fails euler_limits.
#   3sps_offset60: feasible up to a phi factor of 0.6 with psi to 0.3 rad (0.65 with
#                  psi 0.3 fails joint_cones at 1.4 s).
#   3sps:          phi = psi = 0 at t = 0 is its home singularity: the singularity check
#                  fails for the first 0.035 s, then never again; allow_singular_start
#                  tolerates that start (it is still reported as singular_first_time = 0).
# Chosen: factor 0.5 and plateau 0.25 rad, a margin of about 0.05 rad to the 6-PUS
# Euler limits on both angles.
defaults:
  - tracking
  - _self_
name: tracking_scaled
type: tracking             # the task this preset sets
scaled: true
scaled_phi_scale: 0.5       # factor on the geometric phi
scaled_psi_amplitude: 0.25  # psi plateau, rad
allow_singular_start: true  # the 3sps starts on its singularity phi = psi = 0 (see above)
