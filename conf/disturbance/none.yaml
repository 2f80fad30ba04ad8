# No disturbance.
name: none
kind: none
injection: generalised_force
