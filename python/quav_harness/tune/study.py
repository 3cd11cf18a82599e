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
*pruned*. Trials run in parallel threads by Optuna's own loop (``study.optimize`` with
``n_jobs``, ``timeout`` and a callback for the progress line; ``quavctl.simulate`` releases the
GIL), or, with ``--scheduler`` (or ``--batch``), in rounds of B trials asked by the
client and flown on Dask workers (or local threads), each worker recording its trial
in the shared storage; the client waits for a round before asking the next, so a
seed and B give the same study on any cluster (docs/scale.md). The rounds keep Optuna's
ask/tell interface (:func:`_run_rounds`): ``optimize`` runs each trial's objective in the
calling process, where the trial is asked, so it can neither hand a trial to a Dask worker
in another process (which tells the storage itself) nor hold the next ask until a whole round
is told (which makes the study independent of the cluster). The study lives in an Optuna storage: by default ``sqlite:///DIR/study.db``,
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

import dataclasses
import os
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from quav_harness.common.cluster import Executor, map_items, open_executor
from quav_harness.common.jsonio import json_safe
from quav_harness.common.progress import Progress
from quav_harness.scenario.overlay import apply_preset
from quav_harness.scenario.schema import ScenarioError
from quav_harness.tune.flights import (
    CONTROLLER,
    evaluate_gains,
    FlightDiverged,
    fly_monte_carlo,
    prepare_scenarios,
    TuneError,
    TuneScenario,
)
from quav_harness.tune.objective import TrialEval
from quav_harness.tune.outputs import evaluation_markdown, pareto_front, plot_pareto, write_outputs
from quav_harness.tune.space import overlay_from_values, values_from_scenario
from quav_harness.tune.trials import (
    _distributions,
    _eval_dict,
    _short,
    _signature,
    _trial_attrs,
    best_text,
    best_trial,
    make_sampler,
    open_storage,
    record_constraints,
    run_trial_task,
    storage_url,
    StudyOutcome,
    TrialReport,
    TrialTask,
    TuneSettings,
)

__all__ = ['CONTROLLER', 'FlightDiverged', 'StudyOutcome', 'TrialReport', 'TrialTask', 'TuneError', 'TuneScenario', 'TuneSettings', 'best_text', 'best_trial', 'evaluate_gains', 'evaluation_markdown', 'fly_monte_carlo', 'make_sampler', 'open_storage', 'pareto_front', 'plot_pareto', 'prepare_scenarios', 'record_constraints', 'run_trial_task', 'storage_url', 'write_outputs', 'run_study']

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

    t_start = time.perf_counter()
    try:
        n_new, interrupted = _optimize(study, settings, dists, jobs, say, progress)
    finally:
        progress.close()
    wall = time.perf_counter() - t_start
    best_path = write_outputs(study, settings, baseline, wall)
    return StudyOutcome(study, baseline, n_new, wall, best_path, interrupted)


def _optimize(study: Any, settings: TuneSettings, dists: Mapping[str, Any], jobs: int, say: Callable[[str], None],
              progress: Progress) -> tuple[int, bool]:
    """``settings.trials`` trials on ``jobs`` threads by Optuna's own loop (``study.optimize``, module
    doc); (the trials finished, whether Ctrl-C stopped the study). Ctrl-C lets the running trials
    finish and starts no other; a trial that raises (not a divergence) fails the study with its error."""
    import optuna

    base_sc = settings.scenarios[0].scenario
    lock = threading.Lock()
    stop = threading.Event()
    done = [0]
    notes: dict[int, tuple[str, float]] = {}  # trial number -> (its progress text, its start)

    def objective(trial: Any) -> float:
        values = {k: trial.suggest_float(k, d.low, d.high, log=d.log) for k, d in dists.items()}
        t0 = time.perf_counter()  # the trial's time: its flights and its record, not the sampler's (as before)
        overlay = overlay_from_values(values, settings.space, base_sc)
        ev: TrialEval | None = None
        try:
            ev = evaluate_gains(overlay, settings.scenarios, settings.objective, jobs=1)
        except FlightDiverged as exc:
            msg = f"pruned: {exc}"
        except ScenarioError as exc:  # a sampled value the simulator rejects: not a crash
            msg = f"pruned: gains rejected: {exc}"
        if settings.sampler == "tpe":
            record_constraints(trial, ev)
        if ev is None:
            trial.set_user_attr("pruned_reason", msg)
            trial.set_user_attr("constraints", [1.0])
            notes[trial.number] = (msg, t0)
            raise optuna.TrialPruned(msg)
        for k, v in _trial_attrs(ev).items():
            trial.set_user_attr(k, v)
        notes[trial.number] = (_short(ev), t0)
        return ev.objective

    def report(study: Any, trial: Any) -> None:  # after each trial is told (not after a failed one)
        with lock:
            done[0] += 1
            text, t0 = notes.pop(trial.number)
            progress.advance()
            say(f"[{done[0]}/{settings.trials}] trial #{trial.number}: {text}; {best_text(study)} "
                f"[{time.perf_counter() - t0:.1f} s]")
        if stop.is_set():
            study.stop()

    errors: list[BaseException] = []
    finished = threading.Event()

    def run() -> None:
        # Optuna logs a failed trial with its traceback at WARNING: the error is re-raised instead
        optuna.logging.set_verbosity(optuna.logging.ERROR)
        try:
            study.optimize(objective, n_trials=settings.trials, n_jobs=max(1, jobs), timeout=settings.timeout_s,
                           callbacks=[report])
        except BaseException as exc:  # noqa: BLE001 - re-raised in the main thread
            errors.append(exc)
        finally:
            optuna.logging.set_verbosity(optuna.logging.WARNING)
            finished.set()

    # the loop runs beside the main thread, which alone receives Ctrl-C: then the next report stops it.
    # (waited for on an Event: a Thread.join interrupted by Ctrl-C can leave the thread looking finished)
    loop = threading.Thread(target=run, name="tune", daemon=True)
    interrupted = False
    loop.start()
    try:
        while not finished.wait(timeout=0.5):
            pass
    except KeyboardInterrupt:  # pragma: no cover - interactive
        interrupted = True
        stop.set()
        say("interrupted: finishing the running trials")
        finished.wait()
    loop.join()
    if errors:
        raise errors[0]
    return done[0], interrupted
