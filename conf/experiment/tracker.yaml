# @package _global_
# The tracker verdict (issue 14): both robots x every controller, with the gains lt-tune
# found for each (conf/ctrl/<scheme>_tuned.yaml), on the lock task, the beam following
# the SMR on the welding arm with the floor vibration on; each job writes
# <results_dir>/verdict/<robot>_<ctrl>.parquet (lt/tracker/verdict.py).
#   lt-run experiment=tracker
#   lt-run experiment=tracker ctrl=pid,smc,fpd,fsmc,ctc     the hand-tuned gains
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid_tuned,smc_tuned,fpd_tuned,fsmc_tuned,ctc_tuned
verdict: true
results_dir: results/tracker
defaults:
  - override /task: tracker_lock
  - override /disturbance: floor_5hz
