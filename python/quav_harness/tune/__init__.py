"""Tuning the gains over several scenarios with Optuna (docs/tuning.md).

- :mod:`~quav_harness.tune.space`: the search space (which gains, ranges, log scale) and presets;
- :mod:`~quav_harness.tune.objective`: the score of a trial's flights (terms, constraints);
- :mod:`~quav_harness.tune.flights`: the scenarios prepared for tuning, a trial's flights and score;
- :mod:`~quav_harness.tune.trials`: settings, storage, sampler, one trial flown and recorded;
- :mod:`~quav_harness.tune.study`: the study (create or resume, run the trials);
- :mod:`~quav_harness.tune.outputs`: best.toml, best.md, trials.csv, summary.json, pareto.png;
- :mod:`~quav_harness.tune.command`: ``quav-harness tune`` (arguments, option checks, --evaluate).

Imports :mod:`quav_harness.studies` (the Monte Carlo term's draws), :mod:`quav_harness.reproduce`, :mod:`quav_harness.scenario` and :mod:`quav_harness.common`.
"""
