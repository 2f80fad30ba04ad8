# lt-run: one closed-loop experiment per job (robot x controller x task x disturbance).
#   lt-run                                   the defaults below, one run
#   lt-run -m robot=3sps,6pus ctrl=pid,smc   a grid, on the joblib launcher
#   lt-run experiment=paper                  the paper's full grid
defaults:
  - lt_schema
  - robot: 3sps
  - ctrl: pid
  - task: regulation_scaled  # inside the workspace; the printed regulation leaves it at t = 0
  - disturbance: none
  - sim: default
  - sensing: realistic     # quantised, noisy encoders and an observer for the rates; ideal for checks
  - mismatch: default      # the controller's model differs from the plant; none for checks
  - arm: welding
  - tracker: default
  - _self_
  - optional experiment: null
  - override hydra/launcher: lt_joblib
  - override hydra/sweeper: covering

results_dir: results       # where runs/ and timeseries/ (Parquet) go
seed: 0                    # the sensor noise and the drawn model mismatch (part of the run's hash)
# How every scheme treats gravity (lt/control/gravity.py): model (each law as written:
# SMC, F-SMC and CTC through their model, PID and F-PD not at all), feedforward (every
# scheme gets u += g(x_d) from its model, gravity-free model-based laws) or none.
gravity: model
store:
  every: 10                # keep every 10th controller sample in the timeseries (100 Hz)
  overwrite: false         # true: rerun runs that are already complete
metrics:
  transient_s: 5.0         # metrics "after the transient" start here (a task may set its own)
  beam_range_m: 1.0        # the beam miss distance is measured at this range, m
verdict: false             # true: each job is a tracker verdict (lt.tracker.verdict), see experiment=tracker
skip: []                   # rules {robot: ..., ctrl: ..., task: ..., disturbance: ...} of runs to leave out

hydra:
  # The resolved config of every run is stored with its results (config_json), so the
  # job folders need only the logs.
  output_subdir: null
  run:
    dir: ${results_dir}/hydra/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${results_dir}/hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    check:                 # checks the config before Hydra makes any folder (lt/stages/run.py)
      _target_: lt.stages.run.ConfigCheck
