"""The report's pieces on small inputs: ties, intervals, claims, baseline, PDF layout, animation."""

import itertools
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import lt.robots
from lt.report import claims as claims_mod
from lt.report.answer import robot_vs_robot, tracker_choice
from lt.report.baseline import compare
from lt.report.data import ReportData
from lt.report.document import Cell, Table, fmt, text_cell
from lt.report.pdf import column_layout, measure, wrap_measured
from lt.report.resolution import pose_resolution, sensor_resolution_m, ties
from lt.report.tables import with_scores


# ----------------------------------------------------------------------------- ties
@pytest.mark.parametrize("a, b, absolute, expected", [
    (1.0, 1.009, 0.0, True),      # within 1 %
    (1.0, 1.02, 0.0, False),      # outside 1 %
    (1.0, 1.02, 0.05, True),      # within the sensor resolution
    (0.0, 0.0, 0.0, True),        # equal zeros tie
    (0.0, 1e-12, 0.0, False),     # nothing but exact equality at zero without a resolution
    (1.0, math.nan, 1.0, False),  # NaN never ties
], ids=["relative-in", "relative-out", "absolute-in", "zeros", "zero-vs-tiny", "nan"])
def test_tie_rule(a, b, absolute, expected):
    assert ties(a, b, absolute) is expected


def test_pose_resolution_is_the_worst_case_fk_step():
    # Independent check: move every leg by +-dq (all sign patterns) and solve the forward
    # kinematics; the largest pose change per axis is what the resolution must equal.
    robot = lt.robots.make("3sps_offset60")
    x0 = np.array([0.01, 0.2, 0.3])
    robot = robot.replace(home_pose=tuple(x0)) if hasattr(robot, "replace") else robot
    x0 = np.asarray(robot.home_pose, float)
    dq = 1e-6
    q0 = robot.inverse_kinematics(x0)
    steps = []
    for signs in itertools.product((-1.0, 1.0), repeat=len(q0)):
        x = robot.forward_kinematics(q0 + dq * np.array(signs), guess=x0)
        steps.append(np.abs(np.asarray(x) - x0))
    worst = np.max(steps, axis=0)
    ang, pos = pose_resolution(robot, dq)
    assert ang == pytest.approx(worst.max(), rel=1e-3)
    assert math.isnan(pos)


@pytest.mark.parametrize("cfg, expected", [
    ({}, None),
    ({"sensing": {"kind": "ideal", "resolution_m": 1e-6}}, None),
    ({"sensing": {"kind": "encoder", "resolution_um": 0.5}}, 5e-7),
    ({"sim": {"sensing": {"resolution_mm": 0.001}}}, 1e-6),
], ids=["none", "ideal", "um", "under-sim"])
def test_sensor_resolution_from_config(cfg, expected):
    got = sensor_resolution_m(cfg)
    assert got == (pytest.approx(expected) if expected is not None else None)


def test_nan_prints_as_not_applicable():
    assert fmt(math.nan) == "n/a"


# ----------------------------------------------------------------------------- runs tables
def _runs(rows):
    base = dict(task_kind="euler", feasible=True, stop_time=3.0, message="", miss_max_mm=1.0,
                pose_names=("omega", "phi", "psi"))
    frame = pd.DataFrame([{**base, **r} for r in rows])
    frame["run_id"] = [f"r{k}" for k in range(len(frame))]
    return frame


def test_ranks_tie_within_one_percent():
    runs = _runs([dict(robot="a", ctrl=c, task="t", disturbance="none", status="ok", rmse_angles_after=v,
                       miss_rms_mm=1.0) for c, v in (("p", 1.000), ("q", 1.005), ("r", 2.0))])
    scored = with_scores(runs)
    assert list(scored.sort_values("ctrl")["rank"]) == [1, 1, 3]


def test_robot_vs_robot_counts_only_cases_both_finished():
    rows = []
    for task, (a_ok, b_ok, a, b) in {"t1": (True, True, 1.0, 2.0), "t2": (True, False, 1.0, 2.0),
                                     "t3": (True, True, 3.0, 3.001)}.items():
        rows.append(dict(robot="a", ctrl="p", task=task, disturbance="none", status="ok" if a_ok else "diverged",
                         rmse_angles_after=1.0, miss_rms_mm=a))
        rows.append(dict(robot="b", ctrl="p", task=task, disturbance="none", status="ok" if b_ok else "diverged",
                         rmse_angles_after=1.0, miss_rms_mm=b))
    rvr = robot_vs_robot(with_scores(_runs(rows)))
    assert len(rvr["cases"]) == 3 and len(rvr["both"]) == 2 and rvr["not_both"] == 1
    assert rvr["wins"] == {"a": 1, "b": 0, "tie": 1}


