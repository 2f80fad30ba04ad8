# lt-run's default launcher: Hydra's joblib launcher on 2 workers. Its settings live here,
# not in config.yaml, so that another launcher (hydra/launcher=submitit_slurm) composes
# without joblib's keys.
defaults:
  - joblib
n_jobs: 2
verbose: 0
