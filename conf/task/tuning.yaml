# The task lt-tune searches the gains on (lt.control.search). It is none of the
# evaluation tasks, so that a tuned scheme is not fitted to the runs it is judged on:
# other frequencies than the paper's 0.5 Hz, smaller amplitudes, and a 0.05 rad step of
# psi from the home pose (0.1 rad) at t = 0. It stays inside the 6-PUS's +-0.3 rad Euler
# limits (phi up to 0.15, psi 0.05 .. 0.25 rad) and away from the 3-SPS-1S's singular
# locus phi = psi = 0.
name: tuning
duration: 4.0             # s: one psi period and more past the 1.5 s transient
dt: 0.001                 # s
omega: 0.01               # rad, held
phi_amplitude: 0.15       # rad
phi_frequency: 0.3        # Hz
psi_offset: 0.15          # rad
psi_sine_amplitude: 0.1   # rad
psi_frequency: 0.7        # Hz
allow_singular_start: false
