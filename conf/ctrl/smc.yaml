# Sliding-mode control, paper section 5.3.2 (Eq. 15-18), with a boundary layer.
# lambda and k are the paper's. The boundary layer Phi is ours: the paper's sat(s)
# without a width would be sat(s / 1); 0.05 keeps the switching smooth at 1 kHz.
scheme: smc
rate_hz: 1000.0
model_mismatch: 1.0       # the law uses model_mismatch * (M, h) of the robot
max_condition: 1.0e4      # cond(J) beyond which the actuator step is refused (singular)
gains:
  default:
    boundary_layer: 0.05
    # mass_weighted: u = M (xdd_d + lambda ed + k sat(s/Phi)) + h, k in rad/s^2 or m/s^2,
    # which keeps s . sdot < 0 axis by axis. paper: Eq. 18 as printed, k in N m or N,
    # added after M, so the axes couple through M^-1 (see lt/control/schemes.py).
    reaching: mass_weighted
    # The paper's law adds p(t) K_p: it knows the floor disturbance. Off by default,
    # since no real controller reads p(t).
    paper_disturbance_term: false
    disturbance: {amplitude: 0.1, frequency_hz: 5.0}
  3sps: {lam: 0.33, k: 1.0}
  6pus: {lam: 0.5, k: 1.0}
