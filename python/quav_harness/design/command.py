"""``quav-harness design VEHICLE``: a preset for a vehicle, from the paper's gains, and a report of what it reaches.

    quav-harness design VEHICLE.toml [--out DIR] [--budget-min N] [--preset NAME|FILE]
                                     [--motor-tau S] [--time-scale 1|own|K] [--samples N]
                                     [--seed S] [--jobs J]

1. **The scaled start**: the preset (default ``paper-vehicle-robust``, stated for the paper's
   quad with 20 ms of rotor lag) mapped to the vehicle by the scaling law
   (``design.scaling.scale_preset``).
2. **The robust search**: the law fixes the time scales up to how fast each loop is flown
   against them. The search flies a grid around the start: the attitude loop stretched by
   ``ATT_STRETCHES``, the position loop by k_pos^``POS_POWERS`` (both by the law's own table,
   ``design.scaling.stretch``: every rate / s, lam x s^alpha, ...), with and without the
   ARSMC's rate filter and the mass adaptation beta2 in the combinations ``VARIANTS`` (the filter's
   time constants on the paper's quad, moved to the vehicle's attitude time scale k_rp like every
   other time: the rate noise reaches the torques, the rotors and m_hat through e_dot; with the
   noise's bias gone, a slower beta2 takes the white noise's part out of m_hat), and scores each
   on the judged flights
   (``design.flights``: cases 1-3 and a 30 % payload drop, and the drain of the vehicle's
   ``[payload]`` if its file has one, at 250 and 500 Hz, in the vehicle's own time with
   ``--time-scale`` (``own``: the law's k_pos; for a vehicle too slow for the paper's
   trajectories), the vehicle's rotors and realistic limits through its mixer, 5 ms delay,
   the study's noise, a 2 cm sensor offset not told to the controller: claims-style terms,
   flies and m_hat within 5 %) and on ``--samples`` draws per rate of the robustness study as issue 23
   judges a preset (``studies.robustness.draw_samples``/``draw_scenario`` for the vehicle: rotor lag up to
   50 ms, the study's delay and noise, the sensor up to 3 cm off, 15 s; flown by the ARSMC and, with the
   same position loop, by SMC and BSMC). The best has the fewest failures (``Candidate.rank``: no
   divergence first, then the share of judged flights not within 0.5 m plus the share of draws the
   ARSMC does not fly, then the share whose m_hat misses 5 %, then how far the judged flights are from
   both criteria; SMC's and
   BSMC's draws are reported beside it, not ranked on, since a deficit against them is smallest where
   the position loop makes them fail too). It stops starting candidates when
   ``--budget-min`` is spent.
   The tuner's own Monte Carlo term (``tune.study.fly_monte_carlo``) flies the paper
   vehicle's draws only (its settings carry no vehicle, rate or delay), so the search flies
   the same robustness draws through the study's public functions instead.
3. **Outputs** in ``DIR``: ``start.toml`` (the scaled preset), ``preset.toml`` (the chosen
   one), ``report.md`` (every candidate's scores and the wall time), ``report.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from quav_harness.common.cli_args import EXIT_OK, EXIT_USAGE, add_jobs, add_out, add_quiet, exit_codes, number, resolve_jobs
from quav_harness.common.markdown import fixed, percent, table
from quav_harness.design.flights import (
    FLY_THRESHOLD_M,
    MASS_TOL,
    Conditions,
    FlightScore,
    fly,
    flight_names,
    flight_scenario,
)
from quav_harness.design.scaling import PRESET_MOTOR_TAU_S, TimeScales, scale_preset, stretch, time_scales
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.schema import ScenarioError
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.vehicle_file import load_vehicle
from quav_harness.scenario.writer import dumps_toml
from quav_harness.studies.robustness import StudySettings, classify_summary, draw_samples, draw_scenario

#: the attitude loop's stretch against the scaled start
ATT_STRETCHES = (1.0, 0.8, 1.25)
#: the position loop's stretch, as a power of the law's k_pos: 0 the scaled start, -1 the source preset's speed
POS_POWERS = (0.0, -0.25, -0.5)
#: (the ARSMC's rate filter ArsmcParams::rate_filter_tau on the paper's quad [s], times the law's k_rp on the
#: vehicle; beta2 against the scaled start): off and 5 ms (a 32 Hz corner, the class of PX4's IMU_GYRO_CUTOFF,
#: whose default PX4 lowered to 30 Hz) at the scaled beta2, and 5 ms with beta2 x 0.3. Without the filter a
#: slower beta2 does not help: the rate noise's bias, not the white noise, is what moves m_hat there
#: (docs/vehicles.md, "m_hat under the study's noise"); with it, x 0.3 takes the rest.
VARIANTS = ((0.0, 1.0), (0.005, 1.0), (0.005, 0.3))
RATES_HZ = (250.0, 500.0)
DEFAULT_PRESET = "paper-vehicle-robust"
CONTROLLER = "asmc-arsmc"


@dataclasses.dataclass(frozen=True)
class McScore:
    rate_hz: float
    n: int
    flies: int                 # the ARSMC's draws that fly
    diverges: int              # the ARSMC's draws that diverge
    others_flies: int = 0      # the most draws SMC or BSMC flies (the same position loop, the same draws)
    any_flies: int = 0         # the draws any of the three flies


@dataclasses.dataclass(frozen=True)
class Candidate:
    k_att: float          # the attitude loop's stretch against the scaled start
    k_pos: float          # the position loop's
    rate_filter_tau: float  # the ARSMC's rate filter in the candidate [s] (0: off)
    preset: dict[str, Any]
    flights: dict[float, list[FlightScore]]   # rate -> judged flights
    mc: list[McScore]
    beta2: float = 1.0      # the mass adaptation's factor against the scaled start

    @property
    def judged_fail(self) -> int:
        return sum(not f.flies for fs in self.flights.values() for f in fs)

    @property
    def label(self) -> str:
        filt = f"rate filter {1e3 * self.rate_filter_tau:.3g} ms" if self.rate_filter_tau > 0 else "no rate filter"
        return f"att x{self.k_att:.3g}, pos x{self.k_pos:.3g}, {filt}" + (f", beta2 x{self.beta2:.3g}" if self.beta2 != 1.0 else "")

    def rank(self) -> tuple[int, int, float, float, float, float]:
        """Smaller is better: MC divergences; judged divergences; the share of judged flights not within
        0.5 m plus the share of MC draws the ARSMC does not fly (the flying first); the share of judged
        flights whose m_hat misses 5 %; the judged flights' margin (the mean over them of max(error /
        0.5 m, m_hat error / 5 %), 1 at the criterion's edge); the distance from the scaled start. The
        comparison laws' draws are reported, not ranked on: a deficit against them is smallest where
        the position loop makes them fail too."""
        flights = [f for fs in self.flights.values() for f in fs]
        n = max(1, len(flights))
        n_mc = sum(m.n for m in self.mc)
        far = sum(f.diverged or f.pos_err_m > FLY_THRESHOLD_M for f in flights)
        share = far / n + (sum(m.n - m.flies for m in self.mc) / n_mc if n_mc else 0.0)
        mass = sum(f.diverged or f.mass_err_share > MASS_TOL for f in flights) / n
        margin = sum(max(f.pos_err_m / FLY_THRESHOLD_M, f.mass_err_share / MASS_TOL) for f in flights) / n
        return (sum(m.diverges for m in self.mc), sum(f.diverged for f in flights), share, mass, margin,
                abs(self.k_att - 1.0) + abs(self.k_pos - 1.0) + (self.rate_filter_tau > 0) + abs(self.beta2 - 1.0))


#: the comparison laws of the robustness issue's criterion, flown on the same draws with the same position loop
COMPARED = ("asmc-smc", "asmc-bsmc")
#: the robustness study's draws as issue 23 judges a preset (``quav-harness robustness --vehicle V --preset P
#: --motor-tau-max 0.05 --sensor-offset-max 0.03``): rotor lag, delay, noise, offset drawn per sample
MC_MOTOR_TAU_MAX_S = 0.05
MC_SENSOR_OFFSET_MAX_M = 0.03


def monte_carlo(preset: Mapping[str, Any], vehicle: str, cond: Conditions, samples: int, seed: int,
                threads: int = 1) -> McScore:
    """``samples`` draws of the robustness study for ``vehicle`` as issue 23 judges a preset (masses relative
    to it, its realistic limits and rotors, rotor lag up to :data:`MC_MOTOR_TAU_MAX_S`, the study's delay and
    noise, the sensor up to :data:`MC_SENSOR_OFFSET_MAX_M` off and not told), at ``cond``'s control rate,
    flown by the ARSMC and by the comparison laws :data:`COMPARED` with ``preset``'s position loop."""
    import quavctl

    laws = (CONTROLLER, *COMPARED)
    st = StudySettings(samples=samples, seed=seed, controllers=laws, dt=cond.plant_dt,
                       control_every=cond.control_every, duration=cond.duration, vehicle=vehicle,
                       motor_tau_max=MC_MOTOR_TAU_MAX_S, sensor_offset_max=MC_SENSOR_OFFSET_MAX_M)
    draws = draw_samples(samples, seed, **st.draw_args())
    scs = [draw_scenario(smp, st, preset) for smp in draws]
    cfgs = [to_sim_config(sc, law) for law in laws for sc in scs]
    summ = quavctl.simulate_batch(cfgs, threads=max(1, threads), summary=quavctl.SummaryParams(settle_s=st.settle_s))
    n = len(draws)
    outcomes = [[classify_summary(summ, k * n + i, smp, law, st).outcome for i, smp in enumerate(draws)]
                for k, law in enumerate(laws)]
    flies = [[o == "flies" for o in row] for row in outcomes]
    return McScore(rate_hz=cond.rate_hz, n=n, flies=sum(flies[0]), diverges=outcomes[0].count("diverges"),
                   others_flies=max(sum(f) for f in flies[1:]), any_flies=sum(any(col) for col in zip(*flies)))


