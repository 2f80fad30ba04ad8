"""Robustness at scale: Monte Carlo over uncertain worlds, batched inside jobs.

``draws`` (what a draw perturbs, per-draw seeding), ``world`` (a draw applied to the
nominal experiment), ``batch`` (one Parquet file per batch, resume) and ``stats``
(exact intervals, percentiles, degradation curves, a 2-D success map).
"""
