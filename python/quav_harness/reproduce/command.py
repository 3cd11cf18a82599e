"""``quav-harness reproduce`` and ``quav-harness run``: fly the paper's cases or a scenario file.

    quav-harness reproduce [--case 1|2|3|all] [--out DIR] [--variant consistent|as-printed] [--dt DT]
                           [--gains paper|tuned|both] [--preset FILE]
    quav-harness run SCENARIO.toml [--out DIR] [--variant ...] [--dt DT] [--preset FILE] [--duration S]
                           [--plant quavctl|rotorpy] [--motor-tau TAU]   (RotorPy: docs/rotorpy.md)

A diverging flight is a result, not a failure (exit status 0); making the figures or
the report failing is exit status 1; a bad command line or scenario file is 2 (one
line on stderr naming the field and what is allowed). Each command is a
``setup_*(parser)`` that adds its arguments and a ``run_*(args)`` that runs it
(:mod:`quav_harness.cli` puts them under one parser).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

from quav_harness.common.cli_args import (
    EXIT_FAILED,
    EXIT_OK,
    MissingDependency,
    add_jobs,
    add_out,
    add_quiet,
    exit_codes,
    number,
)
from quav_harness.common.markdown import fixed, sig
from quav_harness.common.progress import Progress
from quav_harness.scenario.files import (
    builtin_preset_path,
    builtin_scenario,
    load_scenario,
    resolve_preset,
    resolve_scenario,
)
from quav_harness.scenario.overlay import apply_preset
from quav_harness.scenario.schema import DISTURBANCE_KINDS, VARIANTS, Scenario, ScenarioError
from quav_harness.scenario.sim_config import scenario_warnings

__all__ = ["TUNED_PRESET", "setup_reproduce", "run_reproduce", "setup_run", "run_run", "apply_overrides"]

#: The shipped preset that `reproduce --gains tuned` overlays on the cases.
TUNED_PRESET = "paper-vehicle-tuned"

_FAILED = "the figures or the report failed (the flights' files are written)"


def _add_common(p: argparse.ArgumentParser, writes: str) -> None:
    add_out(p, writes)
    p.add_argument("--variant", choices=VARIANTS, default=None,
                   help="control-law forms: 'consistent' (default of the shipped cases) or 'as-printed' "
                        "(every printed form of the paper; diverges); overrides the file")
    p.add_argument("--dt", type=number(float, 0, 0.01, lo_closed=False), default=None, metavar="DT",
                   help="plant step [s] in (0, 0.01], overrides the file (the recording stays on its grid, a "
                        "whole multiple of DT)")
    p.add_argument("--disturbance", choices=DISTURBANCE_KINDS[:4], default=None,
                   help="disturbance kind, overrides the file ('random' uses the file's seed, band and rms)")
    p.add_argument("--disturbance-scale", type=number(float, 0), default=None, metavar="K",
                   help="factor on the disturbance, overrides the file")
    add_jobs(p, "flights")
    p.add_argument("--no-figures", action="store_true",
                   help="no figures (the flights' files and, for reproduce, report.md are still written)")
    p.add_argument("--no-timeseries", action="store_true",
                   help="no timeseries.csv (about 30 MB a 30 s flight): metrics.json, the figures and the "
                        "report are written from the recording in memory")
    add_quiet(p, "diverged flights and the totals")
    p.epilog = exit_codes(_FAILED, done="done (a diverging flight is a result, not a failure)")


def setup_reproduce(rp: argparse.ArgumentParser) -> None:
    """``quav-harness reproduce``: the arguments (see :func:`run_reproduce`)."""
    rp.description = ("Fly the paper's cases from the shipped scenario files and write "
                      "DIR/case<N>/<controller>/{timeseries.csv,metrics.json}, figures and the report.")
    rp.add_argument("--case", choices=["1", "2", "3", "all"], default="all", help="which case (default: all)")
    rp.add_argument("--case3-mass", choices=["printed", "text"], default=None,
                    help="case 3 mass profile: eq. (53) as printed (default) or the text's reading "
                         "(2 kg at 5 s linearly to 1 kg at 20 s)")
    rp.add_argument("--gains", choices=["paper", "tuned", "both"], default="paper",
                    help="controller gains: the case files' (Table 2, default), the tuned preset "
                         f"({TUNED_PRESET}.toml, or --preset), or both (tuned runs in DIR/tuned/case<N>/ and a "
                         "tuned column in the report)")
    rp.add_argument("--preset", default=None, metavar="NAME|FILE",
                    help=f"the preset for --gains tuned/both: a shipped name or a file (default: {TUNED_PRESET})")
    _add_common(rp, "case<N>/, the figures and report.md")


def setup_run(ru: argparse.ArgumentParser) -> None:
    """``quav-harness run``: the arguments (see :func:`run_run`)."""
    ru.description = ("Fly a scenario file and write DIR/<name>/<controller>/{timeseries.csv,metrics.json} "
                      "and figures.")
    ru.add_argument("scenario", metavar="SCENARIO.toml",
                    help="a scenario file, or a shipped one by name (case1, case2, case3, holdout_figure8, "
                         "holdout_spiral; with or without .toml)")
    ru.add_argument("--preset", default=None, metavar="NAME|FILE",
                    help="overlay a preset (a partial scenario, e.g. tuned gains) on the file: a shipped name "
                         "(paper-vehicle-tuned, ...) or a file")
    ru.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="fly this vehicle (a vehicle file or a shipped vehicle's name; docs/vehicles.md): it "
                         "replaces [vehicle] and [controller.model], and the mass profile is scaled to its mass")
    ru.add_argument("--duration", type=number(float, 0, lo_closed=False), default=None, metavar="S",
                    help="flight length [s], overrides sim.duration")
    ru.add_argument("--plant", choices=["quavctl", "rotorpy"], default="quavctl",
                    help="the simulator: quavctl's (default; [plant].model picks eq. 4 or its rigid body) "
                         "or RotorPy's multirotor (the optional extra rotorpy; docs/rotorpy.md)")
    ru.add_argument("--motor-tau", type=number(float, 0), default=None, metavar="TAU",
                    help="--plant rotorpy: motor time constant tau_m [s], overrides [plant].motor_tau (default 0)")
    _add_common(ru, "<name>/ (the scenario's name)")


def apply_overrides(sc: Scenario, args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's --variant, --dt, --duration, --disturbance* applied."""
    if getattr(args, "variant", None) is not None:
        sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, variant=args.variant))
    if getattr(args, "dt", None) is not None:
        sim = sc.sim
        ratio = sim.record_interval / args.dt
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ScenarioError("--dt", f"--dt = {args.dt:g} is outside the allowed range: the recording interval "
                                        f"sim.record_interval = {sim.record_interval:g} s must be a whole "
                                        "multiple of it")
        sc = dataclasses.replace(sc, sim=dataclasses.replace(sim, dt=args.dt))
    if getattr(args, "duration", None) is not None:
        sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, duration=args.duration))
    if getattr(args, "disturbance", None) is not None:
        sc = dataclasses.replace(sc, disturbance=dataclasses.replace(sc.disturbance, kind=args.disturbance))
    if getattr(args, "disturbance_scale", None) is not None:
        sc = dataclasses.replace(sc, disturbance=dataclasses.replace(sc.disturbance, scale=args.disturbance_scale))
    return sc


