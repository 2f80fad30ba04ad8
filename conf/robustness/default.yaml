# The robustness study (lt.robust): N uncertain worlds per robot x controller, each a
# perturbed plant (the controller keeps the nominal robot it was tuned for), a redrawn
# floor vibration and an initial pose error. lt/robust/draws.py explains the draw: each
# parameter moves from `nominal` a fraction level x |u| of the way to `low` or `high`
# (u uniform in [-1, 1]; one-sided when nominal is an end), with the draw's level uniform
# in [level.low, level.high]. level.low = level.high = 1 draws over the whole box.
draws: 1000              # per robot x controller
batch_size: 100          # draws per batch: one Parquet file, one job (about 0.5 s of each job is Hydra's)
batch: null              # the batch this job runs (swept by experiment=robustness); null: all, in this process
# A draw succeeds when the tracker keeps measuring: the run ends ok and, after the
# transient, the beam misses its target by at most the lock radius (at metrics.beam_range_m
# along the reference beam) for at least this fraction of the samples. Both are the
# tracker verdict's (conf/tracker/default.yaml).
success:
  lock_radius_mm: ${tracker.lock_radius_mm}
  lock_fraction: ${tracker.required_lock_fraction}
level: {low: 0.0, high: 1.0}
parameters:
  mass_scale:        {low: 0.7, nominal: 1.0, high: 1.3}    # platform + laser unit mass
  inertia_scale:     {low: 0.7, nominal: 1.0, high: 1.3}    # platform inertia tensor
  com_offset_mm:     {low: 0.0, nominal: 0.0, high: 10.0}   # centre-of-mass shift, random direction
  leg_inertia_scale: {low: 0.5, nominal: 1.0, high: 1.5}    # 3sps leg inertia; 6pus slider mass
  # Every radius / height / rod length of the plant off by up to this: the residual of a
  # kinematic calibration (conf/mismatch/default.yaml: 20 um, 1 sigma). The controller
  # turns the readings into a pose with its model's geometry, so this error biases the
  # measured pose: 50 um on the wrist's 0.1 m radius is about 0.5 mrad of pointing.
  geometry_mm:       {low: 0.0, nominal: 0.0, high: 0.05}
  noise_scale:       {low: 0.0, nominal: 1.0, high: 2.0}    # encoder reading noise, x sensing.noise_std
  dist_amp_scale:    {low: 0.0, nominal: 1.0, high: 2.0}    # floor vibration amplitude, x nominal
  dist_freq_hz:      {low: 1.0, nominal: 5.0, high: 20.0, scale: log}
  x0_error_mrad:     {low: 0.0, nominal: 0.0, high: 20.0}   # initial angle error, random direction
