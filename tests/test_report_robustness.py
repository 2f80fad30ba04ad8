"""The report's robustness section: its table and figures against the rows they are drawn from."""

import io
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy.stats import binomtest

from lt.report import robustness
from lt.report.document import Paragraph, Table, fmt
from lt.report.render import plot_of


def _rows() -> pd.DataFrame:
    """2 robots x 2 controllers x 50 draws; "a" always holds lock, "b" only below level 0.4."""
    level = (np.arange(50) + 0.5) / 50
    frames = []
    for robot in ("3sps", "6pus"):
        for ctrl in ("a", "b"):
            success = np.ones(50, bool) if ctrl == "a" else level < 0.4
            frames.append(pd.DataFrame({
                "robot": robot, "ctrl": ctrl, "task": "tracking", "draw": np.arange(50), "level": level,
                "status": np.where(level > 0.9, "diverged", "ok") if ctrl == "b" else "ok", "success": success,
                "p_mass_scale": 0.7 + 0.6 * level, "p_dist_amp_scale": 2.0 * level[::-1],
                "rmse_after_angles_mrad": 0.1 + level, "miss_rms_mm": 0.5 + level,
                "lock_fraction": 1.0 if ctrl == "a" else 1.0 - level,
                "lock_radius_mm": 0.9, "lock_fraction_required": 0.99}))
    return pd.concat(frames, ignore_index=True)


def _data(rows):
    return SimpleNamespace(robustness=rows, results_dir="results")


def test_the_table_gives_every_cells_rate_and_its_exact_interval():
    blocks = robustness.robustness_blocks(_data(_rows()), {})
    assert "at most 0.9 mm for at least 99 %" in blocks[0].text
    table = next(b for b in blocks if isinstance(b, Table))
    lock_p50 = table.columns.index("time in lock p50 (%)")
    level = (np.arange(50) + 0.5) / 50
    b_median = 100 * np.median(1.0 - level[level <= 0.9])  # over the draws that finished
    assert sorted(float(row[lock_p50].text) for row in table.rows) == \
        pytest.approx([float(f"{b_median:.3g}")] * 2 + [100.0] * 2)
    table = next(b for b in blocks if isinstance(b, Table))
    assert len(table.rows) == 4
    for row in table.rows:
        ctrl, n, rate, interval = row[1].text, int(row[2].text), float(row[3].text), row[4].text
        k = 50 if ctrl == "a" else 20
        assert (n, rate) == (50, 100 * k / n)
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
        assert interval == f"{100 * ci.low:.1f}-{100 * ci.high:.1f}"
    # The figures were not rendered: the section says so instead of dropping them.
    assert [b.text for b in blocks if isinstance(b, Paragraph) and b.kind == "warn"] == \
        [f"Not drawn: {name}." for _, _, name in robustness.FIGURES]
    assert [name for _, _, name in robustness.FIGURES] == ["robustness-degradation", "robustness-map",
                                                          "robustness-lock-map", "robustness-sensitivity"]


def test_the_degradation_figure_plots_the_binned_rates():
    fig = robustness.degradation_figure(_data(_rows()))
    axes = {ax.get_title(): ax for ax in fig.axes if ax.get_title()}
    assert sorted(axes) == [f"{r}: {what}" for r in ("3sps", "6pus") for what in ("finished", "held lock",
                                                                                  "time in lock")]
    # Level bins of 0.2: "b" holds lock in the first two bins only, and stops in half of the last bin's draws;
    # its time in lock, 1 - level, has the median of the draws of each bin that finished.
    level = (np.arange(50) + 0.5) / 50
    bins = np.minimum((level / 0.2).astype(int), 4)
    b_lock = [100 * np.median(1.0 - level[(bins == k) & (level <= 0.9)]) for k in range(5)]
    expected = {"finished": {"a": [100.0] * 5, "b": [100.0] * 4 + [50.0]},
                "held lock": {"a": [100.0] * 5, "b": [100.0, 100.0, 0.0, 0.0, 0.0]},
                "time in lock": {"a": [100.0] * 5, "b": b_lock}}
    for title, ax in axes.items():
        lines = {bars.get_label(): bars.lines[0] for bars in ax.containers}
        assert set(lines) == {"a", "b"}
        for ctrl, rates in expected[title.split(": ")[1]].items():
            np.testing.assert_allclose(lines[ctrl].get_ydata(), rates)
    plot = plot_of(fig, "caption", "robustness-degradation")
    assert plot.png.startswith(b"\x89PNG") and all(a.xlabel and a.ylabel for a in plot.axes if a.title.endswith("finished")
                                                   and a.title.startswith("3sps"))