# ---------------------------------------------------------------------- output

def _summary(outcome: Any) -> str:
    m = outcome.metrics
    if outcome.diverged:
        t = outcome.divergence_time
        return (f"DIVERGED at t = {fixed(t, 3)} s ({outcome.divergence_reason}); "
                f"metrics over the recorded part; flown in {outcome.wall_time_s:.2f} s")
    pe = m["max_abs_pos_err_after_5s_m"]
    ae, window = m["max_abs_att_err_25_30s_deg"], "25-30 s"
    if any(ae[a] is None for a in ("phi", "theta", "psi")):  # a flight shorter than the paper's window
        ae, window = m["max_abs_att_err_after_5s_deg"], "after 5 s"
    return (f"ok in {outcome.wall_time_s:.2f} s; max |e| after 5 s = ({sig(pe['x'], 3)}, {sig(pe['y'], 3)}, "
            f"{sig(pe['z'], 3)}) m; max att err {window} = ({sig(ae['phi'], 3)}, {sig(ae['theta'], 3)}, "
            f"{sig(ae['psi'], 3)}) deg")


def _note(msg: str) -> None:
    """Warnings and failures to stderr, the rest to stdout."""
    bad = msg.startswith(("warning:", "figures failed", "report failed"))
    print(msg, file=sys.stderr if bad else sys.stdout, flush=True)


