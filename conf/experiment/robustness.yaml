# @package _global_
# Monte Carlo robustness study: both robots x the five controllers with the gains lt-tune
# found for each (conf/ctrl/<scheme>_tuned.yaml, as the tracker verdict uses) on 10 s of
# the lock task (the beam following the SMR on the welding arm) under the floor
# vibration, 1000 uncertain worlds each (conf/robustness/default.yaml), in batches of 100:
# one job per batch, one Parquet file per batch under
# results/robustness/robustness/<robot>_<ctrl>/. A restarted study redoes only the
# batches that are missing or unreadable.
#   lt-run experiment=robustness
#   lt-run experiment=robustness hydra/launcher=submitit_slurm     (README: Running on a cluster)
#   lt-run experiment=robustness ctrl=pid,smc,fpd,fsmc,ctc         the hand-tuned gains
# The swept batches are all of them, ceil(draws / batch_size), for any robustness.draws
# and robustness.batch_size; 'robustness.batch=range(0,4)' runs only those four.
defaults:
  - /robustness: default
  - override /task: tracker_lock
  - override /disturbance: floor_5hz
  # The draws are the model error: each plant is a drawn world, and the controller keeps
  # the nominal robot it was tuned for. A mismatch drawn on top would give every draw, the
  # nominal world's too, one more fixed model error that no draw records.
  - override /mismatch: none
  - _self_
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid_tuned,smc_tuned,fpd_tuned,fsmc_tuned,ctc_tuned
      robustness.batch: range(0,${lt.n_batches:${robustness.draws},${robustness.batch_size}})
results_dir: results/robustness
task:
  duration: 10.0
metrics:
  # The lock task's SMR stands 3.0 m from the tracker (conf/task/tracker_lock.yaml): the
  # miss is taken there, where the lock radius applies.
  beam_range_m: 3.0
