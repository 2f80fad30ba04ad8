# @package _global_
# The paper's full grid: both robots x the four controllers (plus the computed-torque
# baseline) x regulation and tracking x no disturbance and the 5 Hz floor vibration, and
# the 6-PUS extra tasks (section 6.4.1) with every controller and the disturbance on.
# The paper's regulation and tracking leave both robots' workspaces (psi = 3 rad; see
# the feasibility columns), so the grid also runs their scaled variants, which stay inside.
# Every scheme runs twice, side by side: with the hand tuning (pid, ...) and with the
# gains lt-tune found (pid_tuned, ...; conf/ctrl/*_tuned.yaml).
#   lt-run experiment=paper
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: 3sps,6pus
      ctrl: pid,smc,fpd,fsmc,ctc,pid_tuned,smc_tuned,fpd_tuned,fsmc_tuned,ctc_tuned
      task: regulation,tracking,regulation_scaled,tracking_scaled,circle,swing3d,letter_m
      disturbance: none,floor_5hz
results_dir: results/paper
# The extra tasks are position tasks: the wrist has no position axes (skipped by the
# runner), and the paper runs them with the disturbance on only.
skip:
  - {task: [circle, swing3d, letter_m], disturbance: none}