def _figures(case_dirs: list[tuple[Path, int, list[str]]], recorded: Any = None) -> tuple[bool, list[str]]:
    """plot_case for every case folder; (ok, messages). A missing module is not a failure.

    ``recorded``: the flights of this run in memory (folder -> Run), so nothing is read back.
    """
    try:
        from quav_harness.reproduce import figures
    except ImportError as exc:
        return True, [f"warning: figures skipped: quav_harness.reproduce.figures is not available ({exc})"]
    msgs: list[str] = []
    ok = True
    for case_dir, case, controllers in case_dirs:
        try:
            paths = figures.plot_case(case_dir, case, controllers, recorded=recorded)
            msgs.append(f"figures: {len(paths)} written in {case_dir}")
        except Exception as exc:  # report and go on: the flights' files are written
            ok = False
            msgs.append(f"figures failed for {case_dir}: {type(exc).__name__}: {exc}")
    return ok, msgs


def _report(out_dir: Path, cases: list[int], variant: str, recorded: Any = None, **tuned: Any) -> tuple[bool, str]:
    try:
        from quav_harness.reproduce import report
    except ImportError as exc:
        return True, f"warning: report skipped: quav_harness.reproduce.report is not available ({exc})"
    try:
        # the tuned keywords only when tuned gains flew (the paper-gains call is unchanged)
        path = report.write_report(out_dir, cases, variant, recorded=recorded, **tuned)
    except Exception as exc:
        return False, f"report failed: {type(exc).__name__}: {exc}"
    return True, f"report: {path}"


def _fly(scenarios: list[tuple[Scenario, Path, int]], args: argparse.Namespace, root: Path | None = None,
         plant: Any = None) -> list[Any]:
    from quav_harness.flight.runner import plan_flights, run_flights

    flights = []
    for sc, folder, case in scenarios:
        # labels relative to the output folder (tuned/case1/... beside case1/...)
        prefix = None
        if root is not None:
            try:
                prefix = folder.relative_to(root).as_posix()
            except ValueError:
                prefix = None
        flights.extend(plan_flights(sc, folder, case=case, label_prefix=prefix, plant=plant))
    with Progress(len(flights), "flight", args.quiet) as progress:
        def done(outcome: Any, n_done: int, n_total: int) -> None:
            progress.advance()
            progress.line(f"[{n_done}/{n_total}] {outcome.flight.label}: {_summary(outcome)}",
                          always=bool(outcome.diverged))

        def beat(running: list[str], elapsed: float) -> None:
            progress.line(f"  ... {elapsed:.0f} s elapsed, not finished yet: {', '.join(running)}")

        return run_flights(flights, jobs=args.jobs, progress=done, heartbeat=beat,
                           timeseries=not getattr(args, "no_timeseries", False))


