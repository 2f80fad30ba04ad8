# lt-optimize: the genetic-algorithm design stage (paper section 3.1, Fig. 3).
#   lt-optimize                  # the 3-SPS-1S wrist
#   lt-optimize optimize=6pus    # the 6-PUS platform
defaults:
  - optimize: 3sps
  - _self_

results_dir: results

hydra:
  run:
    dir: ${results_dir}/hydra/optimize/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${results_dir}/hydra/multirun/optimize/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
