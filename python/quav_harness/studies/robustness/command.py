"""``quav-harness robustness``: the arguments and the run (the study itself is in the package,
:mod:`quav_harness.studies.robustness`)."""

from __future__ import annotations

import argparse
import math
import sys
import time

from quav_harness.common.cli_args import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    Interrupted,
    add_jobs,
    add_out,
    add_quiet,
    exit_codes,
    number,
    resolve_jobs,
)
from quav_harness.common.cluster import ClusterError, open_executor
from quav_harness.common.progress import Progress
from quav_harness.scenario.files import builtin_scenario, resolve_preset
from quav_harness.scenario.overlay import apply_preset
from quav_harness.scenario.schema import CONTROLLERS
from quav_harness.scenario.vehicle_file import load_vehicle
from .flights import run_study
from .outcome import FlightRecord
from .outputs import write_outputs
from .settings import SETTLE_S, StudySettings


def _controllers(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    bad = [n for n in names if n not in CONTROLLERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: choose from {', '.join(CONTROLLERS)} (comma separated)")
    return names


def _rate(text: str) -> float:
    """``--rate``: a controller rate whose period is a whole number of plant steps (2e-4 s)."""
    try:
        hz = float(text)
    except ValueError:
        hz = math.nan
    k = 1.0 / (hz * StudySettings.dt) if math.isfinite(hz) and hz > 0 else math.nan
    if not (math.isfinite(k) and k >= 1.0 - 1e-9 and abs(k - round(k)) < 1e-6):
        raise argparse.ArgumentTypeError(f"{text} Hz: the controller period must be a whole number of plant steps "
                                         f"of {StudySettings.dt:g} s: 5000 / k Hz for k = 1, 2, ... (2500, 1000, "
                                         "500, 250, ...)")
    return hz


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness robustness``: the arguments (see :func:`run`)."""
    d = StudySettings()
    p.description = ("Seeded Monte Carlo of the controllers over disturbance scale and phase, mass "
                     "profile, initial offset, measurement noise and delay, with the actuator limits of a "
                     "realistic 2 kg quad; writes DIR/robustness/{flights.csv,summary.csv,summary.md,"
                     "study.json,robustness.png}. See docs/robustness.md.")
    add_out(p, "robustness/")
    p.add_argument("--samples", type=number(int, 1), default=d.samples, metavar="N",
                   help=f"samples (each flown by every controller; default {d.samples})")
    add_jobs(p, "flight chunks")
    p.add_argument("--seed", type=number(int, 0), default=d.seed, metavar="S", help=f"study seed (default {d.seed})")
    p.add_argument("--duration", type=number(float, SETTLE_S, 3600, lo_closed=False), default=d.duration, metavar="S",
                   help=f"flight length [s] (default {d.duration:g})")
    p.add_argument("--controllers", type=_controllers, default=d.controllers, metavar="LIST",
                   help="comma-separated subset of " + ", ".join(CONTROLLERS))
    p.add_argument("--preset", default=None, metavar="FILE",
                   help="overlay a preset (a partial scenario, e.g. paper-vehicle-tuned) on every case, so tuned "
                        "gains are judged here too")
    p.add_argument("--motor-tau-max", type=number(float, 0.0, 0.2), default=d.motor_tau_max, metavar="S",
                   help="fly the rigid-body plant ([plant] model = \"rigid_body\", its default rotors) with a rotor "
                        "lag drawn per sample, uniform in [0, S] s; the other draws stay those of the same seed "
                        "(default 0: eq. (4))")
    p.add_argument("--vehicle", default=None, metavar="FILE",
                   help="fly this vehicle (a vehicle file or a shipped vehicle's name, docs/vehicles.md) in every "
                        "case: masses drawn relative to its mass, the realistic limits scaled to it")
    p.add_argument("--sensor-offset-max", type=number(float, 0.0, 0.5), default=d.sensor_offset_max, metavar="M",
                   help="draw the sensor point per sample, up to M metres from the CoM in a uniform direction, "
                        "not told to the controller (default 0: at the CoM)")
    p.add_argument("--rate", type=_rate, default=1.0 / (d.dt * d.control_every), metavar="HZ",
                   help="controller rate [Hz]: 5000 / k for a whole k, e.g. 2500 (the default), 1000, 500, 250; "
                        "the drawn delays keep their length in seconds")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="fly on a Dask cluster: a scheduler address (tcp://host:8786) or 'local' for a "
                        "LocalCluster of --jobs workers (default: local threads; docs/scale.md)")
    p.add_argument("--chunk", type=number(int, 1, 10_000), default=4, metavar="K",
                   help="flights per task (default 4); the results do not depend on it")
    p.add_argument("--no-figures", action="store_true", help="no robustness.png")
    add_quiet(p, "the last line")
    p.epilog = exit_codes(done="done (a diverging flight is a result, not a failure)",
                          interrupted="the flights finished by then are written, marked as interrupted")


def run(args: argparse.Namespace) -> int:
    """``quav-harness robustness ...``; the exit status (the epilog of :func:`setup_parser`)."""
    preset = args.preset
    if preset is not None:
        try:
            preset = str(resolve_preset(preset))  # a file, or a shipped preset by name
        except (OSError, ValueError):
            pass  # reported below, as the file it names
    vehicle = args.vehicle
    if vehicle is not None:
        try:
            vehicle = str(load_vehicle(vehicle)[1])  # a file, or a shipped vehicle by name
        except (OSError, ValueError) as exc:
            print(f"quav-harness robustness: --vehicle {vehicle}: {str(exc).splitlines()[0]}", file=sys.stderr)
            return EXIT_USAGE
    settings = StudySettings(samples=args.samples, seed=args.seed, duration=args.duration,
                             controllers=args.controllers, preset=preset, motor_tau_max=args.motor_tau_max,
                             control_every=int(round(1.0 / (args.rate * StudySettings.dt))), vehicle=vehicle,
                             sensor_offset_max=args.sensor_offset_max)
    if settings.preset is not None:
        try:
            apply_preset(builtin_scenario(1), settings.preset)
        except (OSError, ValueError) as exc:
            print(f"quav-harness robustness: --preset {settings.preset}: {str(exc).splitlines()[0]}", file=sys.stderr)
            return EXIT_USAGE
    n = settings.samples * len(settings.controllers)
    # local threads: at most one per chunk; a LocalCluster: --jobs worker processes (a scheduler: its own workers)
    jobs = resolve_jobs(args.jobs, math.ceil(n / args.chunk) if args.scheduler is None else n)
    interrupted = False
    records: list[FlightRecord] = []
    t0 = time.perf_counter()
    try:
        with open_executor(args.scheduler, jobs) as ex:
            if not args.quiet:
                print(f"robustness: {settings.samples} samples x {len(settings.controllers)} controllers = {n} "
                      f"flights of {settings.duration:g} s on {ex.description} (seed {settings.seed})", flush=True)
            with Progress(n, "flight", args.quiet) as prog:
                every = max(1, n // 10)

                def on_flight(rec: FlightRecord, n_done: int, n_total: int) -> None:
                    prog.advance()
                    if not prog.has_bar and (n_done % every == 0 or n_done == n_total):
                        prog.line(f"[{n_done}/{n_total}] {prog.elapsed:.0f} s elapsed, ~{prog.eta():.0f} s to go "
                                  f"(last: sample {rec.sample.index} {rec.controller}: {rec.outcome})")

                try:
                    t0 = time.perf_counter()
                    records = run_study(settings, jobs=jobs, progress=on_flight, executor=ex, chunk=args.chunk)
                except Interrupted as exc:
                    records, interrupted = list(exc.partial), True
    except ClusterError as exc:
        print(f"quav-harness robustness: error: {exc}", file=sys.stderr, flush=True)
        return EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C before run_study's own handler (executor start-up): nothing finished
        interrupted = True
    wall = time.perf_counter() - t0
    out_dir = args.out / "robustness"
    paths = write_outputs(records, settings, out_dir, wall, figures=not args.no_figures,
                          command=getattr(args, "command_line", "quav-harness robustness"), interrupted=interrupted)
    if interrupted:
        print(f"robustness: interrupted after {len(records)} of {n} flights ({wall:.1f} s); the finished flights "
              f"are written in {out_dir} (marked as interrupted)", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(paths["summary_md"].read_text(encoding="utf-8"), end="")
    print(f"robustness: {n} flights in {wall:.1f} s wall time; results in {out_dir}", flush=True)
    return EXIT_OK
