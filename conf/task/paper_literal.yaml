# Tracking as printed (paper section 2): omega = 0.01, phi = 0.5 sin(2 pi 0.5 t) taken
# literally rather than from the arm's SMR, psi = 3 sat(t). `tracking` is the geometric
# version. `scaled: true` uses the scaled_* values (psi to 0.25 rad, phi amplitude halved
# to 0.25 rad), measured feasible for 3sps, 3sps_offset60 and 6pus as in
# tracking_scaled.yaml (the 3sps with its singular start allowed).
name: paper_literal
duration: 20.0            # s
dt: 0.001                 # s
omega: 0.01               # rad
phi_amplitude: 0.5        # rad
phi_frequency: 0.5        # Hz
phi_scale: 1.0            # factor on phi
psi_amplitude: 3.0        # rad
ramp_time: 1.0            # s
scaled: false
scaled_phi_scale: 0.5
scaled_psi_amplitude: 0.25 # rad
allow_singular_start: false  # feasibility: tolerate starting on a singularity
