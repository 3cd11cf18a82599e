"""``quav-harness tune``: robust gain tuning over several scenarios at once, with Optuna.

    quav-harness tune SCENARIO.toml [SCENARIO.toml ...] [--trials N] [--jobs J] [--study NAME]
                      [--storage URL] [--out DIR] [--sampler cmaes|tpe] [--seed S] [--timeout S]
                      [--objective FILE] [--space FILE] [--bound NAME=LO:HI] [--fix NAME=V]
                      [--start PRESET] [--dt DT] [--duration S] [--disturbance KIND]
                      [--disturbance-scale K] [--evaluate [PRESET]] [--scheduler ADDRESS] [--batch B]
                      [--quiet]

Every trial flies each scenario with the ASMC + ARSMC controller and one set of
gains (:mod:`quav_harness.tune.space`), as one batch in summary mode (no recording
kept), and scores the flights together (:mod:`quav_harness.tune.objective`): the
objective is the worst ratio value/target over every scenario and accuracy
term, plus a penalty for constraint excess. A trial whose flight diverges is
*pruned*. Trials run in parallel threads (``quavctl.simulate`` releases the
GIL), or, with ``--scheduler`` (or ``--batch``), in rounds of B trials asked by the
client and flown on Dask workers (or local threads), each worker recording its trial
in the shared storage; the client waits for a round before asking the next, so a
seed and B give the same study on any cluster (docs/scale.md). The study lives in an Optuna storage: by default ``sqlite:///DIR/study.db``,
so a study can be resumed (run the same command again) and inspected; any RDB
URL (``postgresql://...``) lets several machines work on one study.

The study's first trial is the centre of the search space (the physics-based
first guess); the scenarios' own gains (the paper's Table 2 in the shipped
cases) are scored once as the *baseline*. At the end DIR holds ``best.toml``
(a preset: the best gains as a partial scenario), ``best.md`` (its scores),
``trials.csv``, ``summary.json`` and ``pareto.png``.

``--evaluate [PRESET]`` flies the scenarios once with the preset (or, without
one, their own gains) and prints the scores; nothing is tuned.

Exit status: 0 done, 1 a flight failed unexpectedly or Optuna (or Dask for
--scheduler) is missing, 2 bad input (no scenario, a bad scenario/objective/space
file, bad bounds, a storage URL that cannot be opened): one line on stderr; 130
Ctrl-C (the running trials finish and the outputs are written).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import dataclasses
import functools
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quav_harness.common.cli_args import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    MissingDependency,
    add_jobs,
    add_quiet,
    exit_codes,
    number,
    out_dir,
    resolve_jobs,
)
from quav_harness.common.progress import Progress
from quav_harness.common.jsonio import json_safe, write_json
from quav_harness.common.cluster import ClusterError, Executor, map_items, open_executor, require_dask
from quav_harness.scenario.schema import (
    DISTURBANCE_KINDS,
    Scenario,
    ScenarioError,
    apply_preset,
    builtin_scenario,
    load_partial,
    load_scenario,
    overlay_scenario,
    resolve_preset,
    resolve_scenario,
    to_sim_config,
)
from quav_harness.tune.objective import (
    CONSTRAINTS,
    TERMS,
    UNITS,
    FlightEval,
    Objective,
    ObjectiveError,
    TrialEval,
    aggregate,
    load_objective,
    measure_flight,
    measure_summary,
    monte_carlo_flight,
    summary_params,
)
from quav_harness.studies.robustness import StudySettings, draw_samples, fly_draws
from quav_harness.tune.space import (
    DEFAULT_SPACE,
    Param,
    SpaceError,
    apply_bound_args,
    apply_fix_args,
    fixed_controller_settings,
    flat_items,
    load_space,
    merge_overlays,
    outside_space,
    overlay_from_values,
    preset_toml,
    values_from_scenario,
)

__all__ = [
    "TuneError",
    "TuneScenario",
    "FlightDiverged",
    "prepare_scenarios",
    "fly_gains",
    "evaluate_gains",
    "TuneSettings",
    "StudyOutcome",
    "run_study",
    "best_trial",
    "record_constraints",
    "check_conflicts",
    "write_outputs",
    "evaluation_markdown",
    "setup_parser",
    "run",
    "CONTROLLER",
]

#: The law the tuner tunes (the paper's controller 3).
CONTROLLER = "asmc-arsmc"
#: Columns the objective reads.
_COLUMNS = ("t", "x", "y", "z", "x_d", "y_d", "z_d", "phi", "theta", "psi", "phi_cmd", "theta_cmd", "psi_d",
            "m", "m_hat", "U1", "U2", "U3", "U4", "dist_z")



class TuneError(ValueError):
    """Invalid tuning input (one line)."""


class FlightDiverged(RuntimeError):
    def __init__(self, scenario: str, t: float | None, reason: str) -> None:
        self.scenario, self.time, self.reason = scenario, t, reason
        at = "n/a" if t is None else f"{t:.3f}"
        super().__init__(f"{scenario} diverged at t = {at} s ({reason})")


@dataclass(frozen=True)
class TuneScenario:
    """A scenario prepared for tuning flights: step-rate recording, pruning limits, overrides."""

    label: str
    source: str
    scenario: Scenario
    gravity: float
    relax: float = 1.0  #: accuracy ratios are divided by this (``--relaxed``: targets relax times looser)


def _builtin_or_file(arg: str) -> Scenario:
    """A scenario argument: a file, or a shipped case or hold-out by name (schema.resolve_scenario)."""
    p = Path(arg)
    if not p.exists() and p.name.removesuffix(".toml") in ("case1", "case2", "case3"):
        return builtin_scenario(int(p.name.removesuffix(".toml")[-1]))  # parsed once per process
    return load_scenario(resolve_scenario(arg))


def _relaxed_factor(arg: str, default: float) -> tuple[str, float]:
    """``FILE.toml@K`` -> (FILE.toml, K); a bare file takes ``default`` (--relax)."""
    path, at, k = arg.rpartition("@")
    if not at or Path(arg).exists():
        return arg, default
    try:
        factor = float(k)
    except ValueError:
        raise TuneError(f"--relaxed {arg}: the factor after '@' must be a number >= 1") from None
    if not (math.isfinite(factor) and factor >= 1):
        raise TuneError(f"--relaxed {arg}: factor {factor:g} is outside the allowed range [1, inf)")
    return path, factor


def prepare_scenarios(
    paths: Sequence[str],
    objective: Objective,
    dt: float | None = None,
    duration: float | None = None,
    disturbance: str | None = None,
    disturbance_scale: float | None = None,
    relaxed: Sequence[str] = (),
    relax: float = 1.0,
) -> list[TuneScenario]:
    """Load the scenarios (paths, or ``case1``..``case3`` for the shipped ones) for tuning flights.

    ``relaxed`` scenarios are flown after ``paths`` and scored against targets ``relax``
    times looser (their accuracy ratios divided by ``relax``; constraints and pruning as
    for every flight): e.g. 50 ms of motor lag, where the paper's claims are out of reach
    but the gains must still fly well. ``FILE.toml@K`` gives one file its own factor K;
    the objective's ``[relaxed]`` table caps the factor per term (:meth:`Objective.relax_of`).
    Raises TuneError for an empty list or a bad factor and ScenarioError for a bad file.
    """
    if not paths:
        raise TuneError("no scenario given: list at least one SCENARIO.toml (or case1, case2, case3)")
    if dt is not None and not (math.isfinite(dt) and 0 < dt <= 0.01):
        raise TuneError(f"--dt = {dt:g} is outside the allowed range (0, 0.01]")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise TuneError(f"--duration = {duration:g} is outside the allowed range (0, inf)")
    if not (math.isfinite(relax) and relax >= 1):
        raise TuneError(f"--relax = {relax:g} is outside the allowed range [1, inf)")
    out: list[TuneScenario] = []
    seen: dict[str, int] = {}
    for arg, factor in [(a, 1.0) for a in paths] + [_relaxed_factor(a, relax) for a in relaxed]:
        sc = _builtin_or_file(arg)
        sim = sc.sim
        step = sim.dt if dt is None else dt
        sim = dataclasses.replace(sim, dt=step, record_interval=step,
                                  duration=sim.duration if duration is None else duration)
        lim = sc.limits
        lim = dataclasses.replace(lim, max_pos_err=min(lim.max_pos_err, objective.prune_pos_err_m),
                                  max_tilt=min(lim.max_tilt, objective.prune_tilt_rad),
                                  max_rate=min(lim.max_rate, objective.prune_rate_rad_s))
        dist = sc.disturbance
        if disturbance is not None:
            dist = dataclasses.replace(dist, kind=disturbance)
        if disturbance_scale is not None:
            dist = dataclasses.replace(dist, scale=disturbance_scale)
        sc = dataclasses.replace(sc, sim=sim, limits=lim, disturbance=dist, controllers=(CONTROLLER,))
        n = seen.get(sc.name, 0)
        seen[sc.name] = n + 1
        label = sc.name if n == 0 else f"{sc.name}-{n + 1}"
        to_sim_config(sc, CONTROLLER)  # validate before any flight
        out.append(TuneScenario(label, str(arg), sc, float(sc.vehicle.gravity), factor))
    return out


def fly_gains(ts: TuneScenario, overlay: Mapping[str, Any], objective: Objective) -> FlightEval:
    """One flight of ``ts`` with the gains of ``overlay`` (a partial scenario); FlightDiverged if it diverges."""
    import quavctl

    sc = overlay_scenario(ts.scenario, dict(overlay), "gains") if overlay else ts.scenario
    res = quavctl.simulate(to_sim_config(sc, CONTROLLER))
    if res.diverged:
        t_div = res.divergence_time
        raise FlightDiverged(ts.label, None if t_div is None else float(t_div), str(res.divergence_reason))
    cols = {c: np.array(res.column(c), dtype=float) for c in _COLUMNS}
    plant_steps, clip_steps = int(res.plant_steps), int(res.rotor_clip_steps)
    del res
    if not all(np.all(np.isfinite(v)) for v in cols.values()):
        raise FlightDiverged(ts.label, None, "non-finite recording")
    return _scored(measure_flight(cols, ts.label, ts.gravity, objective), ts, objective, plant_steps, clip_steps)


def _scored(f: FlightEval, ts: TuneScenario, objective: Objective, plant_steps: int, clip_steps: int) -> FlightEval:
    """``f`` with the rigid body's rotor-clip constraint and a --relaxed scenario's looser targets."""
    if ts.scenario.plant.model == "rigid_body":  # share of plant steps with a rotor command clipped
        share = clip_steps / plant_steps if plant_steps else 0.0
        f.constraint_values["rotor_clip"] = share
        f.usage["rotor_clip"] = share / objective.constraints.rotor_clip_max
    if ts.relax != 1.0:
        f.ratios = {k: r / objective.relax_of(k, ts.relax) for k, r in f.ratios.items()}
    return f


def evaluate_gains(overlay: Mapping[str, Any], scenarios: Sequence[TuneScenario], objective: Objective,
                   jobs: int = 1) -> TrialEval:
    """Fly every scenario with the gains and aggregate; FlightDiverged on divergence.

    The flights run as one batch on ``jobs`` C++ threads (``quavctl.simulate_batch``) in
    summary mode: the objective's numbers are reduced while each flight runs
    (:func:`~quav_harness.tune.objective.measure_summary`, equal to
    :func:`~quav_harness.tune.objective.measure_flight` on the recording), so a trial
    holds no recording. A flight with a non-finite measured value counts as diverged.
    """
    import quavctl

    configs = []
    for ts in scenarios:
        sc = overlay_scenario(ts.scenario, dict(overlay), "gains") if overlay else ts.scenario
        configs.append(to_sim_config(sc, CONTROLLER))
    summ = quavctl.simulate_batch(configs, threads=max(1, min(jobs, len(configs))),
                                  summary=summary_params(objective))
    flights = []
    for i, ts in enumerate(scenarios):
        if bool(summ["diverged"][i]):
            raise FlightDiverged(ts.label, float(summ["divergence_time"][i]), str(summ["divergence_reason"][i]))
        used = ("max_abs_pos_err_quiet", "max_abs_att_err_quiet", "max_abs_mass_err_quiet", "max_abs_m_dist_z_quiet",
                "yaw_overshoot", "max_u1", "peak_abs_u", "peak_abs_torque_late")
        vals = np.concatenate([np.ravel(np.asarray(summ[k][i], dtype=float)) for k in used]
                              + [np.asarray(summ["step_max_abs_ez"][i][: int(summ["n_steps"][i])], dtype=float)])
        if bool(summ["nonfinite_u"][i]) or np.any(np.isnan(vals)) or np.any(vals == math.inf):
            raise FlightDiverged(ts.label, None, "non-finite recording")
        flights.append(_scored(measure_summary(summ, i, ts.label, ts.gravity, objective), ts, objective,
                               int(summ["plant_steps"][i]), int(summ["rotor_clip_steps"][i])))
    if objective.monte_carlo.samples > 0:
        flights.append(fly_monte_carlo(overlay, objective, jobs))
    return aggregate(flights, objective)


def fly_monte_carlo(overlay: Mapping[str, Any], objective: Objective, jobs: int = 1) -> FlightEval:
    """The Monte Carlo term (objective.py): ``objective.monte_carlo``'s draws of the robustness
    study (quav_harness.studies.robustness), the same for every trial, flown by the ARSMC
    cascade with the trial's gains over the term's preset."""
    mc = objective.monte_carlo
    st = StudySettings(samples=mc.samples, seed=mc.seed, controllers=(CONTROLLER,), preset=mc.preset or None,
                       motor_tau_max=mc.motor_tau_max)
    recs = fly_draws(overlay, _draws(mc.samples, mc.seed, mc.motor_tau_max), st, CONTROLLER, threads=jobs)
    return monte_carlo_flight(sum(r.outcome == "flies" for r in recs), sum(r.outcome == "diverges" for r in recs),
                              len(recs), mc)


@functools.lru_cache(maxsize=4)
def _draws(n: int, seed: int, motor_tau_max: float) -> tuple[Any, ...]:
    """The term's draws, made once per process (every trial flies the same ones)."""
    return tuple(draw_samples(n, seed, motor_tau_max))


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
    if settings.storage:
        return settings.storage
    return f"sqlite:///{(settings.out_dir / 'study.db').resolve()}"


