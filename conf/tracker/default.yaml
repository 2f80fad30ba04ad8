# The laser-tracker verdict (issue 14, lt/tracker): the robot as the instrument, lock,
# accuracy as an ISO 10360-10 style MPE, and calibrating the welding arm.
#
# Lock: the return beam must stay on the position-sensitive detector, whose linear range
# is about +-0.9 mm (lateral-effect PSDs of a few mm active length used in tracker heads;
# the issue's figure). Referred to the SMR: lock while the miss <= lock_radius_mm.
lock_radius_mm: 0.9
# time_to_lock_s: lock counts as acquired once the miss stays within the radius this long
# (a tracker's acquisition logic waits for a steady return beam before it measures, ours).
lock_hold_s: 0.1
# Below this lock fraction (after the transient) the servo is what limits the instrument.
required_lock_fraction: 0.99
instruments: [robot, commercial]
# Leg / slider sensors: a linear encoder of 1 um resolution (the common grade of
# incremental glass-scale and magnetic encoders on linear axes) with 0.5 um 1-sigma
# reading noise (interpolation jitter of about half a count).
sensors:
  resolution_m: 1.0e-6
  noise_m: 0.5e-6
# Geometry of the built mechanism, drawn per instrument: 10 um 1-sigma per coordinate of
# every joint centre (what a kinematic calibration of a bench-top parallel mechanism
# leaves, ours), 5 um zero offset per actuator sensor and 5 um per 6-PUS rod length.
geometry:
  joint_sigma_m: 10.0e-6
  leg_offset_sigma_m: 5.0e-6
  rod_length_sigma_m: 5.0e-6
# Return-beam detector noise referred to the SMR, 1-sigma per axis: 1 um (a PSD's
# position noise at tracker bandwidths is sub-micrometre to about a micrometre, ours).
detector:
  noise_m: 1.0e-6
# Absolute distance meter: 1-sigma = 5 um + 0.15 um/m * L, half the distance MPE
# +-(10 um + 0.3 um/m L) of the commercial budget in lt/tasks/measurement.py.
adm:
  sigma_m: 5.0e-6
  sigma_per_m: 0.15e-6
  source: "commercial-grade ADM: half the Leica-class distance MPE +-(10 um + 0.3 um/m L) of lt.tasks.measurement"
# The Monte Carlo of the MPE: 50 built instruments x 200 points, ranges 1-10 m in 9
# bins, beam directions in a box around the lock task's (conf/task/tracker_lock.yaml).
accuracy:
  n_points: 200
  n_geometries: 50
  range_m: [1.0, 10.0]
  n_bins: 9
  percentile: 95.0
  omega_rad: 0.01
  phi_rad: [-0.25, 0.25]
  psi_rad: [0.1, 0.28]
# Calibrating the welding arm (conf/arm/welding.yaml): 30 poses with the wrist in a
# 0.6 m x 1.0 m box and the base yaw +-0.1 rad, 30 held-out poses. The drift is about
# 0.05 deg per joint and a few tenths of a mm per link, the size a collision or wear
# leaves (ours). arm_tolerance_mm: the job, the calibrated arm within 0.2 mm everywhere
# (a fraction of an arc-welding seam tolerance of about +-0.5 mm, ours).
calibration:
  n_poses: 30
  n_holdout: 30
  reach_m: [0.9, 1.5]
  height_m: [-0.5, 0.5]
  yaw_rad: [-0.1, 0.1]
  joint_offsets_rad: [0.0009, -0.0007, 0.0012]
  link_length_errors_m: [0.0003, -0.0002]
  parameters: [joint_offset_yaw, joint_offset_q1, joint_offset_q2, link_length_error_l1, link_length_error_l2]
  rank_tolerance: 1.0e-6
  n_detection_draws: 200
  false_alarm: 0.05
  detection: 0.95
  arm_tolerance_mm: 0.2
# The reference instrument's noise (lt.tasks.measurement.TrackerNoise); empty: defaults.
commercial: {}