def candidate_preset(start: Mapping[str, Any], k_att: float, k_pos: float, beta2: float = 1.0,
                     rate_filter_tau: float = 0.0) -> dict[str, Any]:
    """The scaled start with the ARSMC's rate filter ``rate_filter_tau`` [s, in the start's time] when > 0,
    then its attitude loop k_att and position loop k_pos times slower, and beta2 x ``beta2``."""
    if rate_filter_tau > 0:
        start = {**start, "controller": {**start["controller"], "arsmc": {
            **start["controller"].get("arsmc", {}), "rate_filter_tau": rate_filter_tau}}}
    out = stretch(start, k_att, k_pos)
    asmc = out.get("controller", {}).get("asmc")
    if beta2 != 1.0 and isinstance(asmc, dict) and "beta2" in asmc:
        asmc["beta2"] = [float(b) * beta2 for b in asmc["beta2"]]
    return out


def _rate_filter_tau(preset: Mapping[str, Any]) -> float:
    ctl = preset.get("controller")
    arsmc = ctl.get("arsmc") if isinstance(ctl, Mapping) else None
    return float(arsmc.get("rate_filter_tau", 0.0)) if isinstance(arsmc, Mapping) else 0.0


def evaluate(preset: Mapping[str, Any], vehicle: str, k_att: float, k_pos: float, motor_tau: float,
             samples: int, seed: int, threads: int = 1, time_scale: float = 1.0, beta2: float = 1.0) -> Candidate:
    flights: dict[float, list[FlightScore]] = {}
    mc: list[McScore] = []
    for rate in RATES_HZ:
        cond = Conditions(rate_hz=rate, motor_tau=motor_tau, time_scale=time_scale)
        flights[rate] = fly([flight_scenario(n, vehicle, preset, cond) for n in flight_names(vehicle)], CONTROLLER,
                            threads, cond.settle_s)
        if samples > 0:  # the robustness study's own draws, in the paper's time
            mc.append(monte_carlo(preset, vehicle, Conditions(rate_hz=rate, duration=15.0), samples, seed, threads))
    return Candidate(k_att=k_att, k_pos=k_pos, rate_filter_tau=_rate_filter_tau(preset), beta2=beta2,
                     preset=dict(preset), flights=flights, mc=mc)


