# @package _global_
# Monte Carlo robustness study: both robots x the five controllers on the scaled tracking
# task (10 s) under the floor vibration, 1000 uncertain worlds each (conf/robustness/default.yaml),
# in batches of 50: one job per batch, one Parquet file per batch under
# results/robustness/robustness/<robot>_<ctrl>/. A restarted study redoes only the
# batches that are missing or unreadable.
#   lt-run experiment=robustness
#   lt-run experiment=robustness hydra/launcher=submitit_slurm     (README: Running on a cluster)
# Changing robustness.draws or batch_size changes the number of batches: set the swept
# range to match, e.g. robustness.draws=100 robustness.batch_size=25 'robustness.batch=range(0,4)'.
defaults:
  - /robustness: default
  - override /task: tracking_scaled
  - override /disturbance: floor_5hz
  - _self_
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid,smc,fpd,fsmc,ctc
      robustness.batch: range(0,20)
results_dir: results/robustness
task:
  duration: 10.0
