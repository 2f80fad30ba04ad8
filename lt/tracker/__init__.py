"""The tracker verdict: can these robots do a laser tracker's job? (issue 14)

- ``settings``: the ``tracker`` config section (``conf/tracker/default.yaml``).
- ``instrument``: the robot as the instrument (sensors -> FK -> beam, built-mechanism
  geometry, return-beam detector, distance meter) and the commercial reference.
- ``lock``: lock metrics on a miss signal at the SMR.
- ``accuracy``: the ISO 10360-10 style MPE = A + B L from a seeded Monte Carlo.
- ``calibration``: identifying the welding arm's drift (LM), identifiability.
- ``arm_job``: calibrating the arm with an instrument, held-out errors, detection limits.
- ``verdict``: the ``lt-run experiment=tracker`` stage writing the ``verdict`` table.
"""
