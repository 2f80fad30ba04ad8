# fsmc_tuned: written by lt-tune: differential evolution, seed 0, 120 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 1836 mm -> tuned 0.8242 mm; 6pus: hand 1820 mm -> tuned 0.2918 mm.
defaults:
  - fsmc
  - _self_
name: fsmc_tuned
gains:
  3sps: {"lam": 30.6111, "k": 5.26895, "ks": [7.50255, 7.50255, 2.50085], "kw": [37.3334, 37.3334, 37.3334]}
  6pus: {"lam": 25.8953, "k": 18.6209, "ks": [49.6854, 49.6854, 49.6854, 2.48427, 2.48427, 0.828091], "kw": [0.143008, 0.143008, 0.143008, 0.143008, 0.143008, 0.143008]}
