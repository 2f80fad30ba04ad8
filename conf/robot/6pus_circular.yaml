# The 6-PUS with its first, circular end effector (paper section 4.3): the six platform
# joints evenly spaced on the platform circle (pair angle 60 deg), the base unchanged.
# The rods lean less sideways than in the triangular design, so the platform resists
# rotation about z less well; the paper reports that the triangular shape behaved better.
defaults:
  - 6pus
  - _self_
name: 6pus_circular
platform_pair_angle_deg: 60.0
# Sliders at mid-stroke again (d = 0.128 m) with the platform level.
home_pose: [0.0, 0.0, 0.33, 0.0, 0.0, 0.0]