def resolve_time_scale(arg: str | float, ts: TimeScales) -> float:
    """``--time-scale``: 1 (the paper's trajectories as printed), ``own`` (the law's k_pos) or a number >= 1."""
    if arg == "own":
        return max(1.0, ts.k_pos)
    try:
        k = float(arg)
    except ValueError:
        k = math.nan
    if not k >= 1.0:
        raise ValueError(f"--time-scale = {arg!r} is outside the allowed range [1, inf) or 'own'")
    return k


def design(vehicle: str, preset_arg: str = DEFAULT_PRESET, motor_tau: float = PRESET_MOTOR_TAU_S,
           budget_s: float = 1800.0, samples: int = 50, seed: int = 11, threads: int = 1,
           log: Callable[[str], None] = lambda _m: None,
           time_scale: str | float = 1.0) -> tuple[dict[str, Any], list[Candidate], TimeScales, float]:
    """The scaled start, then the search over the grid of the module docstring within ``budget_s``;
    returns (start preset, candidates in the order flown, the law's ratios, wall time)."""
    t0 = time.monotonic()
    v, _ = load_vehicle(vehicle)
    paper, _ = load_vehicle("paper-quad")
    base = load_partial(resolve_preset(preset_arg))
    start = scale_preset(base, paper, v, from_motor_tau=PRESET_MOTOR_TAU_S, to_motor_tau=motor_tau)
    ts = time_scales(paper, v, base["controller"]["actuator"], start["controller"]["actuator"],
                     PRESET_MOTOR_TAU_S, motor_tau)
    log(f"design: {vehicle}: k_phi, k_theta, k_psi = {ts.k_axis[0]:.3g}, {ts.k_axis[1]:.3g}, {ts.k_axis[2]:.3g}; "
        f"k_pos = {ts.k_pos:.3g}; mass ratio {ts.mass_ratio:.3g}")
    stretch_k = resolve_time_scale(time_scale, ts)
    if stretch_k != 1.0:
        log(f"design: the judged flights in the vehicle's time: trajectories and mass profiles x {stretch_k:.3g}")
    cands: list[Candidate] = []
    # each distinct candidate once (k_pos = 1 makes the position powers coincide)
    grid = list(dict.fromkeys((a, ts.k_pos ** p, f * ts.k_rp, b) for f, b in VARIANTS for p in POS_POWERS
                              for a in ATT_STRETCHES))
    for k_att, k_pos, filt, b2 in grid:
        if cands and time.monotonic() - t0 > budget_s:
            log(f"design: budget spent; {len(grid) - len(cands)} candidates not flown")
            break
        c = evaluate(candidate_preset(start, k_att, k_pos, b2, rate_filter_tau=filt), vehicle, k_att, k_pos,
                     motor_tau, samples, seed, threads, stretch_k, b2)
        cands.append(c)
        mc = ", ".join(f"{m.rate_hz:g} Hz {m.flies}/{m.n} fly (SMC/BSMC best {m.others_flies}), {m.diverges} diverge"
                       for m in c.mc)
        log(f"design: {c.label}: {c.judged_fail} of {sum(len(f) for f in c.flights.values())} judged flights "
            f"fail; MC {mc}; {time.monotonic() - t0:.0f} s")
    return start, cands, ts, time.monotonic() - t0


