"""One trial of a tuning study: the settings, the Optuna storage and sampler, and a trial flown
and recorded (the unit a local thread or a Dask worker runs, :func:`run_trial_task`).
"""

from __future__ import annotations

import dataclasses
import functools
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quav_harness.common.cli_args import number, out_dir
from quav_harness.common.jsonio import json_safe
from quav_harness.scenario.schema import ScenarioError
from quav_harness.tune.flights import FlightDiverged, TuneError, TuneScenario, evaluate_gains
from quav_harness.tune.objective import Objective, TrialEval
from quav_harness.tune.space import DEFAULT_SPACE, Param, overlay_from_values

__all__ = ['TuneSettings', 'StudyOutcome', 'storage_url', 'open_storage', 'make_sampler', 'record_constraints', 'best_trial', 'best_text', 'TrialTask', 'TrialReport', 'run_trial_task']

# --------------------------------------------------------------------------------------
# Study
# --------------------------------------------------------------------------------------


@dataclass
class TuneSettings:
    scenarios: list[TuneScenario]
    objective: Objective = field(default_factory=Objective)
    space: tuple[Param, ...] = DEFAULT_SPACE
    trials: int = 200
    jobs: int = 0                      #: 0 = os.cpu_count()
    study_name: str = "quavctl-tune"
    storage: str | None = None         #: None = sqlite:///<out>/study.db
    out_dir: Path = Path("tuning")
    sampler: str = "cmaes"
    seed: int = 0
    timeout_s: float | None = None
    start: Path | None = None          #: a preset flown early; CMA-ES starts from it
    sigma0: float | None = None        #: CMA-ES initial step in the [0, 1]-scaled space (default 1/6)
    quiet: bool = False
    command: str = ""
    scheduler: str | None = None       #: Dask scheduler address or "local" (None: local threads)
    batch: int = 0                     #: trials asked per round (0: asynchronous threads; Dask default 8)


@dataclass
class StudyOutcome:
    study: Any
    baseline: dict[str, Any] | None
    n_new: int
    wall_s: float
    best_path: Path | None
    interrupted: bool = False


def storage_url(settings: TuneSettings) -> str:
    """The study's Optuna storage: ``--storage``, else ``sqlite:///<out>/study.db``."""
    if settings.storage:
        return settings.storage
    return f"sqlite:///{(settings.out_dir / 'study.db').resolve()}"


def open_storage(url: str) -> Any:
    """An Optuna RDB storage (:func:`_storage_class`); TuneError (one line) if it cannot be opened."""
    try:
        return _storage_class()(url)
    except Exception as exc:  # noqa: BLE001 - sqlalchemy raises many kinds
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise TuneError(f"cannot open the storage URL {url!r}: {text}") from None


@functools.cache
def _storage_class() -> Any:
    """Optuna's RDBStorage with its trial state changes one at a time in this process.

    Optuna pops an enqueued trial (the centre, ``--start``) by a check-and-set of its state,
    WAITING -> RUNNING, which SQLite does not lock (no ``SELECT ... FOR UPDATE``): two threads
    of ``study.optimize(n_jobs=2)`` asking at once got the same trial in 16 of 40 tries, and the
    second one failed the study ("Cannot tell a COMPLETE trial"). Serialised, none did.
    """
    import optuna

    class LockedRDBStorage(optuna.storages.RDBStorage):
        _state_lock = threading.Lock()

        def set_trial_state_values(self, trial_id: int, state: Any, values: Any = None) -> bool:
            with self._state_lock:
                return bool(super().set_trial_state_values(trial_id, state, values))

    return LockedRDBStorage


def make_sampler(kind: str, seed: int, x0: Mapping[str, float] | None = None, sigma0: float | None = None) -> Any:
    """CMA-ES (mean ``x0`` and step ``sigma0`` in the [0, 1]-scaled space when given) or constrained TPE."""
    import warnings

    import optuna

    if kind == "cmaes":
        kw: dict[str, Any] = {}
        if x0 is not None:
            kw["x0"] = dict(x0)
        if sigma0 is not None:
            kw["sigma0"] = float(sigma0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # x0/sigma0 are deprecated in Optuna 4.9 (still supported in 5)
            try:
                return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=0, warn_independent_sampling=False,
                                                    **kw)
            except TypeError:  # an Optuna without x0/sigma0: start at the centre
                return optuna.samplers.CmaEsSampler(seed=seed, n_startup_trials=0, warn_independent_sampling=False)
    if kind == "tpe":
        # constrained TPE: each trial's constraints are set on it (record_constraints), Optuna 5's
        # Trial.set_constraint (constraints_func is deprecated since Optuna 5.0)
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, n_startup_trials=10)
    raise TuneError(f"--sampler = {kind!r} is not allowed: choose 'cmaes' or 'tpe'")


def record_constraints(trial: Any, ev: TrialEval | None) -> None:
    """Set the trial's constraints for constrained TPE (``Trial.set_constraint``; feasible
    when every value is <= 0): each constraint's usage - 1, or 1 for a pruned trial (no flight
    scored; as infeasible as a constraint used twice over)."""
    if ev is None:
        trial.set_constraint("pruned", 1.0)
        return
    for f in ev.flights:
        for k, u in f.usage.items():
            trial.set_constraint(f"{f.scenario}:{k}", float(u) - 1.0)


