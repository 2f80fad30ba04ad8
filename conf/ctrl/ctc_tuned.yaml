# ctc_tuned: written by lt-tune: differential evolution, seed 0, 240 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 18.07 mm -> tuned 0.9208 mm; 6pus: hand 9.131 mm -> tuned 0.3713 mm.
defaults:
  - ctc
  - _self_
name: ctc_tuned
gains:
  3sps: {"kp": [12941.4, 12941.4, 12941.4], "kd": [84.7914, 84.7914, 84.7914]}
  6pus: {"kp": [14574.0, 14574.0, 14574.0, 14574.0, 14574.0, 14574.0], "kd": [109.45, 109.45, 109.45, 109.45, 109.45, 109.45]}
