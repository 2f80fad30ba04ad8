# @package _global_
# The tracker verdict (issue 14): both robots x every controller on the lock task, the
# beam following the SMR on the welding arm with the floor vibration on; each job writes
# <results_dir>/verdict/<robot>_<ctrl>.parquet (lt/tracker/verdict.py).
#   lt-run experiment=tracker
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid,smc,fpd,fsmc,ctc
verdict: true
results_dir: results/tracker
defaults:
  - override /task: tracker_lock
  - override /disturbance: floor_5hz