def best(cands: list[Candidate]) -> Candidate:
    return min(cands, key=Candidate.rank)


def report_markdown(vehicle: str, preset_arg: str, start_ts: TimeScales, cands: list[Candidate], chosen: Candidate,
                    wall_s: float, command: str, samples: int, seed: int, time_scale: float = 1.0) -> str:
    ts = start_ts
    names = [f.name for f in cands[0].flights[RATES_HZ[0]]] if cands else list(flight_names(vehicle))
    lines = [f"# Designed preset for `{vehicle}`", "", f"    {command}", "",
             f"Start: `{preset_arg}` scaled by the law (docs/vehicles.md, \"Gains for a vehicle\"): "
             f"roll/pitch/yaw authority {ts.authority_to[0]:.1f} / {ts.authority_to[1]:.1f} / {ts.authority_to[2]:.1f} "
             f"rad/s^2 against the paper's {ts.authority_from[0]:.1f} / {ts.authority_from[1]:.1f} / "
             f"{ts.authority_from[2]:.1f}; thrust-to-weight {ts.tw_to:.3g} (paper {ts.tw_from:.3g}); "
             f"k_phi, k_theta, k_psi = {ts.k_axis[0]:.3f}, {ts.k_axis[1]:.3f}, {ts.k_axis[2]:.3f}; "
             f"k_pos = {ts.k_pos:.3f}; mass ratio {ts.mass_ratio:.4g}.", "",
             "Conditions of every flight: the rigid body with the vehicle's rotor lag and its rotors (those its file "
             "describes, else the paper's X with rotors of thrust-to-weight 2), the vehicle's realistic limits "
             "(tilt 0.6 rad, the motor mixer allocating to those rotors; `scenario.vehicle_limits.vehicle_limits`), "
             "5 ms of measurement delay, the robustness study's noise standard deviations at level 1 "
             "(0.05 m, 0.1 m/s, 0.01 rad, 0.1 rad/s), the sensor 2 cm below the CoM and not told to the controller. "
             + (f"The cases in the vehicle's own time: trajectories, mass profiles and durations stretched by "
                f"{time_scale:.3g} (the disturbance, noise and delay as they are). " if time_scale != 1.0 else "")
             + f"A judged flight *flies* when it stays bounded, within 0.5 m after {5.0 * time_scale:.3g} s, and m_hat "
             "is within 5 % of the (smallest) true mass outside the 3 s after each change. "
             f"Monte Carlo: {samples} draws of the robustness study per rate (seed {seed}), masses relative to the "
             "vehicle, its realistic limits and rotors, rotor lag up to 50 ms, the study's delay and noise, the sensor "
             "up to 3 cm off and not told, 15 s; outcome as the study classifies it; flown by the ARSMC and, with the "
             "same position loop, by SMC and BSMC (the better of the two in its own column).", ""]
    rows: list[list[str]] = []
    for c in cands:
        for i, rate in enumerate(RATES_HZ):
            cells = []
            for f in c.flights[rate]:
                if f.diverged:
                    cells.append("diverges")
                else:
                    cells.append(f"{fixed(f.pos_err_m, 3)} m, m_hat {percent(f.mass_err_share, 1)}"
                                 + ("" if f.flies else " (fails)"))
            mc = c.mc[i] if i < len(c.mc) else None
            mcs = (f"{mc.flies}/{mc.n}", f"{mc.others_flies}/{mc.n}", f"{mc.diverges}/{mc.n}") if mc else ("", "", "")
            mark = " **chosen**" if c is chosen else ""
            rows.append([f"{c.label}{mark}", f"{rate:g}", *cells, *mcs])
    lines += table(["candidate", "rate [Hz]", *names, "MC flies", "MC: SMC or BSMC flies", "MC diverges"], rows)
    lines += ["", f"Chosen: {chosen.label} ({'every judged flight flies' if chosen.judged_fail == 0 else f'{chosen.judged_fail} judged flights fail'}). "
              f"Wall time {wall_s:.0f} s ({wall_s / 60:.1f} min) for {len(cands)} candidates.", ""]
    return "\n".join(lines)


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness design``: the arguments (see the module)."""
    p.description = ("A preset for a vehicle: the paper's gains scaled to it by the law of docs/vehicles.md, a short "
                     "robust search over the law's stretch, and a report; writes DIR/{start,preset}.toml, "
                     "DIR/report.md, DIR/report.json.")
    p.add_argument("vehicle", metavar="VEHICLE", help="vehicle file or shipped vehicle name (docs/vehicles.md)")
    add_out(p, "start.toml, preset.toml, report.md, report.json", Path("results/design"))
    p.add_argument("--budget-min", type=number(float, 0, lo_closed=False), default=30.0, metavar="N",
                   help="start no new candidate after N minutes (default 30)")
    p.add_argument("--preset", default=DEFAULT_PRESET, metavar="NAME|FILE",
                   help=f"the preset scaled to the vehicle (default {DEFAULT_PRESET})")
    p.add_argument("--motor-tau", type=number(float, 0, 1, lo_closed=False), default=PRESET_MOTOR_TAU_S, metavar="S",
                   help=f"the vehicle's rotor time constant [s] (default {PRESET_MOTOR_TAU_S:g})")
    p.add_argument("--samples", type=number(int, 0), default=50, metavar="N",
                   help="Monte Carlo draws per rate and candidate (default 50; 0: none)")
    p.add_argument("--seed", type=number(int, 0), default=11, metavar="S", help="Monte Carlo seed (default 11)")
    p.add_argument("--time-scale", default="1", metavar="1|own|K",
                   help="judge the cases in the vehicle's time: trajectories and mass profiles stretched by K >= 1, or "
                        "by the law's k_pos with 'own' (for a vehicle too slow for the paper's; default 1)")
    add_jobs(p, "simulator threads")
    add_quiet(p, "nothing")
    p.epilog = exit_codes("an unexpected failure of a flight")


def run(args: argparse.Namespace) -> int:
    threads = resolve_jobs(args.jobs, 8)
    log: Callable[[str], None] = (lambda _m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    try:
        start, cands, ts, wall = design(args.vehicle, args.preset, args.motor_tau, 60.0 * args.budget_min,
                                        args.samples, args.seed, threads, log, args.time_scale)
        stretch_k = resolve_time_scale(args.time_scale, ts)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        print(f"quav-harness: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    chosen = best(cands)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    cmd = getattr(args, "command_line", "quav-harness design")
    (out / "start.toml").write_text(dumps_toml(start, [f"{args.preset} scaled to {args.vehicle} by the law", cmd]))
    (out / "preset.toml").write_text(dumps_toml(chosen.preset, [
        f"designed for {args.vehicle}: {args.preset} scaled by the law, then {chosen.label}", cmd]))
    (out / "report.md").write_text(report_markdown(args.vehicle, args.preset, ts, cands, chosen, wall, cmd,
                                                   args.samples, args.seed, stretch_k))
    (out / "report.json").write_text(json.dumps({
        "vehicle": args.vehicle, "preset": args.preset, "wall_s": wall, "time_scale": stretch_k,
        "chosen": {"k_att": chosen.k_att, "k_pos": chosen.k_pos, "rate_filter_tau": chosen.rate_filter_tau,
                   "beta2": chosen.beta2},
        "k_axis": ts.k_axis, "k_pos": ts.k_pos,
        "candidates": [{"k_att": c.k_att, "k_pos": c.k_pos, "rate_filter_tau": c.rate_filter_tau, "beta2": c.beta2,
                        "flights": {str(r): [dataclasses.asdict(f) for f in fs] for r, fs in c.flights.items()},
                        "mc": [dataclasses.asdict(m) for m in c.mc]} for c in cands]}, indent=2))
    log(f"design: wrote {out / 'preset.toml'} and {out / 'report.md'} ({wall:.0f} s)")
    return EXIT_OK
