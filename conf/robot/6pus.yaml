# The 6-PUS platform (paper section 4, Figs. 4-7), triangular end effector: the paper's
# final design (section 4.3). The paper prints no dimensions. The geometry, stroke and
# mass properties below are those of a published 6-PUS design with vertical sliders;
# the numbers are from the issue that asked for this model. Limits marked "ours" are
# our choices, explained where they stand.
#
# Layout. The joints come in three pairs, centred at pair_centers_deg on the base and
# on the platform alike; limb 2k sits at centre_k - pair/2, limb 2k+1 at centre_k + pair/2.
# On the base the pairs are tight (27 deg), so the sliders stand in pairs at the corners
# of a triangle. On the platform the pairs are wide (86 deg): neighbouring joints of
# adjacent pairs end up 34 deg apart, so the platform joints cluster at the corners of a
# triangle turned 60 deg against the base one ("triangular"). Each rod leans sideways,
# which gives the platform a good lever against rotation about z.
kind: 6pus
name: 6pus
base_radius: 0.240                # slider zero points a_i on this circle at z = 0, m
base_pair_angle_deg: 26.99
platform_radius: 0.0821           # spherical joints b_i on this circle, platform frame, m
platform_pair_angle_deg: 86.02
pair_centers_deg: [90.0, 210.0, 330.0]
rod_length: 0.260                 # U to S, m
slider_axes: z                    # vertical sliders; x, y, z or unit vectors, one or six
# Slider below its platform joint on every limb (d = u.v - sqrt(...) in Eq. 10); kept
# along any motion, so the assembly mode is continuous from the home pose.
slider_branch: [-1, -1, -1, -1, -1, -1]
d_min: -0.005                     # slider stroke, m
d_max: 0.260
rod_diameter: 0.016               # ours: rods collide when their axes come closer, m
u_cone_deg: 45.0                  # ours: U and S joint cones about the rods' home directions
s_cone_deg: 45.0
# ours: orientation limits, rad; also the orientation box sample_workspace draws from.
euler_lower: [-0.3, -0.3, -0.3]
euler_upper: [0.3, 0.3, 0.3]
max_condition: 30.0               # ours: cond(J_q^-1 J_x') bound, the distance from singularity
# Platform with the laser unit: mass, inertia about the centre of mass (platform frame)
# and the centre of mass 18.28 mm above the platform plane.
platform_mass: 5.78               # kg
platform_inertia: [[2.405e-2, 0.0, 0.0], [0.0, 1.424e-2, 0.0], [0.0, 0.0, 1.424e-2]]   # kg m^2
com_offset: [0.0, 0.0, 0.01828]   # m, platform frame
gravity: [0.0, 0.0, -9.81]        # m/s^2, base frame
# Massless sliders, as in the paper's model; the published design's are 0.614 kg each.
slider_mass: 0.0                  # kg
force_limit: 300.0                # ours: N per slider
# Home: sliders at mid-stroke (d = 0.126 m) with the platform level.
home_pose: [0.0, 0.0, 0.32, 0.0, 0.0, 0.0]
