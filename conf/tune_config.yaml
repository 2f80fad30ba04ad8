# lt-tune: a fair search of every scheme's gains (lt/control/search.py explains the
# objective, the search variables and the seed policy).
#   lt-tune                                   both robots, every scheme
#   lt-tune tune.budget=24 tune.population=8  a quick run (CI)
#   lt-tune tune.write_presets=true           also write conf/ctrl/<scheme>_tuned.yaml
defaults:
  - task: tuning             # none of the evaluation tasks
  - disturbance: floor_5hz
  - sensing: realistic
  - mismatch: default
  - sim: default
  - _self_

results_dir: results         # outputs under <results_dir>/tune/
seed: 0                      # sensor noise, model mismatch and the search, alike for every scheme
gravity: model               # the gravity treatment the gains are tuned under (conf/config.yaml)

tune:
  robots: [3sps, 6pus]       # presets; their gains go under the robot kind in the presets
  schemes: [pid, smc, fpd, fsmc, ctc]
  budget: 240                # simulations per robot x scheme, the same for every scheme
  population: 12             # differential-evolution population, the same for every scheme
  write_presets: false       # true: copy the presets to conf/ctrl/<scheme>_tuned.yaml
  n_jobs: 2                  # robot x scheme searches run in parallel (results do not depend on it)
  weights:
    transient_s: 1.5         # errors count after this, s (the tuning task lasts 4 s)
    beam_range_m: 1.0        # an angle error of 1 mrad counts as 1 mm
    # A run clipped at every sample costs 10 mm, about twice the hand tuning's error
    # under the vibration: clipping now and then is allowed, living on the limits is not.
    saturation_mm: 10.0
    # 1 N RMS of sample-to-sample force change costs 0.1 mm: sensor noise passed into
    # the forces heats the actuators and excites the structure.
    force_noise_mm_per_n: 0.1
    failure_mm: 1000.0       # a run that does not finish scores 1000-2000 mm
  # log10 of the multiplier on each hand-tuned gain: [lower, upper], 0 = the hand tuning.
  # The hand tuning is a 2 Hz bandwidth: up to 10^3 on a stiffness reaches about 60 Hz.
  space:
    pid: {kp: [-1.0, 3.0], ki: [-2.0, 3.0], kd: [-1.0, 2.0]}
    smc: {lam: [-1.0, 2.0], k: [-1.0, 3.0], boundary_layer: [-2.0, 1.0]}
    fpd: {ke: [-1.0, 2.0], kde: [-1.0, 2.0], ku: [-1.0, 2.0]}
    fsmc: {lam: [-1.0, 2.0], k: [-1.0, 3.0], ks: [-1.0, 2.0], kw: [-1.0, 2.0]}
    ctc: {kp: [-1.0, 3.0], kd: [-1.0, 2.0]}

hydra:
  run:
    dir: ${results_dir}/hydra/tune/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
