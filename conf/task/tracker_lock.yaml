# The laser tracker holding lock on the SMR (issue 14): the beam follows the SMR on the
# welding arm in both angles (psi_source: pointing, phi_scale 1), so the beam, not a
# scaled copy of it, must land on the reflector.
#
# Placement: the tracker centre stands 3.0 m from the SMR's mean position (1.2, 0, 0.8)
# along the direction the beam has at (omega, phi, psi) = (0.01, 0, 0.2):
# origin = (1.2, 0, 0.8) - 3.0 (cos 0.2, sin 0.2 cos 0.01, sin 0.2 sin 0.01). The SMR's
# +-0.5 m vertical sine at 3 m then asks phi for about +-0.165 rad and the base yaw sweep
# moves psi by about +-0.04 rad about 0.2 rad: inside the 6-PUS Euler limits (+-0.3 rad)
# and away from the 3-SPS-1S singular locus phi = psi = 0. The line of sight passes
# 0.25 m beside the arm's shoulder. The robot starts at its home pose, so the first
# second is the acquisition (time_to_lock_s).
defaults:
  - tracking
  - _self_
name: tracker_lock
type: tracking             # the task this preset sets
duration: 20.0
psi_source: pointing
phi_scale: 1.0
tracker_origin: [-1.7402, -0.5960, 0.7940]   # m, arm base frame
branch_hint: [0.01, 0.0, 0.2]                # rad
allow_singular_start: false
