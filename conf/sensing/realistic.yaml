# The actuator encoders a real tracker reads (lt.sim.sensing), at the controller's rate.
# Each leg (3-SPS-1S) or slider (6-PUS) carries an incremental linear encoder.
name: realistic
# One count of a typical industrial linear encoder: an optical scale of 20 um pitch
# interpolated 20-fold, or a magnetic scale read at 1 um, the usual choice for a
# low-cost axis. Through the 3-SPS-1S's 0.1 m platform radius one count is about
# 0.01 mrad of orientation.
resolution: 1.0e-6        # m
# Reading noise (interpolation error and jitter of the read head plus electrical noise),
# typically a fraction of a count on such scales: half a count, 1 sigma.
noise_std: 0.5e-6         # m
# No sensor measures rates: an alpha-beta observer estimates them from the readings.
rate: observer
# Its double pole: ten times the 5 Hz floor vibration (11 deg of phase lag there) and
# a tenth of the 500 Hz Nyquist frequency of the 1 kHz loop. At 1 um and 1 kHz the
# rate noise is about 0.1 mm/s per leg.
observer_bandwidth_hz: 50.0
