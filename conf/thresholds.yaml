# lt-check bounds for the paper grid (lt-run experiment=paper), lt/report/thresholds.py.
# Every bound comes from our own results on that grid (commit 22384a9, 20 s runs, measured
# on 2026-12-13) with a stated margin: upper bounds are measured x 1.25, written next to
# each as "measured M, x1.25". Expected non-ok statuses are where the physics makes one:
# the printed tasks leave the workspace (lt.tasks.feasibility flags them before the run).
thresholds:
  - name: 3sps SMC regulation settles (phi)
    select: {robot: 3sps, ctrl: smc, task: regulation, disturbance: none}
    status: ok
    max: {settling_time_phi: 15.03}        # measured 12.025 s, x1.25
  - name: 3sps SMC regulation settles with the floor vibration (phi)
    select: {robot: 3sps, ctrl: smc, task: regulation, disturbance: floor_5hz}
    status: ok
    max: {settling_time_phi: 15.82}        # measured 12.652 s, x1.25
  - name: 3sps SMC scaled regulation settles (phi)
    select: {robot: 3sps, ctrl: smc, task: regulation_scaled, disturbance: none}
    status: ok
    max: {settling_time_phi: 14.89}        # measured 11.912 s, x1.25
  - name: 3sps F-PD tracking after the transient
    select: {robot: 3sps, ctrl: fpd, task: tracking, disturbance: none}
    status: ok
    max: {rmse_angles_after: 0.00812}      # measured 0.006497 rad, x1.25
  - name: 3sps F-PD tracking after the transient, floor vibration
    select: {robot: 3sps, ctrl: fpd, task: tracking, disturbance: floor_5hz}
    status: ok
    max: {rmse_angles_after: 0.00826}      # measured 0.006606 rad, x1.25
  - name: 3sps F-PD scaled tracking
    select: {robot: 3sps, ctrl: fpd, task: tracking_scaled, disturbance: none}
    status: ok
    max: {rmse_angles_after: 0.00384}      # measured 0.003070 rad, x1.25
  - name: 3sps F-PD scaled tracking, floor vibration
    select: {robot: 3sps, ctrl: fpd, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max:
      rmse_angles_after: 0.00562           # measured 0.004498 rad, x1.25
      miss_rms_mm: 7.36                    # measured 5.891 mm, x1.25
  - name: 3sps CTC scaled tracking, floor vibration
    select: {robot: 3sps, ctrl: ctc, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max: {rmse_angles_after: 0.00557}      # measured 0.004458 rad, x1.25
  - name: 6pus CTC scaled tracking, floor vibration
    select: {robot: 6pus, ctrl: ctc, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max:
      rmse_angles_after: 0.00461           # measured 0.003688 rad, x1.25
      rmse_positions_after: 5.86e-05       # measured 4.691e-05 m, x1.25
  - name: 6pus CTC circle
    select: {robot: 6pus, ctrl: ctc, task: circle, disturbance: floor_5hz}
    status: ok
    max: {rmse_positions_after: 6.58e-05}  # measured 5.260e-05 m, x1.25
  - name: 6pus PID circle
    select: {robot: 6pus, ctrl: pid, task: circle, disturbance: floor_5hz}
    status: ok
    max: {rmse_positions_after: 6.22e-05}  # measured 4.980e-05 m, x1.25
  - name: 6pus printed regulation leaves the workspace (every controller stops)
    # joint_cones, euler_limits and singularity_distance fail at t = 0 (psi to 3 rad, limits +-0.3 rad).
    select: {robot: 6pus, task: regulation}
    status: [singular, diverged, fk_failed]   # measured: singular, diverged or fk_failed for all 10 runs
  - name: 3sps SMC printed tracking meets the singularity
    # The reference crosses the singular band (singularity_distance); SMC drives into it.
    select: {robot: 3sps, ctrl: smc, task: tracking}
    status: singular                       # measured: singular at 1.33 s and 2.53 s
