# @package _global_
# The same gravity treatment for every scheme, with and without it (lt/control/gravity.py):
# gravity=model leaves each law as written (the model-based laws cancel gravity through
# their model, PID and F-PD carry none), gravity=feedforward gives every scheme the static
# force that holds the reference pose. Both robots, every scheme, the in-workspace tasks
# under the floor vibration.
#   lt-run experiment=gravity
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid,smc,fpd,fsmc,ctc
      task: regulation_scaled,tracking_scaled
      disturbance: floor_5hz
      gravity: model,feedforward
results_dir: results/gravity
