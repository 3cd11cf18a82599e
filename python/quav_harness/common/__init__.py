"""Helpers every command shares, one of each: argument types and the one-line parser
(:mod:`~quav_harness.common.cli_args`); where a study's work runs, local threads or a
Dask cluster (:mod:`~quav_harness.common.cluster`); the reports' markdown tables and number
formatters (:mod:`~quav_harness.common.markdown`); the one class of bad input
(:mod:`~quav_harness.common.errors`).

Imports nothing else from ``quav_harness`` (the bottom of the package).
"""
