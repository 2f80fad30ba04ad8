# pid_tuned: written by lt-tune: differential evolution, seed 0, 240 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 4.682 mm -> tuned 1.004 mm; 6pus: hand 4.259 mm -> tuned 0.7632 mm.
defaults:
  - pid
  - _self_
name: pid_tuned
gains:
  3sps: {"kp": [87.1614, 82.8066, 146.808], "ki": [10.3793, 9.86073, 17.4821], "kd": [0.9864, 0.937117, 1.66142], "derivative_filter_s": 0.00795775}
  6pus: {"kp": [27090.0, 27090.0, 27090.0, 121.771, 75.7931, 66.7407], "ki": [147731.0, 147731.0, 147731.0, 664.062, 413.327, 363.962], "kd": [310.891, 310.891, 310.891, 1.39747, 0.869819, 0.765932], "derivative_filter_s": 0.00795775}
