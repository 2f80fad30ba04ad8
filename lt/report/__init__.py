"""The report stage: comparison tables, claims, figures and the HTML/PDF report.

``write_report(results_dir, out_dir)`` builds ``report.html`` and ``report.pdf`` from a
results directory (``lt-report``); ``lt.report.thresholds`` checks runs against bounds
(``lt-check``). Modules: ``data`` (reading runs), ``setup`` (configs and command
lines), ``tables``, ``claims``, ``figures``, ``animation``, ``document`` (the report as
data), ``html`` and ``pdf`` (the two renderers), ``build`` (assembly).
"""

from __future__ import annotations

__all__ = ["NoRunsError", "build_document", "load_report_data", "write_report"]


def __getattr__(name):
    # Lazy: importing lt.report must not pull in matplotlib (nothing runs at import time).
    if name in ("write_report", "build_document"):
        from lt.report import build

        return getattr(build, name)
    if name in ("load_report_data", "NoRunsError"):
        from lt.report import data

        return getattr(data, name)
    raise AttributeError(f"module 'lt.report' has no attribute {name!r}")
