# lt-check bounds for the reduced CI grid of tests/test_report.py (3 s runs, metrics
# after 1.5 s; robots 3sps, 6pus x ctrl smc, fpd, ctc x regulation_scaled, tracking_scaled
# x none, floor_5hz, plus 6pus circle with fpd and ctc, plus the printed 6pus regulation
# with PID). Same honesty rule as conf/thresholds.yaml: every upper bound is our measured
# value on that grid (commit 22384a9, 2026-12-13) x 1.25, written next to it.
# Measured with ideal sensing, the exact model and physical limits ignored: the grid runs so.
thresholds:
  - name: 3sps CTC scaled regulation settles (phi)
    select: {robot: 3sps, ctrl: ctc, task: regulation_scaled, disturbance: none}
    status: ok
    max: {settling_time_phi: 0.58}         # measured 0.464 s, x1.25
  - name: 3sps F-PD scaled regulation, floor vibration
    select: {robot: 3sps, ctrl: fpd, task: regulation_scaled, disturbance: floor_5hz}
    status: ok
    max:
      rmse_angles_after: 0.00419           # measured 0.003351 rad, x1.25
      settling_time_psi: 1.46              # measured 1.166 s, x1.25
  - name: 3sps SMC scaled regulation after the transient
    select: {robot: 3sps, ctrl: smc, task: regulation_scaled, disturbance: none}
    status: ok
    max: {rmse_angles_after: 0.0989}       # measured 0.07908 rad, x1.25 (lambda = 0.33: slow by design)
  - name: 3sps F-PD scaled tracking after the transient
    select: {robot: 3sps, ctrl: fpd, task: tracking_scaled, disturbance: none}
    status: ok
    max: {rmse_angles_after: 0.00416}      # measured 0.003327 rad, x1.25
  - name: 3sps F-PD scaled tracking, floor vibration
    select: {robot: 3sps, ctrl: fpd, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max: {rmse_angles_after: 0.00566}      # measured 0.004530 rad, x1.25
  - name: 3sps CTC scaled tracking, floor vibration
    select: {robot: 3sps, ctrl: ctc, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max: {rmse_angles_after: 0.00537}      # measured 0.004296 rad, x1.25
  - name: 6pus CTC scaled tracking, floor vibration
    select: {robot: 6pus, ctrl: ctc, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max:
      rmse_angles_after: 0.00452           # measured 0.003612 rad, x1.25
      rmse_positions_after: 5.79e-05       # measured 4.628e-05 m, x1.25
  - name: 6pus SMC scaled tracking, floor vibration
    select: {robot: 6pus, ctrl: smc, task: tracking_scaled, disturbance: floor_5hz}
    status: ok
    max: {rmse_angles_after: 0.0733}       # measured 0.05863 rad, x1.25
  - name: 6pus CTC circle
    select: {robot: 6pus, ctrl: ctc, task: circle, disturbance: floor_5hz}
    status: ok
    max:
      rmse_positions_after: 6.57e-05       # measured 5.252e-05 m, x1.25
      miss_rms_mm: 7.74                    # measured 6.190 mm, x1.25
  - name: 6pus printed regulation leaves the workspace
    # joint_cones, euler_limits and singularity_distance fail at t = 0.
    select: {robot: 6pus, ctrl: pid, task: regulation, disturbance: none}
    status: [singular, diverged, fk_failed]   # measured: singular at 0.155 s
