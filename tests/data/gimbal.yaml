# The test-only pan-tilt gimbal (tests/gimbal.py): a camera-sized head on two differential motors.
kind: gimbal
pan_inertia: 0.02         # kg m^2, the pan stage
head_inertia: [0.004, 0.009]  # kg m^2, the head about the vertical, level and pointing up
tilt_inertia: 0.01        # kg m^2, the head about its tilt axis
head_mass: 1.2            # kg
com_distance: 0.03        # m, centre of mass along the pointing axis
gravity: [0.0, 0.0, -9.81]
force_limit: 5.0          # N m per motor
tilt_limit: 1.2           # rad
home_pose: [0.0, 0.2]     # (pan, tilt), rad
