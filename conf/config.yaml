# lt-run: the main job. For now it demonstrates one robot model end to end: inverse and
# forward kinematics, the workspace, the singular locus and the free dynamics.
defaults:
  - robot: 3sps
  - _self_

results_dir: results
demo:
  workspace_grid: 41        # points per Euler-angle axis
  fk_poses: 1000            # random workspace poses for the FK round trip
  free_motion_s: 1.0        # seconds of torque-free motion for the energy check
  seed: 0

hydra:
  run:
    dir: ${results_dir}/hydra/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${results_dir}/hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