def best_trial(study: Any) -> Any:
    """The study's best trial, or None before any trial completes: the completed trial of lowest J
    among those that meet every constraint (user attribute ``feasible``), the earlier one on a tie;
    when no completed trial is feasible, the completed trial of lowest J (J carries the constraint
    penalty).

    The same rule for every sampler: Optuna's ``study.best_trial`` honours the constraints only
    where they were recorded (``--sampler tpe``), so with CMA-ES it was the lowest J whether or not
    the trial met the constraints. The progress line, best.toml, best.md and the last line all use it.
    """
    from optuna.trial import TrialState

    complete = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if t.value is not None]
    feasible = [t for t in complete if t.user_attrs.get("feasible", True)]
    pool = feasible or complete
    return min(pool, key=lambda t: (t.value, t.number)) if pool else None


def best_text(study: Any) -> str:
    """The progress line's note on the best trial so far."""
    b = best_trial(study)
    if b is None:
        return "no complete trial yet"
    feasible = "" if b.user_attrs.get("feasible", True) else " (no feasible trial yet)"
    return f"best #{b.number} J = {b.value:.4g}{feasible}"


def _distributions(space: Sequence[Param]) -> dict[str, Any]:
    from optuna.distributions import FloatDistribution

    return {p.name: FloatDistribution(p.low, p.high, log=p.log) for p in space if p.fixed is None}


def _signature(settings: TuneSettings) -> dict[str, Any]:
    """What makes trials of one study comparable; a resumed study must match it."""
    return {
        "scenarios": [ts.label for ts in settings.scenarios],
        "dt": [ts.scenario.sim.dt for ts in settings.scenarios],
        "duration": [ts.scenario.sim.duration for ts in settings.scenarios],
        "disturbance": [[ts.scenario.disturbance.kind, ts.scenario.disturbance.scale] for ts in settings.scenarios],
        "relax": [ts.relax for ts in settings.scenarios],
        "objective": json_safe(dataclasses.asdict(settings.objective)),
        "space": [[p.name, p.low, p.high, p.log, p.fixed] for p in settings.space],
    }


def _trial_attrs(ev: TrialEval) -> dict[str, Any]:
    # Per (scenario, term) values and ratios and per constraint usage, for the CSV and the Pareto plot.
    ratios = {f"{f.scenario}:{k}": r for f in ev.flights for k, r in f.ratios.items()}
    usage = {f"{f.scenario}:{k}": u for f in ev.flights for k, u in f.usage.items()}
    return {
        "margin": ev.margin, "worst": ev.worst, "worst_term": ev.worst_term, "violation": ev.violation,
        "binding_constraint": ev.binding_constraint, "max_usage": ev.max_usage, "feasible": ev.feasible,
        "values": json_safe(ev.flat()), "ratios": json_safe(ratios), "usage": json_safe(usage),
        "constraints": [u - 1.0 for u in usage.values()],
    }


def _eval_dict(ev: TrialEval) -> dict[str, Any]:
    return {"objective": ev.objective, **_trial_attrs(ev)}


def _short(ev: TrialEval) -> str:
    feas = "feasible" if ev.feasible else f"violates {ev.binding_constraint} (x{ev.max_usage:.3g})"
    return f"J = {ev.objective:.4g}, margin {ev.margin:+.3f} (worst {ev.worst_term} x{ev.worst:.3g}), {feas}"


@dataclass(frozen=True)
class TrialTask:
    """What a worker gets for one trial: where the study lives, the trial and the inputs of its flights."""

    storage: str
    study_name: str
    number: int
    values: dict[str, float]
    scenarios: tuple[TuneScenario, ...]
    objective: Objective
    space: tuple[Param, ...]
    constrained: bool = False  #: set the trial's constraints (--sampler tpe: record_constraints)


@dataclass(frozen=True)
class TrialReport:
    number: int
    state: str                 #: COMPLETE | PRUNED
    objective: float | None
    text: str
    wall_s: float


_STORAGES: dict[str, Any] = {}
_STORAGE_LOCK = threading.Lock()


def _shared_storage(url: str) -> Any:
    """One RDB storage per URL and process (a worker reuses its connection pool)."""
    with _STORAGE_LOCK:
        st = _STORAGES.get(url)
        if st is None:
            st = _STORAGES[url] = open_storage(url)
        return st


def run_trial_task(task: TrialTask) -> TrialReport:
    """Fly one trial on a worker and record it in the shared storage (idempotent: a trial
    finished already, e.g. by a worker that died after telling, is reported, not flown again)."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = _shared_storage(task.storage)
    study = optuna.load_study(study_name=task.study_name, storage=storage)
    trial_id = storage.get_trial_id_from_study_id_trial_number(storage.get_study_id_from_name(task.study_name),
                                                               task.number)
    done = storage.get_trial(trial_id)
    if done.state.is_finished():
        return TrialReport(task.number, done.state.name, done.value, "already recorded", 0.0)
    t0 = time.perf_counter()
    overlay = overlay_from_values(task.values, task.space, task.scenarios[0].scenario)
    ev: TrialEval | None = None
    try:
        ev = evaluate_gains(overlay, task.scenarios, task.objective, jobs=1)
        msg = _short(ev)
    except FlightDiverged as exc:
        msg = f"pruned: {exc}"
    except ScenarioError as exc:
        msg = f"pruned: gains rejected: {exc}"
    if task.constrained:
        record_constraints(optuna.trial.Trial(study, trial_id), ev)
    if ev is not None:
        for k, v in _trial_attrs(ev).items():
            storage.set_trial_user_attr(trial_id, k, v)
        study.tell(task.number, ev.objective)
        return TrialReport(task.number, "COMPLETE", ev.objective, msg, time.perf_counter() - t0)
    storage.set_trial_user_attr(trial_id, "pruned_reason", msg)
    storage.set_trial_user_attr(trial_id, "constraints", [1.0])
    study.tell(task.number, state=TrialState.PRUNED)
    return TrialReport(task.number, "PRUNED", None, msg, time.perf_counter() - t0)


