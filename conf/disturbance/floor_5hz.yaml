# Floor vibration from other machines (paper section 2): p(t) = 0.1 sin(2 pi 5 t), ten
# times the arm's reference frequency. It is added to the generalised force on every
# controlled axis of the plant (u + p, in N m for Euler angles and joints, N for
# positions), scaled per axis by weights (default_weight for an axis not listed).
# No controller sees p(t) by default.
name: floor_5hz
kind: sinusoid
amplitude: 0.1            # N m (or N)
frequency: 5.0            # Hz
phase: 0.0                # rad
default_weight: 1.0
weights: {}               # e.g. {omega: 1.0, phi: 1.0, psi: 1.0}
injection: generalised_force   # generalised_force | actuator_force