def _cell_texts(ax) -> dict:
    """{(mass, amplitude) cell centre: (value %, draws)} of a map panel."""
    out = {}
    for t in ax.texts:
        value, n = t.get_text().split("\n")
        out[tuple(round(c, 3) for c in t.get_position())] = (float(value), int(n.strip("()")))
    return out


def test_the_success_map_has_a_panel_per_cell_and_counts_every_draw():
    fig = robustness.map_figure(_data(_rows()))
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert sorted(ax.get_title() for ax in panels) == ["3sps a", "3sps b", "6pus a", "6pus b"]
    for ax in panels:
        assert sum(n for _, n in _cell_texts(ax).values()) == 50
        assert ax.get_xlabel() == "mass (x nominal)" and ax.get_ylabel() == "vibration amplitude (x nominal)"


def test_the_lock_map_gives_each_cells_median_over_the_draws_that_finished():
    rows = _rows()
    fig = robustness.lock_map_figure(_data(rows))
    panel = next(ax for ax in fig.axes if ax.get_title() == "3sps b")
    level = (np.arange(50) + 0.5) / 50
    mass, amplitude, finished = 0.7 + 0.6 * level, 2.0 * level[::-1], level <= 0.9
    expected = {}
    for i, (x0, x1) in enumerate(zip(robustness.MASS_EDGES[:-1], robustness.MASS_EDGES[1:])):
        for y0, y1 in zip(robustness.AMPLITUDE_EDGES[:-1], robustness.AMPLITUDE_EDGES[1:]):
            last_x, last_y = x1 == robustness.MASS_EDGES[-1], y1 == robustness.AMPLITUDE_EDGES[-1]
            inside = finished & (mass >= x0) & ((mass < x1) | last_x) & (amplitude >= y0) & ((amplitude < y1) | last_y)
            if inside.any():
                key = (round(0.5 * (x0 + x1), 3), round(0.5 * (y0 + y1), 3))
                expected[key] = (float(f"{100 * np.median(1.0 - level[inside]):.0f}"), int(inside.sum()))
    assert _cell_texts(panel) == expected
    assert sum(n for _, n in expected.values()) == 45


@pytest.mark.parametrize("rows", [None, pd.DataFrame()], ids=["absent", "empty"])
def test_without_a_study_the_section_says_how_to_run_one(rows):
    blocks = robustness.robustness_blocks(_data(rows), {})
    assert len(blocks) == 1 and "lt-run experiment=robustness" in blocks[0].text
    assert all(f(_data(rows)) is None for f in (robustness.degradation_figure, robustness.map_figure,
                                                robustness.lock_map_figure))


def test_the_report_reads_a_studys_batches_and_not_its_summary(tmp_path):
    from lt.report.data import load_shared_table
    from lt.robust.batch import batch_path
    from lt.robust.summary import write_summary

    rows = _rows()
    study = tmp_path / "robustness"  # experiment=robustness writes to <results>/robustness
    for (robot, ctrl), cell in rows.groupby(["robot", "ctrl"]):
        for k, batch in enumerate((cell.iloc[:30], cell.iloc[30:])):
            path = batch_path(study, f"{robot}_{ctrl}", k)
            path.parent.mkdir(parents=True, exist_ok=True)
            batch.to_parquet(path)
    write_summary(study)
    assert (study / "robustness_summary" / "success.parquet").is_file()
    loaded = load_shared_table(tmp_path, "robustness")
    assert len(loaded) == len(rows) == 200
    pd.testing.assert_frame_equal(loaded.sort_values(["robot", "ctrl", "draw"], ignore_index=True),
                                  rows.sort_values(["robot", "ctrl", "draw"], ignore_index=True))


