# pid_tuned: written by lt-tune: differential evolution, seed 0, 120 simulations per robot, population 12, on task 'tuning' with disturbance 'floor_5hz', sensing 'realistic', mismatch 'default'.
# Objective (lt/control/search.py) on the tuning task: 3sps: hand 4.682 mm -> tuned 1.009 mm; 6pus: hand 4.259 mm -> tuned 0.8303 mm.
defaults:
  - pid
  - _self_
name: pid_tuned
gains:
  3sps: {"kp": [83.326, 79.1628, 140.348], "ki": [4.31086, 4.09548, 7.2609], "kd": [1.07737, 1.02354, 1.81463], "derivative_filter_s": 0.00795775}
  6pus: {"kp": [23636.6, 23636.6, 23636.6, 106.248, 66.1311, 58.2327], "ki": [251798.0, 251798.0, 251798.0, 1131.85, 704.488, 620.348], "kd": [353.27, 353.27, 353.27, 1.58797, 0.988389, 0.87034], "derivative_filter_s": 0.00795775}
