# No mismatch, for checks: the controller's model is the plant itself.
name: none
mass_rel_std: 0.0
inertia_rel_std: 0.0
com_std: 0.0
leg_inertia_rel_std: 0.0
geometry_std: 0.0
