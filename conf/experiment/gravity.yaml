# @package _global_
# Gravity treated alike for every scheme (lt/control/gravity.py): both robots x the five controllers
# under gravity=model (each law as written), feedforward (the same static force that
# holds the reference pose, for every scheme) and none, on the scaled tracking task and
# the 6-PUS circle, with the floor vibration. It writes into the paper grid's results
# directory; lt-report then adds the comparison (its "Gravity" section) and keeps the
# other sections on gravity=model. Runs that the paper grid already holds are done already.
#   lt-run experiment=gravity
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid,smc,fpd,fsmc,ctc
      task: tracking_scaled,circle
      disturbance: floor_5hz
      gravity: model,feedforward,none
results_dir: results/paper
