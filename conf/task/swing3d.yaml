# 6-PUS extra task (paper section 6.4.1): a 3-D swing,
# x_i = offset_i + amplitude_i sin(2 pi frequency_i t + phase_i), orientation held.
# The paper gives no numbers. These make a Lissajous figure (x at 0.25 Hz, y at 0.5 Hz)
# that also moves up and down by 1 cm around home + 5 cm.
name: swing3d
duration: 20.0            # s
dt: 0.001                 # s
amplitudes: [0.02, 0.02, 0.01]        # m
frequencies: [0.25, 0.5, 0.25]        # Hz
phases: [0.0, 0.0, 1.5707963267948966]  # rad
offset: [0.0, 0.0, 0.05]              # m, relative to home
orientation: [0.0, 0.0, 0.0]          # rad
