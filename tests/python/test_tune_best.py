"""The tuner's best trial: the lowest-J trial that meets every constraint, for every sampler
(tune.trials.best_trial; the progress line, best.toml, best.md and the command's last line use it)."""

from __future__ import annotations

from typing import Any

import pytest

optuna = pytest.importorskip("optuna")

from quav_harness.tune.trials import best_text, best_trial  # noqa: E402


def _study(trials: list[tuple[float, bool]], constrained: bool = False) -> Any:
    """A study of completed trials (J, feasible), as the tuner stores them; ``constrained`` also
    records Optuna's constraints (what --sampler tpe does), CMA-ES records none."""
    from optuna.distributions import FloatDistribution
    from optuna.trial import create_trial

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.CmaEsSampler(seed=0))
    for i, (j, ok) in enumerate(trials):
        system_attrs = {"constraints": [-1.0 if ok else 1.0]} if constrained else {}
        study.add_trial(create_trial(value=j, params={"k": 0.1 * (i + 1)},
                                     distributions={"k": FloatDistribution(0.0, 1.0)},
                                     user_attrs={"feasible": ok, "margin": 0.0}, system_attrs=system_attrs))
    return study


@pytest.mark.parametrize("constrained", [False, True], ids=["cmaes", "tpe"])
def test_best_is_the_lowest_feasible_trial_even_when_an_infeasible_one_scores_lower(constrained: bool) -> None:
    # GIVEN a study whose lowest J (trial #1, J 0.5) violates a constraint, and feasible trials #0 and #2
    study = _study([(3.0, True), (0.5, False), (2.0, True)], constrained)
    # WHEN the tuner asks for the best trial and writes its progress line
    best = best_trial(study)
    # THEN it is the lowest J among the feasible trials (#2), not the infeasible minimum,
    # and the progress line does not say "no feasible trial yet"
    assert best.number == 2 and best.value == 2.0
    assert best_text(study) == "best #2 J = 2"


def test_with_no_feasible_trial_the_lowest_j_is_best_and_says_so() -> None:
    # GIVEN a study in which no trial meets the constraints
    study = _study([(3.0, False), (1.5, False)])
    # WHEN the best trial is asked for
    # THEN the lowest J (which carries the constraint penalty) is best, marked as not feasible
    assert best_trial(study).number == 1
    assert best_text(study) == "best #1 J = 1.5 (no feasible trial yet)"


def test_ties_go_to_the_earlier_trial_and_an_empty_study_has_no_best() -> None:
    # GIVEN two feasible trials with the same J, and a study without complete trials
    # THEN the earlier one is best, and the empty study has none
    assert best_trial(_study([(1.0, True), (1.0, True)])).number == 0
    empty = _study([])
    assert best_trial(empty) is None and best_text(empty) == "no complete trial yet"
