# 6-PUS extra task (paper section 6.4.1): a circle in the x-y plane at constant height
# z = home + 5 cm, orientation held. The paper gives no radius or period; 20 mm and 4 s
# (31 mm/s, 49 mm/s^2) are plausible for a small platform. Positions are relative to
# the home pose; at t = 0 the reference sits at (center_x + radius, center_y, height),
# an initial offset from home that the controller sees like a step.
name: circle
duration: 20.0            # s
dt: 0.001                 # s
radius: 0.02              # m
period: 4.0               # s
height: 0.05              # m above home
center: [0.0, 0.0]        # m, relative to home
direction: 1              # 1 counter-clockwise, -1 clockwise (seen from +z)
orientation: [0.0, 0.0, 0.0]   # (omega, phi, psi) held, rad
