# fpd_tuned: written by lt-tune: differential evolution, seed 0, 240 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 4.449 mm -> tuned 0.7575 mm; 6pus: hand 36.36 mm -> tuned 0.3599 mm.
defaults:
  - fpd
  - _self_
name: fpd_tuned
gains:
  3sps: {"ke": [94.7465, 94.7465, 31.5821], "kde": [1.39776, 1.39776, 0.465919], "ku": [1.0114, 0.960867, 5.11059]}
  6pus: {"ke": [1998.42, 1998.42, 705.931, 99.9211, 99.9211, 33.307], "kde": [8.00931, 8.00931, 2.82924, 0.400464, 0.400464, 0.133488], "ku": [46.4467, 46.4467, 131.486, 4.17561, 2.59899, 6.86575]}