def _write_study(results_dir, rows) -> None:
    from lt.robust.batch import batch_path

    for (robot, ctrl), cell in rows.groupby(["robot", "ctrl"]):
        path = batch_path(results_dir, f"{robot}_{ctrl}", 0)
        path.parent.mkdir(parents=True, exist_ok=True)
        cell.to_parquet(path)


def test_a_results_directory_with_only_a_study_gets_the_studys_report(tmp_path, capsys):
    # lt-run experiment=robustness writes to results/robustness: lt-report on that folder.
    from lt.report.build import write_report
    from lt.report.data import NoRunsError, load_report_data
    from lt.stages import check, report

    results = tmp_path / "robustness"
    _write_study(results, _independent_rows())
    with pytest.raises(NoRunsError, match="no complete runs"):
        load_report_data(results)  # lt-check's reading: it checks runs
    assert check.main([str(results)]) == 2
    capsys.readouterr()
    assert report.main([str(results), "--out", str(tmp_path / "out"), "--jobs", "1"]) == 0
    html = (tmp_path / "out" / "report.html").read_text()
    assert "800 draws in 4 robot x controller cells" in html
    assert "Robustness: success over uncertain worlds" in html and "no runs of the comparison grid" in html
    assert "Paper versus measured" not in html and "Not drawn" not in html
    assert (tmp_path / "out" / "report.pdf").stat().st_size > 0
    out = write_report(results, tmp_path / "out2", n_jobs=1, progress_stream=io.StringIO())
    assert [name for name, _ in out.figures] == [name for _, _, name in robustness.FIGURES]
    assert out.not_drawn == () and out.missing == ()
    with pytest.raises(NoRunsError, match="robustness study only"):
        write_report(results, tmp_path / "out3", baseline_dir=results, n_jobs=1, progress_stream=io.StringIO())
    assert not (tmp_path / "out3" / "report.html").exists()


def test_a_directory_with_neither_runs_nor_a_study_is_refused(tmp_path, capsys):
    from lt.stages import report

    assert report.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no complete runs" in err and "no robustness study" in err


def test_the_section_states_what_the_study_found():
    rows = _rows()
    text = robustness.robustness_blocks(_data(rows), {})[1].text
    # Both "a" cells tie at 100 %, and both are named; 50 of 50 has the interval [0.929, 1].
    assert ("The highest success rate, 100 %, is 3sps a's (92.9-100.0 %, 50 of 50 draws) and 6pus a's "
            "(92.9-100.0 %, 50 of 50 draws).") in text
    # Level below 0.2 is draws 0-9: "a" always in lock, "b" in lock 1 - level of the time (median 0.9).
    assert "median time in lock of the draws that finished is 90-100 % across the cells" in text
    assert "against the 99 % that success needs" in text
    # The amplitude 2 level[49 - i] is below 0.5 for draws 38-49: "a"'s 12 per robot; "b" succeeds only on 0-19.
    assert "24 of the 140 successes had the floor vibration below 0.5 x its nominal amplitude" in text
    nothing = robustness.robustness_blocks(_data(rows.assign(success=False)), {})[1].text
    hi = binomtest(0, 50).proportion_ci(method="exact").high
    assert nothing.startswith(f"No draw of any cell succeeded; the cells' 95 % intervals reach up to "
                              f"{100 * hi:.3g} %.")
    assert "successes had" not in nothing


def test_the_answer_gives_each_cells_interval_to_a_tenth_of_a_percent():
    from lt.report.answer import _question_robust

    rows = pd.DataFrame({"robot": "6pus", "ctrl": np.repeat(["ctc", "pid"], 1000), "status": "ok",
                         "success": np.r_[np.arange(1000) < 3, np.zeros(1000, bool)], "miss_rms_mm": 1.0})
    data = SimpleNamespace(robustness=rows, results_dir="results")
    ranked = pd.DataFrame({"robot": ["6pus"], "ctrl": ["ctc"]})
    text = _question_robust(data, None, {"ranked": ranked})[0].text
    three = binomtest(3, 1000).proportion_ci(method="exact")
    none = binomtest(0, 1000).proportion_ci(method="exact")
    assert (f"6pus/ctc (the choice above) holds lock in 3 of 1000 draws (0.3 %, 95 % interval "
            f"{100 * three.low:.1f}-{100 * three.high:.1f} %" in text)
    assert f"6pus/pid holds lock in 0 of 1000 draws (0 %, 95 % interval 0.0-{100 * none.high:.1f} %" in text
    assert "0.0-0.4 %" in text and text.index("6pus/ctc") < text.index("6pus/pid")


