"""The report's appendix: every metric it shows, with its unit and definition.

The definitions restate ``lt.metrics`` (where each is computed) and the report's own
quantities (score, rank, ties, verdicts) in the units the report's tables use.
"""

from __future__ import annotations

from lt.report.document import Paragraph, Table, text_cell
from lt.report.resolution import RELATIVE

__all__ = ["DEFINITIONS", "definitions_blocks"]

#: (name as in the tables, unit in the report, definition).
DEFINITIONS = (
    ("e", "-", "the tracking error e = x_d - x, per pose axis: omega, phi, psi (rad in the data, mrad in the report) "
               "and x, y, z (m in the data, mm in the report)."),
    ("RMSE <axis>", "mrad or mm", "sqrt(mean_t e^2) over the whole run (rmse_<axis>)."),
    ("RMSE after <axis>, score", "mrad or mm", "the same over t >= the transient (metrics.transient_s, 5 s on the paper "
                                               "grid; rmse_after_<axis>). The score is rmse_angles_after, pooled over "
                                               "omega, phi, psi, for an orientation task, and rmse_positions_after, over "
                                               "x, y, z, for a position task. Lower is better."),
    ("max err after", "mrad or mm", "max_t |e| after the transient, the largest over the axes of that kind."),
    ("mean err after", "mrad or mm", "mean_t e after the transient, per axis (mean_error_after_<axis>): the steady "
                                     "offset; a platform that sags under its weight has a positive z error."),
    ("gravity", "-", "how every scheme treats gravity (conf/config.yaml, lt/control/gravity.py): model, each law as "
                     "written (SMC, F-SMC, CTC cancel it through their model, PID and F-PD carry no gravity term); "
                     "feedforward, every scheme adds the static force that holds the reference pose in its model; "
                     "none, no scheme compensates it."),
    ("IAE", "mrad s or mm s", "integral of |e| dt (trapezoidal rule)."),
    ("settling", "s", "with S the largest commanded excursion from the start, the time after which |e| stays within "
                      "2 % of S until the end, on the slowest commanded axis; 'never' when one axis does not settle; "
                      "n/a for a run that did not finish or an axis not commanded to move."),
    ("overshoot", "%", "100 max(0, max_t sign(D)(x - x_d(end))) / |D| with D = x_d(end) - x(0), for step-like "
                       "references only; n/a (NaN) for tracking references, where it has no meaning."),
    ("|angle error|, |position error|", "mrad, mm", "the Euclidean norm of the angle (position) errors at each "
                                                    "sample, in the error-versus-time figures."),
    ("beam miss RMS, max", "mm", "the distance from the target (the reference pose's beam at metrics.beam_range_m, "
                                 "1 m) to the actual beam ray, RMS and maximum after the transient (miss_rms_mm, "
                                 "miss_max_mm)."),
    ("peak |tau|, tau RMS", "N", "the largest actuator force, and the RMS over time and actuators."),
    ("clipped fraction", "-", "the share of samples at which an actuator force was clipped at its limit."),
    ("stroke used", "m", "max over actuators of (max q - min q)."),
    ("RTF", "x real time", "simulated time over wall time of the compiled loop."),
    ("rank", "-", "order among the runs of one robot, task and disturbance: finished runs by score, then those that "
                  "did not finish, the longer-lived first. Tied runs share a rank."),
    ("tie", "mrad, mm", f"two scores tie when they differ by less than the larger of the sensor resolution mapped to "
                        f"the pose (the worst-case pose step of one count on every actuator, through the inverse "
                        f"Jacobian at home; only when the runs' config has a sensor with a resolution) and "
                        f"{RELATIVE * 100:.0f} % of the larger score."),
    ("finished", "-", "status ok and a finite score. Other statuses: diverged (an error left its bounds), fk_failed "
                      "(forward kinematics lost), singular (a singular pose), limit (a passive joint left its cone or "
                      "legs collided)."),
    ("in workspace", "-", "the reference passed the feasibility check before the simulation (every check of the "
                          "robot's workspace along the whole reference) and the run did not stop at a limit."),
    ("verdict", "-", "agree / disagree / not comparable: a claim of the paper against the runs (conf/claims.yaml). "
                     "A claim about a printed task whose reference leaves the workspace is not comparable; its "
                     "in-workspace variant decides it."),
    ("lock fraction, MPE", "-, um + um/m", "from the tracker verdict table: the share of time the miss at the SMR "
                                          "stays within the lock radius; MPE = A + B L, the 95th percentile of "
                                          "the transverse error fitted over the range L."),
    ("success (robustness)", "-", "a draw of the robustness experiment that finished (status ok) and held lock: "
                                  "after the transient, the beam missed its target by at most the lock radius for "
                                  "at least the required lock fraction of the time (conf/robustness/default.yaml, "
                                  "from the tracker verdict's settings); rates are given with a Clopper-Pearson "
                                  "(exact) 95 % interval."),
)


def definitions_blocks() -> list:
    rows = tuple((text_cell(name), text_cell(unit), text_cell(text)) for name, unit, text in DEFINITIONS)
    return [Paragraph("The quantities the report shows, in the units its tables use. lt/metrics.py computes the run "
                      "metrics; the data is stored in SI units (rad, m, N, s)."),
            Table(("quantity", "unit", "definition"), rows, "Metric definitions.", name="definitions")]
