"""Print and store the summary tables of a robustness study (``lt.robust.summary``).

    python pipelines/robustness_summary.py results/robustness
"""

import sys

import pandas as pd

from lt.robust.summary import write_summary

if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with pd.option_context("display.width", 160, "display.max_columns", 20, "display.precision", 3):
        for name, table in write_summary(sys.argv[1]).items():
            print(f"\n{name}\n{table.to_string(index=False)}")
