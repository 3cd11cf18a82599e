"""``quav-harness``: reproduce the paper's cases, run scenario files, bounds studies.

    quav-harness reproduce [--case 1|2|3|all] [--out DIR] [--variant consistent|as-printed] [--dt DT]
                           [--gains paper|tuned|both] [--preset FILE]
    quav-harness run SCENARIO.toml [--out DIR] [--variant ...] [--dt DT] [--preset FILE] [--duration S]
                           [--plant quavctl|rotorpy] [--motor-tau TAU]   (RotorPy: docs/rotorpy.md)
    quav-harness bounds ...            (see quav-harness bounds --help)
    quav-harness tune SCENARIO.toml ...  (see quav-harness tune --help, docs/tuning.md)
    quav-harness robustness [--out DIR] [--samples N] [--jobs J] [--seed S]  (docs/robustness.md)
    quav-harness longflight [--out DIR] [--hours H]                          (docs/robustness.md)
    quav-harness linear [--out DIR] [--wc-rate W] [--ratio R] [--delay S]   (docs/controllers.md)

Exit status: 0 success (a diverging flight is a result, not a failure; a
missing figures/report module is a warning), 1 when making the figures or the
report failed, 2 for a bad command line or scenario file (one line on stderr
naming the field and what is allowed).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TextIO

from quav_harness.common.cli_args import EXIT_USAGE, OneLineParser, number
from quav_harness.scenario.schema import (
    DISTURBANCE_KINDS,
    VARIANTS,
    Scenario,
    ScenarioError,
    apply_preset,
    builtin_preset_path,
    builtin_scenario,
    load_scenario,
)

#: The shipped preset that `reproduce --gains tuned` overlays on the cases.
TUNED_PRESET = "paper-vehicle-tuned"

__all__ = ["main", "build_parser", "apply_overrides"]

EXIT_OK = 0
EXIT_FAILED = 1


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                   help="output folder (default: ./results)")
    p.add_argument("--variant", choices=VARIANTS, default=None,
                   help="control-law forms: 'consistent' (default of the shipped cases) or 'as-printed' "
                        "(every printed form of the paper; diverges); overrides the file")
    p.add_argument("--dt", type=number(float, 0, lo_closed=False), default=None, metavar="DT",
                   help="plant step [s], overrides the file (the recording stays on its grid, a whole "
                        "multiple of DT)")
    p.add_argument("--disturbance", choices=DISTURBANCE_KINDS[:4], default=None,
                   help="disturbance kind, overrides the file ('random' uses the file's seed, band and rms)")
    p.add_argument("--disturbance-scale", type=number(float, 0), default=None, metavar="K",
                   help="factor on the disturbance, overrides the file")
    p.add_argument("--jobs", "-j", type=number(int, 1), default=None, metavar="N",
                   help="parallel flights (default: min(flights, cpu count))")
    p.add_argument("--no-figures", action="store_true", help="write only timeseries.csv and metrics.json")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress lines")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="quav-harness",
                     description="Reproduce and explore the ASMC/ARSMC cascaded quadrotor controller.")
    sub = parser.add_subparsers(dest="command", metavar="{reproduce,run,bounds,tune,robustness,longflight,linear}",
                                parser_class=OneLineParser)
    sub.required = True

    rp = sub.add_parser("reproduce", help="fly the paper's cases 1-3 (Section IV)",
                        description="Fly the paper's cases from the shipped scenario files and write "
                                    "DIR/case<N>/<controller>/{timeseries.csv,metrics.json}, figures and "
                                    "the report.")
    rp.add_argument("--case", choices=["1", "2", "3", "all"], default="all", help="which case (default: all)")
    rp.add_argument("--case3-mass", choices=["printed", "text"], default=None,
                    help="case 3 mass profile: eq. (53) as printed (default) or the text's reading "
                         "(2 kg at 5 s linearly to 1 kg at 20 s)")
    rp.add_argument("--gains", choices=["paper", "tuned", "both"], default="paper",
                    help="controller gains: the case files' (Table 2, default), the tuned preset "
                         f"({TUNED_PRESET}.toml, or --preset), or both (tuned runs in DIR/tuned/case<N>/ and a "
                         "tuned column in the report)")
    rp.add_argument("--preset", type=Path, default=None, metavar="FILE",
                    help=f"the preset for --gains tuned/both (default: the shipped {TUNED_PRESET}.toml)")
    _add_common(rp)

    ru = sub.add_parser("run", help="fly a scenario file",
                        description="Fly a scenario file and write DIR/<name>/<controller>/"
                                    "{timeseries.csv,metrics.json} and figures.")
    ru.add_argument("scenario", type=Path, metavar="SCENARIO.toml")
    ru.add_argument("--preset", type=Path, default=None, metavar="FILE",
                    help="overlay a preset (a partial scenario, e.g. tuned gains) on the file")
    ru.add_argument("--duration", type=number(float, 0, lo_closed=False), default=None, metavar="S",
                    help="flight length [s], overrides sim.duration")
    ru.add_argument("--plant", choices=["quavctl", "rotorpy"], default="quavctl",
                    help="the simulator: quavctl's (default; [plant].model picks eq. 4 or its rigid body) "
                         "or RotorPy's multirotor "
                         "(the optional extra rotorpy; docs/rotorpy.md)")
    ru.add_argument("--motor-tau", type=number(float, 0), default=None, metavar="TAU",
                    help="--plant rotorpy: motor time constant tau_m [s], overrides [plant].motor_tau (default 0)")
    _add_common(ru)

    sub.add_parser("bounds", help="bounds studies (quav-harness bounds --help)", add_help=False)
    sub.add_parser("tune", help="tune the gains over several scenarios (quav-harness tune --help)",
                   add_help=False)
    sub.add_parser("robustness", help="Monte Carlo robustness study under faults (quav-harness robustness --help)",
                   add_help=False)
    sub.add_parser("longflight", help="an hour of flight: adaptation drift with and without bounds "
                                      "(quav-harness longflight --help)", add_help=False)
    sub.add_parser("linear", help="the PID baseline's linear design: margins and rise times per loop "
                                  "(quav-harness linear --help)", add_help=False)
    return parser


def apply_overrides(sc: Scenario, args: argparse.Namespace) -> Scenario:
    """The scenario with the command line's --variant, --dt, --disturbance* applied."""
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

