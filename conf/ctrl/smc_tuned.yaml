# smc_tuned: written by lt-tune: differential evolution, seed 0, 120 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 1860 mm -> tuned 0.9678 mm; 6pus: hand 1843 mm -> tuned 0.2631 mm.
defaults:
  - smc
  - _self_
name: smc_tuned
gains:
  3sps: {"lam": 30.7762, "k": 25.5876, "boundary_layer": 0.0932662}
  6pus: {"lam": 36.1492, "k": 27.1517, "boundary_layer": 0.0863505}