def test_tracker_choice_excludes_unfinished_and_outside_workspace():
    rows = [dict(robot="a", ctrl="p", task="tracking_scaled", disturbance="floor", status="ok", rmse_angles_after=1,
                 miss_rms_mm=2.0),
            dict(robot="a", ctrl="q", task="tracking_scaled", disturbance="floor", status="diverged",
                 rmse_angles_after=1, miss_rms_mm=0.1),
            dict(robot="b", ctrl="p", task="tracking_scaled", disturbance="floor", status="ok", rmse_angles_after=1,
                 miss_rms_mm=3.0),
            dict(robot="b", ctrl="q", task="tracking", disturbance="floor", status="ok", rmse_angles_after=1,
                 miss_rms_mm=0.01, feasible=False)]
    choice = tracker_choice(with_scores(_runs(rows)))
    ranked = choice["ranked"]
    assert list(zip(ranked["robot"], ranked["ctrl"])) == [("a", "p"), ("b", "p")]
    assert list(choice["unfinished"]["ctrl"]) == ["q"]


# ----------------------------------------------------------------------------- claims
def _claim(task="regulation"):
    return claims_mod.Claim("c", ("a",), (task,), ("p",), None, "regulates",
                            {"tracks_after": {"metric": "rmse_angles_after", "max": 0.01}})


def test_printed_task_outside_workspace_is_not_comparable():
    runs = _runs([dict(robot="a", ctrl="p", task="regulation", disturbance="none", status="ok", rmse_angles_after=0.001,
                       miss_rms_mm=1.0, feasible=False, infeasible_time=0.4, infeasible_check="euler_limits"),
                  dict(robot="a", ctrl="p", task="regulation_scaled", disturbance="none", status="ok",
                       rmse_angles_after=0.02, miss_rms_mm=1.0)])
    result = claims_mod.evaluate_claim(_claim(), with_scores(runs), {"regulation": "regulation_scaled"})
    assert result.verdict == claims_mod.NOT_COMPARABLE and result.outside_workspace
    assert "t = 0.4 s" in result.reason and "euler_limits" in result.reason
    # The variant decides it, with its numbers in mrad, stated once.
    assert result.scaled_verdict == claims_mod.DISAGREE
    assert result.scaled_measured == "rmse_angles_after (mrad): a/p/regulation_scaled/none 20"
    assert "20" not in result.scaled_reason.replace("regulation_scaled", "")
    headline = claims_mod.headline([result])
    assert "On the tasks as printed: 0 agree, 0 disagree, 1 not comparable" in headline
    assert "On the in-workspace variants (1 claims have one): 0 agree, 1 disagree" in headline


def test_runs_stopped_at_a_limit_are_stated_once_with_their_check():
    runs = _runs([dict(robot="a", ctrl="p", task="regulation", disturbance=d, status="limit", stop_time=0.0,
                       limit_check="joint_cones", limit_source="reference", rmse_after_phi=math.nan,
                       rmse_after_psi=math.nan, miss_rms_mm=math.nan, message="not comparable: the reference ...")
                  for d in ("none", "floor_5hz")])
    claim = claims_mod.Claim("c", ("a",), ("regulation",), ("p",), None, "fails",
                             {"all_of": [{"fails": {"metric": "rmse_after_phi", "above": 0.01}},
                                         {"fails": {"metric": "rmse_after_psi", "above": 0.01}}]})
    result = claims_mod.evaluate_claim(claim, with_scores(runs))
    assert result.measured == "none limit at 0 s; floor_5hz limit at 0 s"
    assert result.reason.endswith("the reference leaves the workspace at t = 0 s (joint_cones)")


@pytest.mark.parametrize("metric, unit", [("rmse_after_phi", "mrad"), ("rmse_positions_after", "mm"),
                                          ("settling_time_psi", "s"), ("miss_rms_mm", "mm"), ("overshoot_phi", "%"),
                                          ("iae_x", "mm s")], ids=lambda v: str(v))
def test_metric_units(metric, unit):
    assert claims_mod.metric_unit(metric)[1] == unit