def run_reproduce(args: argparse.Namespace) -> int:
    """Fly the paper's cases (the module doc), write the figures and report.md; the exit status."""
    cases = [1, 2, 3] if args.case == "all" else [int(args.case)]
    gains = args.gains
    preset_path: Path | None = None
    if gains != "paper":
        preset_path = resolve_preset(args.preset) if args.preset is not None else builtin_preset_path(TUNED_PRESET)
    elif args.preset is not None:
        raise ScenarioError("--preset", "--preset is only used with --gains tuned or --gains both")
    roots = {"paper": [args.out], "tuned": [args.out], "both": [args.out, args.out / "tuned"]}[gains]
    scenarios: list[tuple[Scenario, Path, int]] = []
    for k, root in enumerate(roots):
        tuned_set = gains == "tuned" or k == 1
        for case in cases:
            sc = apply_overrides(builtin_scenario(case), args)
            if case == 3 and args.case3_mass is not None:
                preset = "case3" if args.case3_mass == "printed" else "case3_text"
                sc = dataclasses.replace(sc, mass=dataclasses.replace(sc.mass, preset=preset, points=None,
                                                                      value=None))
            if tuned_set:
                assert preset_path is not None
                sc = apply_preset(sc, preset_path)
            scenarios.append((sc, root / f"case{case}", case))
    variant = scenarios[0][0].controller.variant
    t0 = time.perf_counter()
    outcomes = _fly(scenarios, args, root=args.out)
    wall = time.perf_counter() - t0
    n_div = sum(1 for o in outcomes if o.diverged)
    print(f"flights: {len(outcomes)} in {wall:.2f} s wall time ({n_div} diverged); results in {args.out}",
          flush=True)
    status = EXIT_OK
    from quav_harness.flight.runner import recorded_runs

    rec = recorded_runs(outcomes)
    ok = True
    if not args.no_figures:
        ok, msgs = _figures([(folder, case, list(sc.controllers)) for sc, folder, case in scenarios], rec)
        for m in msgs:
            _note(m)
    if gains == "paper":
        ok_r, msg_r = _report(args.out, cases, variant, rec)
    elif gains == "tuned":
        ok_r, msg_r = _report(args.out, cases, variant, rec, gains_note=f"the tuned preset `{preset_path}`")
    else:
        ok_r, msg_r = _report(args.out, cases, variant, rec, tuned_dir=args.out / "tuned",
                              tuned_label=f"`{preset_path}`")
    _note(msg_r)
    if not (ok and ok_r):
        status = EXIT_FAILED
    print(f"total wall time: {time.perf_counter() - t0:.2f} s", flush=True)
    return status


def _with_vehicle(sc: Scenario, args: argparse.Namespace) -> Scenario:
    """``sc`` with ``--vehicle`` applied (its notes on stderr), and the m_hat0 warning of the result."""
    if getattr(args, "vehicle", None) is not None:
        from quav_harness.scenario.vehicle_file import apply_vehicle

        sc, notes = apply_vehicle(sc, args.vehicle)
        for n in notes:
            print(f"quav-harness run: {n}", file=sys.stderr)
    for w in scenario_warnings(sc):
        print(f"quav-harness run: warning: {w}", file=sys.stderr)
    return sc


def run_run(args: argparse.Namespace) -> int:
    """Fly one scenario file (or shipped scenario) and write its folder and figures; the exit status."""
    plant: Any = None
    if args.plant == "rotorpy":
        from quav_harness.flight import rotorpy_plant

        sc = _with_vehicle(load_scenario(resolve_scenario(args.scenario)), args)
        plant = rotorpy_plant.RotorPyPlant.from_scenario(sc, motor_tau=args.motor_tau)  # bad input first
        if not rotorpy_plant.available():
            raise MissingDependency("--plant rotorpy needs the optional extra rotorpy (PyPI rotorpy)",
                                    "'quavctl[rotorpy]'")
    else:
        if args.motor_tau is not None:
            raise ScenarioError("--motor-tau", "--motor-tau is only used with --plant rotorpy")
        sc = _with_vehicle(load_scenario(resolve_scenario(args.scenario)), args)
    if args.preset is not None:
        sc = apply_preset(sc, args.preset)
    sc = apply_overrides(sc, args)
    folder = args.out / sc.name
    t0 = time.perf_counter()
    outcomes = _fly([(sc, folder, sc.case)], args, plant=plant)
    n_div = sum(1 for o in outcomes if o.diverged)
    print(f"flights: {len(outcomes)} in {time.perf_counter() - t0:.2f} s wall time ({n_div} diverged); "
          f"results in {folder}", flush=True)
    status = EXIT_OK
    if not args.no_figures:
        from quav_harness.flight.runner import recorded_runs

        ok, msgs = _figures([(folder, 0, list(sc.controllers))], recorded_runs(outcomes))
        for m in msgs:
            _note(m)
        if not ok:
            status = EXIT_FAILED
    print(f"total wall time: {time.perf_counter() - t0:.2f} s", flush=True)
    return status
