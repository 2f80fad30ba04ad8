# The paper's claims, one entry per row of the final table of PAPER_NOTES.md
# ("What the paper reports"), checked by lt-report against the runs (lt/report/claims.py).
#
# Each claim: the runs it is about (robot, task, ctrl; disturbance: every one in the data
# unless given), the paper's words verbatim (`paper`, with `as_written` giving the notes'
# robot / task / controller columns), and one machine-checkable expectation from the fixed
# vocabulary documented in lt/report/claims.py:
#   fails, tracks_after, settles_within, ranks, compares, all_of, qualitative.
# `unchecked` names the part of the paper's words the expectation does not test; it is
# printed with the verdict. Nothing here is evaluated as code.
#
# How the paper's words become numbers (fixed here once, before looking at results):
#   "good", "regulates", "tracks", "reasonably well": the error after the transient
#       (t >= 5 s) is at most GOOD = 0.01 rad RMS, i.e. a beam miss of about 10 mm at
#       1 m; and the run finished.
#   "poor", "fails", "not regulated", "not accomplished", "does not track well":
#       the run did not finish, or that error is above GOOD. One boundary for both, so a
#       claim and its negation cannot both agree.
#   "about T s": the settling time (2 % band) lies in [T/2, 3T/2].
#   "best / second / better than": the mean rank by the report's score
#       (lt/report/tables.py), among the paper's four controllers (ctc is ours).
#   "diverges": the run did not finish (status diverged, fk_failed or singular).
good: &good 0.01            # rad RMS after the transient
good_miss_mm: &good_miss 10.0   # mm RMS beam miss at 1 m after the transient (the same 10 mrad)
paper_controllers: &paper_ctrl [pid, smc, fpd, fsmc]

# The paper's regulation and tracking as printed leave the workspace (psi = 3 rad); each
# claim about them is also checked on the in-workspace variant, shown in its own column.
scaled_variants:
  regulation: regulation_scaled
  tracking: tracking_scaled

claims:
  - id: sps-regulation-pid
    as_written: {robot: 3-SPS-1S, task: regulation, controller: PID}
    robot: 3sps
    task: regulation
    ctrl: pid
    paper: "omega and psi not regulated; phi reaches 1 only after about 7 s"
    expect:
      all_of:
        - fails: {metric: rmse_after_omega, above: *good}
        - fails: {metric: rmse_after_psi, above: *good}
        - settles_within: {metric: settling_time_phi, min_s: 3.5, max_s: 10.5}

  - id: sps-regulation-smc
    as_written: {robot: 3-SPS-1S, task: regulation, controller: SMC}
    robot: 3sps
    task: regulation
    ctrl: smc
    paper: "regulates, about 3 s to settle (Fig. 9)"
    expect:
      all_of:
        - tracks_after: {metric: rmse_angles_after, max: *good}
        - settles_within: {metric: settling_time_phi, min_s: 1.5, max_s: 4.5}

  - id: sps-regulation-fpd
    as_written: {robot: 3-SPS-1S, task: regulation, controller: F-PD}
    robot: 3sps
    task: regulation
    ctrl: fpd
    paper: "a relatively good regulator"
    expect:
      tracks_after: {metric: rmse_angles_after, max: *good}

  - id: sps-regulation-fsmc
    as_written: {robot: 3-SPS-1S, task: regulation, controller: F-SMC}
    robot: 3sps
    task: regulation
    ctrl: fsmc
    paper: "omega diverges; phi and psi poor"
    expect:
      all_of:
        - fails: {}
        - fails: {metric: rmse_after_phi, above: *good}
        - fails: {metric: rmse_after_psi, above: *good}

  - id: sps-tracking-pid
    as_written: {robot: 3-SPS-1S, task: tracking, controller: PID}
    robot: 3sps
    task: tracking
    ctrl: pid
    disturbance: floor_5hz
    paper: "fails against the disturbance and the dynamics"
    expect:
      fails: {metric: rmse_angles_after, above: *good}

  - id: sps-tracking-smc
    as_written: {robot: 3-SPS-1S, task: tracking, controller: SMC}
    robot: 3sps
    task: tracking
    ctrl: smc
    paper: "tracks (Lyapunov), stiff and slow to compute"
    expect:
      all_of:
        - tracks_after: {metric: rmse_angles_after, max: *good}
        # "slow to compute": a lower real-time factor than the other paper controllers.
        - compares: {metric: rtf, lower: {ctrl: smc}, higher: {ctrl: [pid, fpd, fsmc]}, how: median}
    unchecked: "'stiff' (no metric of stiffness)"

  - id: sps-tracking-fpd
    as_written: {robot: 3-SPS-1S, task: tracking, controller: F-PD}
    robot: 3sps
    task: tracking
    ctrl: fpd
    paper: "tracks reasonably well after a transient of about 5 s (Fig. 10)"
    expect:
      tracks_after: {metric: rmse_angles_after, max: *good}
    unchecked: "the transient's length (the after-transient metrics start at 5 s by definition)"

  - id: sps-tracking-fsmc
    as_written: {robot: 3-SPS-1S, task: tracking, controller: F-SMC}
    robot: 3sps
    task: tracking
    ctrl: fsmc
    paper: "poor"
    expect:
      fails: {metric: rmse_angles_after, above: *good}

  - id: pus-regulation-pid
    as_written: {robot: 6-PUS, task: regulation, controller: PID}
    robot: 6pus
    task: regulation
    ctrl: pid
    paper: "very poor"
    expect:
      fails: {metric: rmse_angles_after, above: *good}

  - id: pus-regulation-smc
    as_written: {robot: 6-PUS, task: regulation, controller: SMC}
    robot: 6pus
    task: regulation
    ctrl: [smc, pid]
    paper: "better than PID, with trouble in the first 6 s"
    expect:
      ranks: {order: [smc, pid], among: *paper_ctrl}
    unchecked: "'trouble in the first 6 s' (no metric of the first seconds alone)"

  - id: pus-tracking-pid-smc
    as_written: {robot: 6-PUS, task: tracking, controller: "PID, SMC"}
    robot: 6pus
    task: tracking
    ctrl: [pid, smc]
    paper: "not accomplished"
    expect:
      fails: {metric: rmse_angles_after, above: *good}

  - id: pus-tracking-fpd
    as_written: {robot: 6-PUS, task: tracking, controller: F-PD}
    robot: 6pus
    task: tracking
    ctrl: fpd
    paper: "psi does not track the ramp well (Fig. 12)"
    expect:
      fails: {metric: rmse_after_psi, above: *good}

  - id: pus-any-fsmc
    as_written: {robot: 6-PUS, task: any, controller: F-SMC}
    robot: 6pus
    task: any
    ctrl: fsmc
    paper: "like the 3-SPS-1S: poor"
    expect:
      # Across orientation and position tasks alike: the beam miss at 1 m.
      fails: {metric: miss_rms_mm, above: *good_miss}

  - id: overall
    as_written: {robot: both, task: overall, controller: "-"}
    robot: [3sps, 6pus]
    task: [regulation, tracking]
    ctrl: any
    paper: "F-PD best, SMC second; 6-PUS a bit worse than 3-SPS-1S (no central leg)"
    expect:
      all_of:
        - ranks: {order: [fpd, smc], among: *paper_ctrl, top: true}
        - compares: {metric: score, lower: {robot: 3sps}, higher: {robot: 6pus}, how: median}
    unchecked: "'a bit' (how much worse) and the cause (no central leg)"
