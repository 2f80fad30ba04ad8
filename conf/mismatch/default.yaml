# The controller's model of the robot (lt.robots.mismatch): the nominal preset with
# identification errors, drawn from the run's seed. The plant keeps the nominal values.
name: default
# Mass properties identified from CAD and a weighing, or by a dynamic identification
# experiment, typically come within a few percent on masses and about ten percent on
# inertias and leg inertias, and within a few millimetres on the centre of mass.
mass_rel_std: 0.05          # of log(m' / m): 5 % (1 sigma) on the platform mass
inertia_rel_std: 0.10       # 10 % on each principal inertia of the platform
com_std: 0.002              # m, per component of the centre of mass
leg_inertia_rel_std: 0.10   # 10 % on each leg's inertia (6-PUS: the slider mass)
# Joint positions after a kinematic calibration of a small parallel mechanism: residuals
# of some tens of micrometres. Applied to radii, heights, rod lengths and, as an arc
# length, to the joint angles.
geometry_std: 20.0e-6       # m
