# fsmc_tuned: written by lt-tune: differential evolution, seed 0, 240 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 1836 mm -> tuned 0.7711 mm; 6pus: hand 1820 mm -> tuned 0.223 mm.
defaults:
  - fsmc
  - _self_
name: fsmc_tuned
gains:
  3sps: {"lam": 31.6125, "k": 0.116516, "ks": [12.9414, 12.9414, 4.31379], "kw": [28.1274, 28.1274, 28.1274]}
  6pus: {"lam": 43.6002, "k": 16.52, "ks": [7.50543, 7.50543, 7.50543, 0.375272, 0.375272, 0.125091], "kw": [0.123942, 0.123942, 0.123942, 0.123942, 0.123942, 0.123942]}
