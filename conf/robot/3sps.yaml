# The 3-SPS-1S laser-tracker wrist (paper section 3, Fig. 2). The paper gives no numbers;
# these are plausible values for a bench-top wrist, chosen so that:
#  - the base joints A_i and the platform joints B_i sit at the same angles, which
#    reproduces the paper's singular locus (det J = 0 at phi = psi = 0 for every omega);
#  - the leg stroke covers every orientation the joints allow: with these radii a leg's
#    length stays within |P - A| -+ r_p = 0.320 -+ 0.100 m, inside [d_min, d_max].
kind: 3sps
name: 3sps
r_b: 0.20                 # base joint circle radius, m
r_p: 0.10                 # platform joint circle radius, m
h: 0.25                   # height of the central spherical joint P, m
base_angles_deg: [90.0, 210.0, 330.0]
platform_angles_deg: [90.0, 210.0, 330.0]
d_min: 0.20               # shortest leg (fully retracted), m
d_max: 0.44               # longest leg, m (0.24 m stroke)
leg_diameter: 0.02        # legs collide when their axes come closer than this, m
central_leg_diameter: 0.03
base_cone_deg: 55.0       # spherical-joint cone half-angles
platform_cone_deg: 55.0
center_cone_deg: 70.0
# Euler-angle limits, rad: psi spans a full turn; |phi| stops short of the
# representation singularity at pi/2.
euler_lower: [-1.5, -1.4, -3.141592653589793]
euler_upper: [1.5, 1.4, 3.141592653589793]
max_condition: 100.0      # cond(J_w) bound: the distance-from-singularity check
# Platform plus laser unit (about 2.5 kg, a 0.24 m disc with a tracker head on it),
# inertia about P in the platform frame, kg m^2.
platform_inertia: [[0.012, 0.0, 0.0], [0.0, 0.012, 0.0], [0.0, 0.0, 0.020]]
platform_mass: 2.5        # kg; only matters through com_offset
com_offset: [0.0, 0.0, 0.0]   # platform centre of mass from P, platform frame, m (balanced head)
gravity: [0.0, 0.0, -9.81]    # m/s^2, base frame
# Leg inertia about its base joint, kg m^2: a 0.5 kg leg of 0.3 m, m L^2 / 3.
leg_inertia: [0.015, 0.015, 0.015]
force_limit: 200.0        # N per actuator
dynamics: lagrange        # lagrange (energy-consistent) or paper (Eq. 3 as printed)
# Where the wrist rests and every simulation starts: roll held at the paper's 0.01 rad and
# psi 0.1 rad off the singular locus phi = psi = 0 (cond J_w = 8.9 here; 0 is singular).
home_pose: [0.01, 0.0, 0.1]
