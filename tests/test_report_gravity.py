"""The report's gravity section, on real runs of the 6-PUS under F-PD and CTC."""

import pytest

from lt.config import compose
from lt.report.data import load_report_data
from lt.report.document import Paragraph, Table
from lt.report.gravity import gravity_blocks
from lt.stages.run import run

COMMON = ["robot=6pus", "task=circle", "disturbance=floor_5hz", "task.duration=2.5", "metrics.transient_s=1.5"]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("gravity") / "paper"
    for ctrl, gravity in (("fpd", "model"), ("fpd", "feedforward"), ("ctc", "model")):
        run(compose([*COMMON, f"ctrl={ctrl}", f"gravity={gravity}", f"results_dir={out}"]))
    return out


def test_other_sections_keep_one_run_per_cell(results):
    data = load_report_data(results)
    assert set(data.runs["gravity"]) == {"model"} and len(data.runs) == 2
    assert len(data.gravity_runs) == 3 and set(data.configs) == set(data.runs["run_id"])


@pytest.mark.slow
def test_fpd_sags_under_its_weight_and_the_feedforward_lifts_it(results):
    data = load_report_data(results)
    runs = data.gravity_runs
    fpd = runs[runs["ctrl"] == "fpd"].set_index("gravity")
    # A PD without integral holds the 56.7 N platform only through a steady error (z low).
    assert fpd.loc["model", "mean_error_after_z"] > 0.01
    assert abs(fpd.loc["feedforward", "mean_error_after_z"]) < fpd.loc["model", "mean_error_after_z"] / 2
    blocks = gravity_blocks(data)
    table = next(b for b in blocks if isinstance(b, Table))
    assert [r[3].text for r in table.rows] == ["fpd"], "only the controller run under both treatments"
    assert table.rows[0][-1].text not in ("", "n/a")
    text = " ".join(b.text for b in blocks if isinstance(b, Paragraph))
    assert "sits" in text and "below its reference" in text and "56.7 N" in text
    assert "the sag is gravity's" in text


def test_one_treatment_points_at_the_experiment(results, tmp_path):
    data = load_report_data(results)
    single = type(data)(data.results_dir, data.experiment, data.runs, data.configs)
    blocks = gravity_blocks(single)
    assert len(blocks) == 1 and "experiment=gravity" in blocks[0].text
