"""Tuning the gains over several scenarios with Optuna (docs/tuning.md).

- :mod:`~quav_harness.tune.space`: the search space (which gains, ranges, log scale) and presets;
- :mod:`~quav_harness.tune.objective`: the score of a trial's flights (terms, constraints);
- :mod:`~quav_harness.tune.study`: the study, evaluation and ``quav-harness tune``.

Imports :mod:`quav_harness.reproduce`, :mod:`quav_harness.scenario` and :mod:`quav_harness.common`.
"""