def open_storage(url: str) -> Any:
    """An Optuna RDB storage; TuneError (one line) if it cannot be opened."""
    import optuna

    try:
        return optuna.storages.RDBStorage(url)
    except Exception as exc:  # noqa: BLE001 - sqlalchemy raises many kinds
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise TuneError(f"cannot open the storage URL {url!r}: {text}") from None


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
    """The study's best trial, or None before any trial completes.

    Optuna's ``study.best_trial`` (with TPE: the lowest J among the feasible trials); when
    no completed trial is feasible (Optuna raises "No feasible trials are completed yet"),
    the completed trial of lowest J (J carries the constraint penalty).
    """
    from optuna.trial import TrialState

    try:
        return study.best_trial
    except ValueError:
        complete = [t for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) if t.value is not None]
        return min(complete, key=lambda t: (t.value, t.number)) if complete else None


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


def _run_rounds(study: Any, settings: TuneSettings, url: str, dists: Mapping[str, Any], ex: Executor,
                say: Callable[[str], None], progress: Progress) -> int:
    """Ask ``settings.batch`` trials, fly them wherever ``ex`` runs, wait for all, repeat.

    The client asks every trial, in trial-number order, only once the previous round is
    told; so the sampler sees the same history, and a seed gives the same study, whatever
    the number of workers and whichever finishes first.
    """
    done = 0
    t_start = time.perf_counter()
    while done < settings.trials:
        if settings.timeout_s is not None and time.perf_counter() - t_start > settings.timeout_s:
            break
        k = min(settings.batch, settings.trials - done)
        asked = [study.ask(fixed_distributions=dict(dists)) for _ in range(k)]
        tasks = [TrialTask(url, settings.study_name, tr.number, dict(tr.params), tuple(settings.scenarios),
                           settings.objective, tuple(settings.space), settings.sampler == "tpe") for tr in asked]

        def got(i: int, rep: TrialReport) -> None:
            nonlocal done
            done += 1
            progress.advance()
            say(f"[{done}/{settings.trials}] trial #{rep.number}: {rep.text} [{rep.wall_s:.1f} s]")

        map_items(ex, run_trial_task, tasks, got)
    return done