# ----------------------------------------------------------------------------- baseline
def _data(name, values):
    rows = [dict(robot="a", ctrl="p", task="t", disturbance="none", status="ok", rmse_angles_after=v, seed=k)
            for k, v in enumerate(values)]
    runs = pd.DataFrame(rows)
    runs["run_id"] = [f"{name}{k}" for k in range(len(runs))]
    return ReportData(Path(name), name, runs, {r: {"ctrl": {"kp": name}} for r in runs["run_id"]})


@pytest.mark.parametrize("shift, beyond", [(0.1, "yes"), (0.001, "no")], ids=["real-change", "within-noise"])
def test_baseline_change_against_seed_noise(shift, beyond):
    # Seed-to-seed spread of +-0.01 on both sides (mean zero): the 2-sigma threshold is
    # 2 sqrt(2 s^2 / 8) with s = 0.0107, about 0.0107.
    noise = np.array([0.01, -0.01] * 4)
    comp = compare(_data("cur", 1.0 + shift + noise), _data("base", 1.0 + noise[::-1]))
    row = comp.changes[comp.changes["metric"] == "rmse_angles_after"].iloc[0]
    assert comp.seeded and row["beyond_noise"] == beyond
    assert row["change"] == pytest.approx(shift)
    assert row["noise"] == pytest.approx(2 * math.sqrt(2 * np.var(noise, ddof=1) / 8))


def test_baseline_single_seed_cannot_judge_noise():
    comp = compare(_data("cur", [1.5]), _data("base", [1.0]))
    row = comp.changes.iloc[0]
    assert not comp.seeded and row["beyond_noise"] == "unknown" and row["relative"] == pytest.approx(0.5)


# ----------------------------------------------------------------------------- PDF layout
def test_table_columns_never_overlap():
    long = ("RMSE omega (mrad)", "RMSE phi (mrad)", "RMSE psi (mrad)", "max err after, angle (mrad)",
            "a header with many words that must wrap (unit)")
    rows = tuple(tuple(text_cell(v) for v in ("0.123", "4.56e-07", "12.3", "never", "x" * 300)) for _ in range(3))
    table = Table(long * 3, tuple(r * 3 for r in rows), "wide", name="wide")
    usable = 10.69
    size, widths, gap = column_layout(table, usable)
    assert sum(widths) + gap * len(widths) <= usable + 1e-6
    for j, header in enumerate(table.columns):
        for line in wrap_measured(header, widths[j] + 1e-6, size, "bold"):
            assert measure(line, size, "bold") <= widths[j] + 1e-6, (header, line)
        for row in table.rows:
            for line in wrap_measured(row[j].text, widths[j] + 1e-6, size):
                assert measure(line, size) <= widths[j] + 1e-6


def test_best_marker_counts_in_width():
    table = Table(("v (mm)",), ((Cell("123456789", best=True),),), "t", name="t")
    size, widths, _ = column_layout(table, 10.0)
    assert widths[0] >= measure("123456789 *", size, "bold") - 1e-9


def _png(mode, pixels) -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(pixels, mode).save(buf, format="PNG")
    return buf.getvalue()


def _png_from_rows(width, height, data) -> bytes:
    """A PNG rebuilt from what the PDF embeds (8-bit RGB rows, PNG predictors, zlib)."""
    import struct
    import zlib

    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", data) + chunk(b"IEND", b""))


def test_pdf_embeds_a_png_pixel_for_pixel():
    import io

    from PIL import Image

    from lt.report.pdf import _png_rgb

    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    rgba = np.concatenate([rgb, rng.integers(0, 256, (37, 53, 1), dtype=np.uint8)], axis=2)
    over_white = np.round(rgb * (rgba[..., 3:] / 255.0) + 255.0 * (1 - rgba[..., 3:] / 255.0))
    for mode, pixels, expected in (("RGB", rgb, rgb), ("RGBA", rgba, over_white)):
        width, height, data = _png_rgb(_png(mode, pixels))
        assert (width, height) == (53, 37)
        with Image.open(io.BytesIO(_png_from_rows(width, height, data))) as im:
            got = np.asarray(im.convert("RGB"), float)
        assert np.abs(got - expected).max() <= 1.0, mode


