# ctc_tuned: written by lt-tune: differential evolution, seed 0, 120 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 18.07 mm -> tuned 0.9263 mm; 6pus: hand 9.131 mm -> tuned 0.3724 mm.
defaults:
  - ctc
  - _self_
name: ctc_tuned
gains:
  3sps: {"kp": [13707.5, 13707.5, 13707.5], "kd": [119.677, 119.677, 119.677]}
  6pus: {"kp": [15126.7, 15126.7, 15126.7, 15126.7, 15126.7, 15126.7], "kd": [119.703, 119.703, 119.703, 119.703, 119.703, 119.703]}
