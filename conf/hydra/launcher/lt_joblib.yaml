# lt-run's default launcher: Hydra's joblib launcher on 2 workers, with the sweep's context
# pickled once per launch instead of once per job (hydra_plugins/lt_launcher). Its settings
# live here, not in config.yaml, so that another launcher (hydra/launcher=submitit_slurm)
# composes without joblib's keys.
defaults:
  - joblib
_target_: hydra_plugins.lt_launcher.joblib_launcher.LtJoblibLauncher
n_jobs: 2
verbose: 0