def _independent_rows() -> pd.DataFrame:
    """2 robots x 2 controllers x 200 draws of independent parameters; the wrist's time in
    lock falls with the link-length error, the 6-PUS's with the vibration amplitude."""
    rng = np.random.default_rng(11)
    frames = []
    for robot, driver in (("3sps", "p_geometry_mm"), ("6pus", "p_dist_amp_scale")):
        for ctrl in ("a", "b"):
            n = 200
            p = {"p_geometry_mm": rng.uniform(0, 0.05, n), "p_dist_amp_scale": rng.uniform(0, 2, n),
                 "p_mass_scale": rng.uniform(0.7, 1.3, n)}
            lock = np.clip(1.0 - p[driver] / p[driver].max() + 0.05 * rng.normal(size=n), 0, 1)
            frames.append(pd.DataFrame({"robot": robot, "ctrl": ctrl, "task": "tracking", "draw": np.arange(n),
                                        "level": rng.uniform(0, 1, n), "status": "ok", "success": lock > 0.99,
                                        "lock_fraction": lock, "lock_fraction_required": 0.99, **p}))
    return pd.concat(frames, ignore_index=True)


def test_the_sensitivity_figure_shows_every_cells_partial_rank_correlation():
    from lt.robust import stats

    rows = _independent_rows()
    fig = robustness.sensitivity_figure(_data(rows))
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["platform mass", "link-length error",
                                                            "vibration amplitude"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["3sps a", "3sps b", "6pus a", "6pus b"]
    table = stats.sensitivity(rows).set_index(["robot", "ctrl", "parameter"])["prcc"]
    shown = {(round(t.get_position()[1]), round(t.get_position()[0])): t.get_text() for t in ax.texts}
    cells = [("3sps", "a"), ("3sps", "b"), ("6pus", "a"), ("6pus", "b")]
    for i, cell in enumerate(cells):
        for j, parameter in enumerate(("mass_scale", "geometry_mm", "dist_amp_scale")):
            assert shown[(i, j)] == f"{table[(*cell, parameter)]:.2f}"
    assert robustness.sensitivity_figure(_data(rows.drop(columns="lock_fraction"))) is None
    # _rows' parameters are functions of the level, so no partial correlation is defined there.
    assert robustness.sensitivity_figure(_data(_rows())) is None


def _named(robot, label, name, table):
    values = table[(table["robot"] == robot) & (table["parameter"] == name)]["prcc"]
    low, high = fmt(values.min(), 2), fmt(values.max(), 2)
    span = low if low == high else f"{low} to {high}"
    return f"for the {robot}, the {label} ({name}, partial rank correlation {span}) in 2 of its 2 cells"


def test_the_findings_name_the_parameter_each_robot_depends_on():
    from lt.robust import stats

    rows = _independent_rows()
    text = robustness.robustness_blocks(_data(rows), {})[1].text
    table = stats.sensitivity(rows)
    assert _named("3sps", "link-length error", "geometry_mm", table) in text
    assert _named("6pus", "vibration amplitude", "dist_amp_scale", table) in text


def test_a_cell_counts_only_where_its_strongest_parameter_is_significant():
    # Three parameters per cell: the Bonferroni bound is 0.05 / 3 = 0.0167.
    def cell(robot, ctrl, top, p_value):
        return [{"robot": robot, "ctrl": ctrl, "parameter": name, "n": 100, "prcc": r, "p_value": p}
                for name, r, p in ((top, -0.5, p_value), ("mass_scale", 0.1, 0.3), ("noise_scale", 0.05, 0.6))]

    table = pd.DataFrame(cell("3sps", "a", "geometry_mm", 0.001) + cell("3sps", "b", "dist_amp_scale", 0.02)
                         + cell("6pus", "a", "com_offset_mm", 0.03) + cell("6pus", "b", "com_offset_mm", 0.017))
    text = robustness.limiting_parameters(table)
    assert ("for the 3sps, the link-length error (geometry_mm, partial rank correlation -0.5) in 1 of its 2 "
            "cells") in text
    assert ("for the 6pus, no parameter clearly (in none of its 2 cells is the largest partial rank correlation "
            "significant at 5 %)") in text
    # Two parameters strongest in as many cells are both named, in order of name.
    table = pd.DataFrame(cell("3sps", "a", "geometry_mm", 0.001) + cell("3sps", "b", "dist_amp_scale", 0.001))
    assert ("the vibration amplitude (dist_amp_scale, partial rank correlation -0.5) and, as often, the link-length "
            "error (geometry_mm, partial rank correlation -0.5) in 1 of its 2 cells") in \
        robustness.limiting_parameters(table)


def test_the_answer_says_what_the_time_in_lock_depends_on():
    from lt.report.answer import _question_robust

    rows = _independent_rows()
    from lt.robust import stats

    text = _question_robust(_data(rows), None, {"ranked": pd.DataFrame({"robot": [], "ctrl": []})})[0].text
    table = stats.sensitivity(rows)
    assert "The time in lock depends most on: " + _named("3sps", "link-length error", "geometry_mm", table) in text
    assert _named("6pus", "vibration amplitude", "dist_amp_scale", table) in text


def test_an_incomplete_study_says_which_cells_lack_draws():
    from lt.report.answer import _question_robust

    rows = _rows().assign(study_draws=50)
    complete = robustness.robustness_blocks(_data(rows), {})
    assert not any("incomplete" in getattr(b, "text", "") for b in complete)
    # A stopped study: 3sps b has 20 of its 50 draws, 6pus a none of the last 10.
    short = rows[~(((rows["robot"] == "3sps") & (rows["ctrl"] == "b") & (rows["draw"] >= 20))
                   | ((rows["robot"] == "6pus") & (rows["ctrl"] == "a") & (rows["draw"] >= 40)))]
    blocks = robustness.robustness_blocks(_data(short), {})
    warn = blocks[1]
    assert warn.kind == "warn"
    assert warn.text.startswith("The study is incomplete: 2 of its 4 cells hold fewer draws than it has "
                                "(3sps b: 20 of 50; 6pus a: 40 of 50).")
    answer = _question_robust(_data(short), None, {"ranked": pd.DataFrame({"robot": [], "ctrl": []})})[0].text
    assert "3sps/b holds lock in 20 of 20 draws" in answer and "The study is incomplete" in answer
    # Rows written before the column existed say nothing of the study's size.
    assert robustness.incomplete(short.drop(columns="study_draws")) == ""
    # A cell with no rows at all (every one of its jobs failed) is named as holding none.
    gone = rows[~((rows["robot"] == "6pus") & (rows["ctrl"] == "b"))]
    assert robustness.incomplete(gone).startswith("The study is incomplete: 1 of its 4 cells hold fewer draws than "
                                                  "it has (6pus b: 0 of 50).")
    # One robot with one controller has no other cell to miss.
    alone = rows[(rows["robot"] == "3sps") & (rows["ctrl"] == "a")]
    assert robustness.incomplete(alone) == ""


def test_the_study_sentence_lists_what_the_draws_vary_and_what_they_leave_out():
    rows = _rows()
    rows.loc[rows["robot"] == "6pus", "p_mass_scale"] = np.nan
    text = robustness.robustness_blocks(_data(rows), {})[0].text
    assert "Each draw is an uncertain world (platform mass and vibration amplitude); left out where it changes " \
           "nothing: platform mass for the 6pus." in text
    assert "The controller keeps the nominal robot it was tuned for" in text


def test_the_maps_are_not_drawn_for_a_study_without_a_floor_vibration():
    rows = _rows().assign(p_dist_amp_scale=np.nan)
    assert robustness.map_figure(_data(rows)) is None
    assert robustness.map_figure(_data(_rows())) is not None
