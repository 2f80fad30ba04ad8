"""The refactored code reproduces the metrics of the code before it (``tests/reference_grid.py``).

The reference file was written by commit 6f817d8 (before the single-loop refactor) over
a reduced grid: both robots, every controller, regulation and tracking with and without
the floor vibration, the 6-PUS circle, and base motion. Every ``rmse_*`` and
``settling_time_*`` must agree within 1e-9 relative, and every status exactly.
"""

import json
import math

import pytest

from reference_grid import REFERENCE, case_id, grid, measure

EXPECTED = json.loads(REFERENCE.read_text())
RTOL = 1e-9


def test_reference_covers_the_grid():
    assert sorted(EXPECTED) == sorted(case_id(c) for c in grid())


@pytest.mark.parametrize("case", grid(), ids=case_id)
def test_metrics_match_the_reference(case):
    expected = EXPECTED[case_id(case)]
    got = measure(case)
    assert got["status"] == expected["status"]
    assert sorted(got) == sorted(expected)
    for key, want in expected.items():
        if key == "status":
            continue
        have = got[key]
        if want is None:
            assert have is None, f"{key}: expected NaN, got {have}"
        else:
            assert have is not None and math.isclose(have, want, rel_tol=RTOL, abs_tol=0.0), f"{key}: {have} != {want}"
