"""``quav-harness tune``: the command line (the arguments, the option checks, ``--list-space``,
``--evaluate``) over the study of :mod:`quav_harness.tune.study`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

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
from quav_harness.common.cluster import ClusterError, require_dask
from quav_harness.common.errors import InputError
from quav_harness.common.jsonio import write_json
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import DISTURBANCE_KINDS, Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.tune.flights import (
    CONTROLLER,
    FlightDiverged,
    TuneError,
    _builtin_or_file,
    evaluate_gains,
    prepare_scenarios,
)
from quav_harness.tune.objective import Objective, for_vehicle, load_objective
from quav_harness.common.markdown import number_text
from quav_harness.tune.outputs import evaluation_markdown
from quav_harness.tune.space import (
    Param,
    SpaceError,
    apply_bound_args,
    apply_fix_args,
    load_space,
    outside_space,
    values_from_scenario,
)
from quav_harness.tune.study import run_study
from quav_harness.tune.trials import TuneSettings, _eval_dict, best_trial

__all__ = ['setup_parser', 'check_conflicts', 'run']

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
    objective = for_vehicle(objective, [ts.scenario.vehicle for ts in scen])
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
        objective = for_vehicle(objective, [ts.scenario.vehicle for ts in scen])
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
              f"baseline J = {number_text(base)}; outputs in {settings.out_dir}"
              + (f" (preset {res.best_path})" if res.best_path else ""), flush=True)
        if res.interrupted:
            _err(f"interrupted: the running trials finished and the outputs are written in {settings.out_dir}")
            return EXIT_INTERRUPTED
        return EXIT_OK
    except (InputError, ClusterError) as exc:  # TuneError, SpaceError, ObjectiveError, ScenarioError
        _err(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)
        return EXIT_USAGE
