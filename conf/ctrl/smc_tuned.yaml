# smc_tuned: written by lt-tune: differential evolution, seed 0, 240 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 1860 mm -> tuned 0.9493 mm; 6pus: hand 1843 mm -> tuned 0.2059 mm.
defaults:
  - smc
  - _self_
name: smc_tuned
gains:
  3sps: {"lam": 32.436, "k": 19.6324, "boundary_layer": 0.0701995}
  6pus: {"lam": 49.5799, "k": 14.4405, "boundary_layer": 0.0428823}