def test_pdf_text_round_trips_through_poppler(tmp_path):
    import shutil
    import subprocess

    from lt.report.document import Document, Paragraph, Section
    from lt.report.pdf import render_pdf

    tool = shutil.which("pdftotext")
    if tool is None:
        pytest.skip("pdftotext (poppler-utils) is absent")
    text = r"brackets (a) and ) ( unbalanced, a back\slash, 5 % and 1.5e-03 mm"
    doc = Document("T", "sub", (Section("S", "s", (Paragraph(text), Table(("x (mm)",), ((text_cell("(9)"),),),
                                                                          "t", name="t"))),))
    pages = render_pdf(doc, tmp_path / "r.pdf")
    out = subprocess.run([tool, str(tmp_path / "r.pdf"), "-"], capture_output=True, text=True, check=True)
    assert len(pages) == 1 and out.stderr == ""
    assert text in " ".join(out.stdout.split()) and "(9)" in out.stdout


def test_thinned_series_keeps_spikes_and_envelope():
    from lt.report.figures import thin_series

    t = np.arange(20_003) * 1e-3
    y = np.sin(2 * np.pi * 37.0 * t)          # 37 Hz: every 8th sample of 1 kHz would alias it
    y[12_345] = 50.0                           # a one-sample spike
    y[3_000:3_010] = np.nan                    # a gap
    tt, yy = thin_series(t, y, n=2500)
    assert len(tt) <= 2500 + 16 and np.all(np.diff(tt) > 0)
    assert np.nanmax(yy) == 50.0 and np.nanmin(yy) == np.nanmin(y)
    # The envelope: every run of 16 samples keeps its extremes, so the drawn band reaches
    # within a sample's swing of +-1 everywhere (one 37 Hz period is 27 samples).
    k = int(np.ceil(2 * len(t) / 2500))
    for lo in range(0, 16_000, 997):
        window = (tt >= t[lo]) & (tt < t[lo] + 2 * k * 1e-3 + 0.03)
        assert np.nanmax(yy[window]) > 0.95 and np.nanmin(yy[window]) < -0.95


def test_records_equal_pandas_to_dict():
    from lt.report.data import records

    frame = pd.DataFrame({"a": [1, 2, 3], "b": [0.5, math.nan, 2.0], "c": ["x", "y", None], "d": [True, False, True],
                          "e": [(1, 2), ("p",), ()]})
    frame["s"] = pd.array(["u", None, "w"], dtype="str")
    expected, got = frame.to_dict("records"), records(frame)
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert list(g) == list(e)
        for key in e:
            same = (g[key] == e[key]) or (pd.isna(g[key]) and pd.isna(e[key]))
            assert same and type(g[key]) is type(e[key]), (key, g[key], e[key])


def test_progress_writes_whole_lines_in_a_log():
    import io

    from lt.report.render import Progress

    log = io.StringIO()
    progress = Progress(3, stream=log)
    for what in ("a", "b", "c"):
        progress.step(what)
    lines = log.getvalue().splitlines()
    assert [line.split("]")[0] for line in lines] == ["lt-report: [1/3", "lt-report: [2/3", "lt-report: [3/3"]
    assert "\r" not in log.getvalue()


def _verdict(lock_losses):
    rows = []
    for robot, ctrl, lock, factor in (("a", "p", 0.45, "servo"), ("b", "q", 0.52, "servo"), ("b", "r", 0.3, "geometry")):
        rows.append(dict(robot=robot, ctrl=ctrl, instrument="robot", status="ok", lock_fraction=lock,
                         lock_losses=lock_losses, time_to_lock_s=0.1, lock_radius_mm=0.9, miss_rms_mm=1.0,
                         mpe_a_um=10.0, mpe_b_um_per_m=20.0, detection_limit_joint_deg=0.03,
                         limiting_factor=factor))
    rows.append(dict(robot="a", ctrl="p", instrument="commercial", status="ok", mpe_a_um=15.0, mpe_b_um_per_m=6.0))
    return pd.DataFrame(rows)


@pytest.mark.parametrize("losses, opening", [(3, "No: neither robot"), (0, "Yes: the a under p and the b under q")])
def test_tracker_answer_opens_with_a_conclusion(losses, opening):
    from lt.report.answer import _question_tracker

    data = _data("v", [1.0])
    data = ReportData(data.results_dir, data.experiment, data.runs, data.configs, verdict=_verdict(losses))
    text = _question_tracker(data, {"ranked": pd.DataFrame()})[0].text
    assert text.startswith(opening)
    if losses:
        assert "(the best lock fractions: a 45 % under p; b 52 % under q)" in text
        assert "what limits it is servo (2 of 3 verdicts)" in text
    assert "detects a 0.03 deg joint offset" in text and "15 um + 6 um/m" in text
