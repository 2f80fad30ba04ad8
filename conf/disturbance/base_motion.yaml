# Floor vibration as a moving floor (paper section 2 gives p(t) = 0.1 sin(2 pi 5 t) with
# no unit; this is the physical reading). The base frame accelerates by
# a(t) = amplitude sin(2 pi frequency t + phase) direction, and every moving mass m feels
# the fictitious force -m a(t), like an extra gravity. The robot's generalised force is
# Q = -(dr_com/dx)^T m a(t) (lt.tasks.disturbance): the 6-PUS platform feels -m a on its
# position and the moment of -m a about its reference point; the 3-SPS-1S with its centre
# of mass at P (com_offset = 0) feels nothing, since a balanced wrist on a rigid base
# does not notice a uniform base acceleration; the welding arm feels it through the
# first moments of its links, in the plane of the arm.
# 0.1 m/s^2 at 5 Hz is a floor displacement of 0.1 / (2 pi 5)^2 = 0.1 mm amplitude,
# a firmly noticeable factory-floor vibration.
name: base_motion
kind: base_motion
amplitude: 0.1            # m/s^2
frequency: 5.0            # Hz
phase: 0.0                # rad
direction: [0.0, 0.0, 1.0]   # base frame, z up: floors shake mostly vertically
injection: generalised_force # a base motion acts on the masses (required)
