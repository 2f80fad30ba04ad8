# fpd_tuned: written by lt-tune: differential evolution, seed 0, 120 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 4.449 mm -> tuned 0.7662 mm; 6pus: hand 36.36 mm -> tuned 0.4523 mm.
defaults:
  - fpd
  - _self_
name: fpd_tuned
gains:
  3sps: {"ke": [78.9121, 78.9121, 26.304], "kde": [1.53271, 1.53271, 0.510904], "ku": [1.15236, 1.09479, 5.82288]}
  6pus: {"ke": [1330.49, 1330.49, 469.988, 66.5245, 66.5245, 22.1748], "kde": [8.06139, 8.06139, 2.84763, 0.403069, 0.403069, 0.134356], "ku": [50.934, 50.934, 144.189, 4.57902, 2.85008, 7.52906]}
