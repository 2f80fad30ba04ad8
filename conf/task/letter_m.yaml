# 6-PUS extra task (paper section 6.4.1): a letter M path in the x-y plane at home + 5 cm.
# Consecutive waypoints are joined by minimum-jerk segments (velocity and acceleration
# zero at every waypoint, so both are continuous). With repeat: true the closing segment
# (the M's baseline) leads back to the first waypoint and the M is drawn again: 5
# segments of 2 s, two Ms in 20 s. Every waypoint must lie in the extent box.
name: letter_m
duration: 20.0            # s
dt: 0.001                 # s
segment_duration: 2.0     # s per segment
repeat: true
waypoints:                # m, relative to home
  - [-0.03, -0.03, 0.05]  # bottom left
  - [-0.03,  0.03, 0.05]  # top left
  - [ 0.00,  0.00, 0.05]  # middle
  - [ 0.03,  0.03, 0.05]  # top right
  - [ 0.03, -0.03, 0.05]  # bottom right
extent_low: [-0.05, -0.05, 0.0]   # m: the table/extent box the path must stay in
extent_high: [0.05, 0.05, 0.10]   # m
orientation: [0.0, 0.0, 0.0]      # rad
