# How the gains the paper does not give (PID, F-PD scaling, F-SMC scaling, computed
# torque) are chosen: `python pipelines/tune_gains.py` applies lt.control.tuning to these
# settings and writes the results into conf/ctrl/*.yaml. Every scheme gets the same
# closed-loop bandwidth, so that the comparison is between laws, not between tunings.
bandwidth_hz: 2.0          # four times the 0.5 Hz reference, well below the 1 kHz loop
robots:
  3sps:
    # A pose inside the workspace, away from the singular locus phi = psi = 0, where the
    # diagonal of the mass matrix is read.
    pose: [0.01, 0.5, 0.5]
    # The error, per axis, at which a fuzzy input saturates: the 1 rad step of phi, the
    # 3 rad ramp of psi, and 1 rad for omega.
    error_range: [1.0, 1.0, 3.0]
  6pus:
    pose: home
    error_range: [0.05, 0.05, 0.05, 1.0, 1.0, 3.0]
    # The fuzzy PD's largest output must hold the platform's weight (57 N) with this margin.
    static_margin: 1.5
