# How each run is integrated and measured (lt.sim.SimSettings).
plant_substeps: 1          # RK4 plant steps per controller sample (plant step = 1 ms at 1 kHz)
measurement: fk            # fk: the pose from the actuator lengths by forward kinematics; pose: the true pose
fk_tolerance: 1.0e-10      # m
fk_max_iterations: 20
angle_error_bound: 10.0    # rad: a larger |x_d - x| on any angle ends the run as diverged
position_error_bound: 0.5  # m
rate_bound: 1000.0         # rad/s or m/s
# A run whose reference or true pose reaches a physical limit (a spherical joint out of
# its cone, legs or rods colliding, an actuator at its end stop) stops there with status
# limit (lt/sim/limits.py). ignore: the limits are not checked.
limits: stop