def _fmt(v: Any, spec: str = ".3g") -> str:
    return "n/a" if v is None else format(v, spec)


def _summary(outcome: Any) -> str:
    m = outcome.metrics
    if outcome.diverged:
        t = outcome.divergence_time
        return (f"DIVERGED at t = {_fmt(t, '.3f')} s ({outcome.divergence_reason}); "
                f"metrics over the recorded part; flown in {outcome.wall_time_s:.2f} s")
    pe = m["max_abs_pos_err_after_5s_m"]
    ae = m["max_abs_att_err_25_30s_deg"]
    return (f"ok in {outcome.wall_time_s:.2f} s; max |e| after 5 s = ({_fmt(pe['x'])}, {_fmt(pe['y'])}, "
            f"{_fmt(pe['z'])}) m; max att err 25-30 s = ({_fmt(ae['phi'])}, {_fmt(ae['theta'])}, "
            f"{_fmt(ae['psi'])}) deg")


class _Progress:
    """One line per finished flight (through tqdm when it is installed and stderr is a terminal)."""

    def __init__(self, total: int, quiet: bool, stream: TextIO) -> None:
        self.quiet = quiet
        self.stream = stream
        self.bar: Any = None
        if not quiet and total > 1 and sys.stderr.isatty():
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="flight", leave=False, file=sys.stderr)
            except ImportError:
                self.bar = None

    def write(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def done(self, outcome: Any, n_done: int, n_total: int) -> None:
        if self.bar is not None:
            self.bar.update(1)
        if not self.quiet or outcome.diverged:
            self.write(f"[{n_done}/{n_total}] {outcome.flight.label}: {_summary(outcome)}")

    def beat(self, running: list[str], elapsed: float) -> None:
        if not self.quiet:
            self.write(f"  ... {elapsed:.0f} s elapsed, not finished yet: {', '.join(running)}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _err(msg: str) -> None:
    print(f"quav-harness: error: {msg}", file=sys.stderr, flush=True)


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
    from quav_harness.reproduce.runner import plan_flights, run_flights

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
    progress = _Progress(len(flights), args.quiet, sys.stdout)
    try:
        return run_flights(flights, jobs=args.jobs, progress=progress.done, heartbeat=progress.beat)
    finally:
        progress.close()


def _cmd_reproduce(args: argparse.Namespace) -> int:
    cases = [1, 2, 3] if args.case == "all" else [int(args.case)]
    gains = getattr(args, "gains", "paper")
    preset_path: Path | None = None
    if gains != "paper":
        preset_path = args.preset if args.preset is not None else builtin_preset_path(TUNED_PRESET)
    elif getattr(args, "preset", None) is not None:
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
    if not args.no_figures:
        from quav_harness.reproduce.runner import recorded_runs

        rec = recorded_runs(outcomes)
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


def _cmd_run(args: argparse.Namespace) -> int:
    plant: Any = None
    if args.plant == "rotorpy":
        from quav_harness.reproduce import rotorpy_plant

        sc = load_scenario(args.scenario)
        plant = rotorpy_plant.RotorPyPlant.from_scenario(sc, motor_tau=args.motor_tau)
        if not rotorpy_plant.available():
            _err("--plant rotorpy needs the optional extra: pip install '.[rotorpy]' (PyPI rotorpy)")
            return EXIT_FAILED
    else:
        if args.motor_tau is not None:
            raise ScenarioError("--motor-tau", "--motor-tau is only used with --plant rotorpy")
        sc = load_scenario(args.scenario)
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
        from quav_harness.reproduce.runner import recorded_runs

        ok, msgs = _figures([(folder, 0, list(sc.controllers))], recorded_runs(outcomes))
        for m in msgs:
            _note(m)
        if not ok:
            status = EXIT_FAILED
    print(f"total wall time: {time.perf_counter() - t0:.2f} s", flush=True)
    return status


def _cmd_bounds(argv: list[str]) -> int:
    try:
        from quav_harness.bounds import command as bounds
    except ImportError as exc:
        _err(f"the bounds command is not available (quav_harness.bounds.command: {exc})")
        return EXIT_FAILED
    rc = bounds.cli_main(argv)
    return int(rc) if rc is not None else EXIT_OK


def _cmd_tune(argv: list[str]) -> int:
    try:
        from quav_harness.tune import study as tune
    except ImportError as exc:
        _err(f"the tune command is not available (quav_harness.tune.study: {exc})")
        return EXIT_FAILED
    return int(tune.cli_main(argv))


def _cmd_module(name: str, argv: list[str]) -> int:
    """``quav-harness robustness|longflight|linear ...``: quav_harness.<name>.cli_main."""
    import importlib

    try:
        mod = importlib.import_module(f"quav_harness.studies.{name}")
    except ImportError as exc:
        _err(f"the {name} command is not available (quav_harness.studies.{name}: {exc})")
        return EXIT_FAILED
    return int(mod.cli_main(argv))


def main(argv: Sequence[str] | None = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    if args_list and args_list[0] in ("robustness", "longflight", "linear"):
        return _cmd_module(args_list[0], args_list[1:])
    if args_list and args_list[0] == "bounds":
        return _cmd_bounds(args_list[1:])
    if args_list and args_list[0] == "tune":
        return _cmd_tune(args_list[1:])
    parser = build_parser()
    args = parser.parse_args(args_list)
    try:
        if args.command == "reproduce":
            return _cmd_reproduce(args)
        if args.command == "run":
            return _cmd_run(args)
        parser.error(f"unknown command {args.command!r}")  # pragma: no cover
    except ScenarioError as exc:
        text = str(exc).splitlines()[0] if str(exc) else "invalid scenario"
        src = str(getattr(args, "scenario", "") or "")
        if src and not text.startswith(src):
            text = f"{src}: {text}"
        _err(text)
        return EXIT_USAGE
    except KeyboardInterrupt:  # pragma: no cover - interactive
        _err("interrupted")
        return 130
    return EXIT_OK  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