def run_study(settings: TuneSettings, log: Callable[[str], None] | None = None) -> StudyOutcome:
    """Create or resume the study and run ``settings.trials`` more trials (module doc)."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    settings.out_dir.mkdir(parents=True, exist_ok=True)
    for prm in settings.space:
        prm.check()
    if not any(p.fixed is None for p in settings.space):
        raise TuneError("every parameter is fixed: nothing to tune")
    if settings.trials < 0:
        raise TuneError(f"--trials = {settings.trials} is outside the allowed range [0, inf)")
    url = storage_url(settings)
    storage = open_storage(url)
    dists = _distributions(settings.space)
    start_values: dict[str, float] | None = None
    if settings.start is not None:
        sv = values_from_scenario(apply_preset(settings.scenarios[0].scenario, settings.start), settings.space)
        start_values = {k: min(max(v, dists[k].low), dists[k].high) for k, v in sv.items() if k in dists}
    sampler = make_sampler(settings.sampler, settings.seed, start_values, settings.sigma0)
    try:
        study = optuna.create_study(study_name=settings.study_name, storage=storage, sampler=sampler,
                                    direction="minimize", load_if_exists=True)
    except Exception as exc:  # noqa: BLE001
        raise TuneError(f"cannot create or load study {settings.study_name!r} in {url!r}: "
                        f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") from None
    sig = _signature(settings)
    old = study.user_attrs.get("signature")
    if old is not None and old != json_safe(sig):
        diff = [k for k in sig if json_safe(sig[k]) != old.get(k)]
        raise TuneError(f"study {settings.study_name!r} in {url} was run with other settings ({', '.join(diff)}); "
                        "use another --study name or the same scenarios, overrides, objective and space")
    progress = Progress(settings.trials, "trial", settings.quiet)
    say = log or progress.line
    base_sc = settings.scenarios[0].scenario
    jobs = settings.jobs or (os.cpu_count() or 1)

    # the scenarios' own gains, once per study
    baseline = study.user_attrs.get("baseline")
    if old is None:
        study.set_user_attr("signature", json_safe(sig))
        study.set_user_attr("command", settings.command)
        say(f"study {settings.study_name!r} created in {url}")
        t0 = time.perf_counter()
        try:
            bev = evaluate_gains({}, settings.scenarios, settings.objective, jobs)
            baseline = {"diverged": False, **_eval_dict(bev)}
            say(f"baseline (the scenarios' own gains): {_short(bev)} [{time.perf_counter() - t0:.1f} s]")
        except FlightDiverged as exc:
            baseline = {"diverged": True, "objective": None, "reason": str(exc)}
            say(f"baseline (the scenarios' own gains): {exc}")
        study.set_user_attr("baseline", baseline)
        centre = {p.name: p.centre for p in settings.space if p.fixed is None}
        study.enqueue_trial(centre, user_attrs={"origin": "centre of the search space (physics first guess)"})
        if start_values is not None:
            study.enqueue_trial(start_values, user_attrs={"origin": f"--start {settings.start}"})
    else:
        n_done = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))
        say(f"study {settings.study_name!r} resumed from {url}: {n_done} finished trials")

    if settings.scheduler is not None or settings.batch > 0:
        if settings.batch <= 0:
            settings = dataclasses.replace(settings, batch=8)
        t_start = time.perf_counter()
        with open_executor(settings.scheduler, jobs) as ex:
            say(f"trials in rounds of {settings.batch} on {ex.description}")
            n_new = _run_rounds(study, settings, url, dists, ex, say, progress)
        progress.close()
        wall = time.perf_counter() - t_start
        best_path = write_outputs(study, settings, baseline, wall)
        return StudyOutcome(study, baseline, n_new, wall, best_path, False)

    lock = threading.Lock()
    stop = threading.Event()
    counter = {"started": 0, "done": 0}
    t_start = time.perf_counter()
    errors: list[BaseException] = []

    def worker() -> None:
        while not stop.is_set():
            with lock:
                if counter["started"] >= settings.trials:
                    return
                if settings.timeout_s is not None and time.perf_counter() - t_start > settings.timeout_s:
                    return
                counter["started"] += 1
                trial = study.ask(fixed_distributions=dists)
            t0 = time.perf_counter()
            values = {**trial.params}
            overlay = overlay_from_values(values, settings.space, base_sc)
            state: Any = TrialState.COMPLETE
            ev: TrialEval | None = None
            msg = ""
            try:
                ev = evaluate_gains(overlay, settings.scenarios, settings.objective, jobs=1)
            except FlightDiverged as exc:
                state, msg = TrialState.PRUNED, f"pruned: {exc}"
            except ScenarioError as exc:  # a sampled value the simulator rejects: not a crash
                state, msg = TrialState.PRUNED, f"pruned: gains rejected: {exc}"
            except BaseException as exc:  # noqa: BLE001 - recorded, then re-raised in the main thread
                state, msg = TrialState.FAIL, f"FAILED: {type(exc).__name__}: {exc}"
                errors.append(exc)
                stop.set()
            with lock:
                if settings.sampler == "tpe" and state != TrialState.FAIL:
                    record_constraints(trial, ev)
                if ev is not None:
                    for k, v in _trial_attrs(ev).items():
                        trial.set_user_attr(k, v)
                    study.tell(trial, ev.objective)
                else:
                    trial.set_user_attr("pruned_reason", msg)
                    trial.set_user_attr("constraints", [1.0])
                    study.tell(trial, state=state)
                counter["done"] += 1
                n = counter["done"]
                text = _short(ev) if ev is not None else msg
                progress.advance()
                say(f"[{n}/{settings.trials}] trial #{trial.number}: {text}; {best_text(study)} "
                    f"[{time.perf_counter() - t0:.1f} s]")

    interrupted = False
    threads = [threading.Thread(target=worker, name=f"tune-{i}", daemon=True) for i in range(max(1, jobs))]
    for th in threads:
        th.start()
    try:
        for th in threads:
            while th.is_alive():
                th.join(timeout=0.5)
    except KeyboardInterrupt:  # pragma: no cover - interactive
        interrupted = True
        stop.set()
        say("interrupted: finishing the running trials")
        for th in threads:
            th.join()
    stop.set()
    progress.close()
    wall = time.perf_counter() - t_start
    if errors:
        raise errors[0]
    best_path = write_outputs(study, settings, baseline, wall)
    return StudyOutcome(study, baseline, counter["done"], wall, best_path, interrupted)


# --------------------------------------------------------------------------------------
# Outputs
# --------------------------------------------------------------------------------------


def _fmt(v: Any, spec: str = ".4g") -> str:
    if v is None:
        return "n/a"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return format(f, spec) if math.isfinite(f) else "n/a"


def _targets_of(obj: Objective) -> dict[str, float]:
    t = obj.targets
    return {"pos": t.pos_m, "att": t.att_deg, "mass": t.mass_kg, "drop_z": t.drop_z_m_per_kg,
            "yaw_rise": t.yaw_rise_s, "yaw_overshoot": t.yaw_overshoot_deg}


def _limits_of(obj: Objective) -> dict[str, str]:
    c = obj.constraints
    return {"thrust": f"{c.thrust_ratio:g} m0 g", "torque_U2": f"{c.torque_max[0]:g}",
            "torque_U3": f"{c.torque_max[1]:g}", "torque_U4": f"{c.torque_max[2]:g}",
            **{f"chatter_{u}": f"{c.chatter_max_per_s:g}" for u in ("U2", "U3", "U4")},
            "rotor_clip": f"{c.rotor_clip_max:g}",
            "mc_flies": f"{obj.monte_carlo.fly_min:g}",
            "mc_diverges": f"{obj.monte_carlo.diverge_max:g}"}


def evaluation_markdown(ev: TrialEval, objective: Objective, title: str = "") -> str:
    """Tables of one evaluation: each accuracy term and constraint per scenario, against its target."""
    tg = _targets_of(objective)
    lim = _limits_of(objective)
    names = [f.scenario for f in ev.flights]
    lines = [f"### {title}", ""] if title else []
    lines += [f"Objective J = {_fmt(ev.objective)}; worst ratio {_fmt(ev.worst, '.3g')} ({ev.worst_term}), "
              f"margin {_fmt(ev.margin, '+.3f')}; "
              + ("all constraints met" if ev.feasible else
                 f"constraints violated (largest usage {ev.binding_constraint} x{_fmt(ev.max_usage, '.3g')})")
              + f"; largest constraint usage {ev.binding_constraint} = {_fmt(ev.max_usage, '.3g')}.", ""]
    head = ["Term", "Target"] + names
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for k in TERMS:
        row = [f"{k} [{UNITS[k]}]", f"<= {tg[k]:g}" if k in objective.terms else f"({tg[k]:g}, not counted)"]
        for f in ev.flights:
            v = f.values.get(k)
            r = f.ratios.get(k)
            row.append("-" if v is None else f"{_fmt(v)}" + ("" if r is None else (" ok" if r <= 1 else " MISSED")))
        lines.append("| " + " | ".join(row) + " |")
    floors = [f.details.get("mass_floor_kg") for f in ev.flights]
    if any(v is not None for v in floors):
        lines.append("| (mass floor m max abs(Delta_z) / g [kg]) | - | " + " | ".join(_fmt(v) for v in floors) + " |")
    for k in CONSTRAINTS:
        if k.startswith("mc_") and all(k not in f.constraint_values for f in ev.flights):
            continue  # no Monte Carlo term in this objective
        row = [f"{k} [{UNITS[k]}]", f"{'>=' if k == 'mc_flies' else '<='} {lim[k]}"]
        for f in ev.flights:
            v = f.constraint_values.get(k)
            u = f.usage.get(k)
            row.append(f"{_fmt(v)}" + ("" if u is None else (" ok" if u <= 1 else " VIOLATED")))
        lines.append("| " + " | ".join(row) + " |")
    peaks: list[list[float]] = [f.details["peak_torque_incl_start_Nm"] for f in ev.flights
                                if f.details.get("peak_torque_incl_start_Nm") is not None]
    if len(peaks) == len(ev.flights):
        lines.append("| (peak abs U2, U3, U4 including the first 50 ms [N m]) | - | "
                     + " | ".join(", ".join(_fmt(v, ".3g") for v in pk) for pk in peaks) + " |")
    lines.append("")
    return "\n".join(lines)


def _trial_rows(study: Any) -> list[dict[str, Any]]:
    from optuna.trial import TrialState

    rows = []
    for tr in study.get_trials(deepcopy=False):
        ua = tr.user_attrs
        row: dict[str, Any] = {"number": tr.number, "state": tr.state.name,
                               "objective": tr.value if tr.state == TrialState.COMPLETE else None,
                               "margin": ua.get("margin"), "worst_term": ua.get("worst_term"),
                               "feasible": ua.get("feasible"), "binding_constraint": ua.get("binding_constraint"),
                               "max_usage": ua.get("max_usage"), "pruned_reason": ua.get("pruned_reason", ""),
                               "duration_s": tr.duration.total_seconds() if tr.duration else None}
        row.update({f"param:{k}": v for k, v in tr.params.items()})
        row.update({k: v for k, v in (ua.get("values") or {}).items()})
        rows.append(row)
    return rows


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})


def _reevaluate(values: Mapping[str, float], settings: TuneSettings) -> TrialEval:
    overlay = overlay_from_values(values, settings.space, settings.scenarios[0].scenario)
    return evaluate_gains(overlay, settings.scenarios, settings.objective, jobs=settings.jobs or os.cpu_count() or 1)


def write_outputs(study: Any, settings: TuneSettings, baseline: Mapping[str, Any] | None, wall_s: float
                  ) -> Path | None:
    """best.toml, best.md, trials.csv, summary.json and pareto.png in settings.out_dir."""
    from optuna.trial import TrialState

    out = settings.out_dir
    out.mkdir(parents=True, exist_ok=True)
    rows = _trial_rows(study)
    _write_csv(out / "trials.csv", rows)
    complete = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    summary: dict[str, Any] = {
        "study": settings.study_name, "storage": storage_url(settings), "sampler": settings.sampler,
        "command": settings.command, "scenarios": [ts.source for ts in settings.scenarios],
        "n_trials": len(rows), "n_complete": len(complete),
        "n_pruned": sum(1 for r in rows if r["state"] == "PRUNED"), "wall_time_s_this_run": wall_s,
        "baseline": baseline,
    }
    best_path: Path | None = None
    best = best_trial(study)
    if best is not None:
        values = {**best.params}
        overlay = overlay_from_values(values, settings.space, settings.scenarios[0].scenario)
        # the controller settings the scenarios fixed (not searched) go with the gains
        fixed, differing = fixed_controller_settings([ts.scenario for ts in settings.scenarios])
        fixed_keys = sorted(flat_items(fixed))
        header = [f"Tuned gains: study {settings.study_name!r}, trial #{best.number}, J = {best.value:.6g}",
                  "(quav-harness tune; docs/tuning.md). A partial scenario: overlay it on a scenario file with",
                  "`quav-harness run SCENARIO.toml --preset best.toml` or quav_harness.scenario.schema.apply_preset.",
                  f"Tuned on: {', '.join(ts.source for ts in settings.scenarios)}",
                  f"Command: {settings.command}" if settings.command else "",
                  (f"With the controller settings the tuning scenarios fixed: {', '.join(fixed_keys)}"
                   if fixed_keys else ""),
                  (f"Not written, the tuning scenarios set them differently: {', '.join(differing)}"
                   if differing else "")]
        best_path = out / "best.toml"
        best_path.write_text(preset_toml(merge_overlays(fixed, overlay), [h for h in header if h]), encoding="utf-8")
        summary["best"] = {"number": best.number, "objective": best.value, "params": values,
                           "margin": best.user_attrs.get("margin"), "worst_term": best.user_attrs.get("worst_term"),
                           "feasible": best.user_attrs.get("feasible"),
                           "binding_constraint": best.user_attrs.get("binding_constraint"),
                           "max_usage": best.user_attrs.get("max_usage")}
        md = [f"# Study {settings.study_name!r}: best trial #{best.number}", "",
              f"Scenarios: {', '.join(ts.label for ts in settings.scenarios)}; "
              f"{len(rows)} trials ({len(complete)} complete, {summary['n_pruned']} pruned).", ""]
        try:
            ev = _reevaluate(values, settings)
            md.append(evaluation_markdown(ev, settings.objective, "Best gains"))
        except FlightDiverged as exc:  # pragma: no cover - a completed trial flies again identically
            md.append(f"Re-flying the best gains diverged: {exc}")
        if baseline and not baseline.get("diverged"):
            md += [f"Baseline (the scenarios' own gains): J = {_fmt(baseline.get('objective'))}, worst "
                   f"{baseline.get('worst_term')} x{_fmt(baseline.get('worst'), '.3g')}.", ""]
        (out / "best.md").write_text("\n".join(md) + "\n", encoding="utf-8")
        try:
            plot_pareto(study, out / "pareto.png", settings.objective)
            summary["pareto"] = str(out / "pareto.png")
        except Exception as exc:  # noqa: BLE001 - the plot is a convenience
            summary["pareto_error"] = f"{type(exc).__name__}: {exc}"
    write_json(out / "summary.json", summary)
    return best_path


def _worst_by_kind(ua: Mapping[str, Any]) -> dict[str, float]:
    """Per term (ratio) and constraint (usage): the worst over the scenarios."""
    out: dict[str, float] = {}
    for src in ("ratios", "usage"):
        for key, v in (ua.get(src) or {}).items():
            if v is None:
                continue
            kind = key.split(":", 1)[1]
            out[kind] = max(out.get(kind, -math.inf), float(v))
    return out


def pareto_front(xs: Sequence[float], ys: Sequence[float]) -> list[int]:
    """Indices of the points not dominated (both coordinates minimised), sorted by x."""
    order = sorted(range(len(xs)), key=lambda i: (xs[i], ys[i]))
    front, best_y = [], math.inf
    for i in order:
        if ys[i] < best_y:
            front.append(i)
            best_y = ys[i]
    return front


def plot_pareto(study: Any, path: Path, objective: Objective) -> Path:
    """Trade-offs in the study: the binding term of the best trial against every other term and constraint."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from optuna.trial import TrialState

    trials = [t for t in study.get_trials(deepcopy=False) if t.state == TrialState.COMPLETE]
    data = [_worst_by_kind(t.user_attrs) for t in trials]
    feasible = [bool(t.user_attrs.get("feasible")) for t in trials]
    best = best_trial(study)
    if best is None:
        raise ValueError("no complete trial to plot")
    bdata = _worst_by_kind(best.user_attrs)
    terms = [k for k in TERMS if any(k in d for d in data)]
    binding = max((k for k in terms if k in bdata and k not in objective.hard), key=lambda k: bdata[k])
    others = [k for k in terms if k != binding] + [k for k in CONSTRAINTS if any(k in d for d in data)]
    n = len(others)
    cols = 4
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.4 * rows), squeeze=False)
    for ax, other in zip(axes.ravel(), others, strict=False):
        pts = [(max(d[other], 1e-4), max(d[binding], 1e-4), ok) for d, ok in zip(data, feasible, strict=True)
               if other in d and binding in d]
        if not pts:
            ax.set_visible(False)
            continue
        is_constraint = other in CONSTRAINTS or other in objective.hard
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        ax.scatter([p[0] for p in pts if not p[2]], [p[1] for p in pts if not p[2]], s=5, c="0.82",
                   label="infeasible trials")
        ax.scatter([p[0] for p in pts if p[2]], [p[1] for p in pts if p[2]], s=6, c="0.45", label="feasible trials")
        # against a constraint: the front over every trial (what relaxing the limit would buy);
        # against another target: over the feasible trials
        idx = [i for i, p in enumerate(pts) if is_constraint or p[2]]
        if idx:
            fr = [idx[j] for j in pareto_front([xs[i] for i in idx], [ys[i] for i in idx])]
            ax.plot([xs[i] for i in fr], [ys[i] for i in fr], "o-", ms=3, color="C0", label="Pareto front")
        if other in bdata:
            ax.plot([bdata[other]], [bdata[binding]], "*", ms=12, color="C3", label=f"best #{best.number}")
        ax.axhline(1.0, color="k", lw=0.6, ls="--")
        ax.axvline(1.0, color="k", lw=0.6, ls="--")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        kind = "usage" if is_constraint else "ratio"
        ax.set_xlabel(f"{other} {kind} (worst scenario)")
        ax.set_ylabel(f"{binding} ratio")
        ax.set_xlim(min(min(xs), 0.5) * 0.8, max(max(xs), 2.0) * 1.2)
        y0 = min(ys)
        ax.set_ylim(min(y0, 0.9) * 0.95, max(2.5 * y0, 1.5 * bdata[binding], 1.2))  # around the front and the best
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes.ravel()[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Study {study.study_name!r}: {binding} (binding in the best trial) against the others; "
                 "ratio = value/target, usage = value/limit, dashed = 1", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness tune``: the arguments (see :func:`run`)."""
    p.description = ("Tune the ASMC + ARSMC gains over several scenarios at once (Optuna); "
                     "docs/tuning.md describes the objective, the search space and the outputs.")
    p.epilog = exit_codes("a flight failed unexpectedly",
                          interrupted="the running trials finish and the outputs are written")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO.toml",
                   help="scenario files tuned together (case1, case2, case3: the shipped cases)")
    p.add_argument("--relaxed", nargs="+", default=[], metavar="SCENARIO.toml",
                   help="more scenarios, scored against targets --relax times looser (e.g. 50 ms of motor lag); "
                        "FILE.toml@K: this file K times looser; the objective's [relaxed] table caps a term's factor")
    p.add_argument("--relax", type=number(float, 1), default=4.0, metavar="K",
                   help="target factor of the --relaxed scenarios (default 4)")
    p.add_argument("--trials", type=number(int, 0), default=None, metavar="N",
                   help="trials to run in this invocation (default 200; 0: only write the outputs)")
    add_jobs(p, "trials")
    p.add_argument("--study", default=None, metavar="NAME", help="study name (default quavctl-tune)")
    p.add_argument("--storage", default=None, metavar="URL",
                   help="Optuna RDB storage URL (default sqlite:///DIR/study.db)")
    p.add_argument("--out", type=out_dir, default=Path("results/tuning"), metavar="DIR",
                   help="the study's folder (default: results/tuning): study.db, best.toml, best.md, trials.csv, "
                        "summary.json, pareto.png")
    p.add_argument("--sampler", choices=["cmaes", "tpe"], default=None, help="Optuna sampler (default cmaes)")
    p.add_argument("--seed", type=number(int, 0), default=None, metavar="S", help="sampler seed (default 0)")
    p.add_argument("--timeout", type=number(float, 0, lo_closed=False), default=None, metavar="S",
                   help="start no new trial after S seconds")
    p.add_argument("--objective", type=Path, default=None, metavar="FILE", help="objective file (targets, limits)")
    p.add_argument("--space", type=Path, default=None, metavar="FILE", help="search-space file (ranges, fixed)")
    p.add_argument("--bound", action="append", default=[], metavar="NAME=LO:HI", help="set one range (repeatable)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=V", help="fix one parameter (repeatable)")
    p.add_argument("--only", default=None, metavar="PREFIX[,PREFIX]",
                   help="tune only these parameters (e.g. arsmc.yaw); the rest are fixed at --start's values "
                        "(or the centre)")
    p.add_argument("--start", default=None, metavar="PRESET",
                   help="fly this preset early on (a shipped name or a file); CMA-ES starts from it (clipped into "
                        "the ranges); its settings outside the search space (e.g. [controller.actuator]) apply "
                        "to every flight of the study and go into best.toml")
    p.add_argument("--sigma0", type=number(float, 0, lo_closed=False), default=None, metavar="S",
                   help="CMA-ES initial step, in ranges scaled to [0, 1] (default 1/6)")
    p.add_argument("--dt", type=number(float, 0, lo_closed=False), default=None, metavar="DT",
                   help="plant step of the tuning flights (default: each file's)")
    p.add_argument("--duration", type=number(float, 0, lo_closed=False), default=None, metavar="S",
                   help="shorten the tuning flights to S seconds")
    p.add_argument("--disturbance", choices=DISTURBANCE_KINDS[:4], default=None, help="disturbance kind override")
    p.add_argument("--disturbance-scale", type=number(float, 0), default=None, metavar="K",
                   help="disturbance factor override")
    p.add_argument("--evaluate", nargs="?", const="", default=None, metavar="PRESET",
                   help="only score the scenarios with PRESET (without PRESET: their own gains)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the trials on a Dask cluster: a scheduler address (tcp://host:8786) or 'local' for a "
                        "LocalCluster of --jobs workers; the workers share the --storage (docs/scale.md)")
    p.add_argument("--batch", type=number(int, 1, 10_000), default=None, metavar="B",
                   help="ask B trials per round and wait for them (default with --scheduler: 8): the same seed "
                        "and B give the same study whatever the cluster")
    p.add_argument("--list-space", action="store_true", help="print the search space and exit")
    p.add_argument("--monte-carlo", type=number(int, 0, 100000), default=None, metavar="N",
                   help="the Monte Carlo term: every trial also flies N draws of the robustness study "
                        "(the same N for every trial), scored as constraints on the fly rate and the "
                        "divergences (objective file [monte_carlo]; default 0: off; docs/tuning.md)")
    p.add_argument("--mc-seed", type=number(int, 0), default=None, metavar="S",
                   help="seed of the Monte Carlo draws (default 1; keep it apart from the seeds you judge at)")
    p.add_argument("--mc-motor-tau-max", type=number(float, 0, 0.5), default=None, metavar="S",
                   help="rotor lag of the draws, uniform in [0, S] s on the rigid body (default 0.05)")
    p.add_argument("--mc-preset", default=None, metavar="PRESET",
                   help="preset laid on every draw under the trial's gains (default: --start; a shipped "
                        "name or a file)")
    add_quiet(p, "the last line")


def _err(msg: str) -> None:
    print(f"quav-harness: error: {msg}", file=sys.stderr, flush=True)


def _space_from_args(args: argparse.Namespace, base: Scenario | None = None) -> tuple[Param, ...]:
    space = load_space(args.space)
    space = apply_bound_args(space, args.bound)
    space = apply_fix_args(space, args.fix)
    if args.only:
        prefixes = [p.strip() for p in args.only.split(",") if p.strip()]
        names = [p.name for p in space]
        for pre in prefixes:
            if not any(n == pre or n.startswith(pre + ".") for n in names):
                raise SpaceError(f"--only {pre!r} matches no parameter; the parameters are: " + ", ".join(names))
        fixed_at: dict[str, float] = {}
        if args.start is not None and base is None and args.scenarios:
            base = _builtin_or_file(args.scenarios[0])
        if args.start is not None and base is not None:
            fixed_at = values_from_scenario(apply_preset(base, args.start), space)
        space = tuple(p if p.fixed is not None or any(p.name == pre or p.name.startswith(pre + ".")
                                                       for pre in prefixes)
                      else dataclasses.replace(p, fixed=fixed_at.get(p.name, p.centre)) for p in space)
    return space


def _print_space(space: Sequence[Param]) -> None:
    for p in space:
        rng = f"fixed {p.fixed:g}" if p.fixed is not None else f"[{p.low:g}, {p.high:g}] {'log' if p.log else 'lin'}"
        print(f"{p.name:20s} {rng:28s} centre {p.centre:<10.4g} -> {', '.join(p.keys)}")


def _with_monte_carlo(objective: Objective, args: argparse.Namespace) -> Objective:
    """The objective with the --monte-carlo / --mc-* options laid over its [monte_carlo] table."""
    mc = objective.monte_carlo
    kw: dict[str, Any] = {}
    for opt, key in (("monte_carlo", "samples"), ("mc_seed", "seed"), ("mc_motor_tau_max", "motor_tau_max")):
        if getattr(args, opt, None) is not None:
            kw[key] = getattr(args, opt)
    preset = getattr(args, "mc_preset", None) or (str(args.start) if args.start is not None else None)
    if preset is not None:
        kw["preset"] = str(resolve_preset(preset))
    return dataclasses.replace(objective, monte_carlo=dataclasses.replace(mc, **kw)) if kw else objective


def _cmd_evaluate(args: argparse.Namespace, objective: Objective) -> int:
    scen = prepare_scenarios(args.scenarios, objective, args.dt, args.duration, args.disturbance,
                             args.disturbance_scale, args.relaxed, args.relax)
    overlay: dict[str, Any] = load_partial(args.evaluate) if args.evaluate else {}
    if overlay:
        for ts in scen:  # check the preset against every scenario before flying
            to_sim_config(overlay_scenario(ts.scenario, overlay, args.evaluate), CONTROLLER)
    t0 = time.perf_counter()
    try:
        ev = evaluate_gains(overlay, scen, objective, jobs=resolve_jobs(args.jobs, len(scen)))
    except FlightDiverged as exc:
        print(f"DIVERGED: {exc}", flush=True)
        return EXIT_OK
    what = args.evaluate or "the scenarios' own gains"
    text = evaluation_markdown(ev, objective, f"{what}: {', '.join(ts.label for ts in scen)}"
                               f" (dt = {', '.join(f'{ts.scenario.sim.dt:g}' for ts in scen)} s)")
    print(text, flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "evaluation.md").write_text(text, encoding="utf-8")
    write_json(args.out / "evaluation.json", {"preset": args.evaluate or None,
                                               "scenarios": [ts.source for ts in scen],
                                               "flights": [dataclasses.asdict(f) for f in ev.flights],
                                               **_eval_dict(ev)})
    print(f"evaluated in {time.perf_counter() - t0:.1f} s; written {args.out / 'evaluation.md'}", flush=True)
    return EXIT_OK


#: Options that only a tuning run uses (with their flags): given with --evaluate or --list-space, a usage error.
_RUN_ONLY = (("trials", "--trials"), ("study", "--study"), ("storage", "--storage"), ("sampler", "--sampler"),
             ("seed", "--seed"), ("timeout", "--timeout"), ("sigma0", "--sigma0"), ("scheduler", "--scheduler"),
             ("batch", "--batch"))


def _given(args: argparse.Namespace, dest: str) -> bool:
    v = getattr(args, dest, None)
    return v not in (None, [], False)


def check_conflicts(args: argparse.Namespace) -> None:
    """TuneError (one line, exit 2) for options that cannot go together, before any work."""
    for mode, flag in (("evaluate", "--evaluate"), ("list_space", "--list-space")):
        if not _given(args, mode):  # --evaluate without PRESET is "" (given)
            continue
        if mode == "evaluate" and args.list_space:
            raise TuneError("--evaluate and --list-space cannot go together: --evaluate flies the scenarios, "
                            "--list-space only prints the search space")
        extra = [f for d, f in _RUN_ONLY if _given(args, d)]
        if mode == "evaluate":
            extra += [f for d, f in (("start", "--start"), ("space", "--space"), ("bound", "--bound"),
                                     ("fix", "--fix"), ("only", "--only")) if _given(args, d)]
        if extra:
            raise TuneError(f"{flag} cannot go with {', '.join(extra)}: "
                            + ("it scores one set of gains, nothing is tuned" if mode == "evaluate"
                               else "it only prints the search space"))
    if args.sampler == "tpe" and args.sigma0 is not None:
        raise TuneError("--sigma0 is the CMA-ES initial step: it cannot go with --sampler tpe")


def run(args: argparse.Namespace) -> int:
    """``quav-harness tune ...``; returns the exit status."""
    try:
        check_conflicts(args)
        sampler = args.sampler or "cmaes"
        if args.evaluate is None and not args.list_space:
            try:
                import optuna  # noqa: F401

                if sampler == "cmaes":
                    import cmaes  # noqa: F401
            except ImportError as exc:
                raise MissingDependency(f"quav-harness tune needs Optuna and, for --sampler cmaes, cmaes ({exc})",
                                        "'quavctl[tune]'") from None
            require_dask(args.scheduler)
        objective = _with_monte_carlo(load_objective(args.objective), args)
        if args.list_space:
            _print_space(_space_from_args(args))
            return EXIT_OK
        if args.evaluate is not None:
            return _cmd_evaluate(args, objective)
        scen = prepare_scenarios(args.scenarios, objective, args.dt, args.duration, args.disturbance,
                                 args.disturbance_scale, args.relaxed, args.relax)
        space = _space_from_args(args, scen[0].scenario)
        if args.start is not None:
            # the preset's settings outside the search space fly in every trial (so the start trial
            # flies the preset as --evaluate does) and go into best.toml (fixed_controller_settings)
            rest = outside_space(load_partial(args.start), space)
            scen = [dataclasses.replace(ts, scenario=overlay_scenario(ts.scenario, rest, str(args.start)))
                    for ts in scen]
            for ts in scen:
                to_sim_config(ts.scenario, CONTROLLER)  # check the preset against every scenario first
        trials = 200 if args.trials is None else args.trials
        settings = TuneSettings(
            scenarios=scen, objective=objective, space=space, trials=trials,
            jobs=resolve_jobs(args.jobs, max(1, trials, len(scen))),
            study_name=args.study or "quavctl-tune", storage=args.storage, out_dir=args.out, sampler=sampler,
            seed=args.seed or 0, timeout_s=args.timeout, start=None if args.start is None else Path(args.start),
            sigma0=args.sigma0, quiet=args.quiet, command=getattr(args, "command_line", "quav-harness tune"),
            scheduler=args.scheduler, batch=args.batch or 0)
        t0 = time.perf_counter()
        res = run_study(settings)
        st = res.study
        b = best_trial(st)
        best = ("no complete trial" if b is None else
                f"best trial #{b.number}: J = {b.value:.4g}, margin {b.user_attrs.get('margin', math.nan):+.3f}"
                + ("" if b.user_attrs.get("feasible", True) else " (no trial met every constraint)"))
        base = res.baseline.get("objective") if res.baseline else None
        print(f"{res.n_new} trials in {res.wall_s:.1f} s ({time.perf_counter() - t0:.1f} s total); {best}; "
              f"baseline J = {_fmt(base)}; outputs in {settings.out_dir}"
              + (f" (preset {res.best_path})" if res.best_path else ""), flush=True)
        if res.interrupted:
            _err(f"interrupted: the running trials finished and the outputs are written in {settings.out_dir}")
            return EXIT_INTERRUPTED
        return EXIT_OK
    except (TuneError, SpaceError, ObjectiveError, ScenarioError, ClusterError) as exc:
        _err(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return EXIT_USAGE
