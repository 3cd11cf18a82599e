#!/usr/bin/env python3
"""The shipped gains on the rigid-body plant: motor lag x control rate x case.

Flies the paper's cases 1-3 with Table 2's gains and with the tuned preset
(python/quav_harness/scenario/presets/paper-vehicle-tuned.toml) on the rigid-body plant
(include/quavctl/sim/rigid_body.hpp, [plant] model = "rigid_body") for each
motor_tau and control rate, and on eq. (4) (the instant actuator) for reference,
and prints one markdown table: max position / attitude / mass errors after 5 s,
the divergence time, and the share of plant steps with a rotor command clipped.

    .venv/bin/python scripts/rigid_body_study.py                      # 30 s flights, 2 threads
    .venv/bin/python scripts/rigid_body_study.py --taus 0 0.02 --rates 500 --cases 1

The control rate is set through [sim] control_every = round(1 / (rate dt)).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import math
import sys
import time
from typing import Any

import numpy as np

import quavctl
from quav_harness.reproduce.metrics import compute_metrics, derived_errors
from quav_harness.scenario import Scenario, apply_preset, builtin_preset_path, builtin_scenario, to_sim_config
from quav_harness.scenario.schema import PlantSection

GAINS = ("table2", "tuned")


@dataclasses.dataclass(frozen=True)
class Flight:
    gains: str
    case: int
    plant: str  # "paper" or "rigid_body"
    tau: float
    rate: float


def scenario_of(f: Flight, dt: float, duration: float) -> Scenario:
    sc = builtin_scenario(f.case)
    if f.gains == "tuned":
        sc = apply_preset(sc, builtin_preset_path("paper-vehicle-tuned"))
    every = int(round(1.0 / (f.rate * dt)))
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, dt=dt, control_every=every, duration=duration))
    if f.plant == "rigid_body":
        sc = dataclasses.replace(sc, plant=PlantSection(model="rigid_body", motor_tau=f.tau))
    return sc


def fly(f: Flight, dt: float, duration: float) -> dict[str, Any]:
    sc = scenario_of(f, dt, duration)
    res = quavctl.simulate(to_sim_config(sc, "asmc-arsmc"))
    cols = {c: np.asarray(res.column(c), dtype=float) for c in res.columns}
    m = compute_metrics({**cols, **derived_errors(cols)}, duration=duration, diverged=bool(res.diverged),
                        divergence_time=res.divergence_time)

    def worst(d: dict[str, float | None]) -> float | None:
        vals = [v for v in d.values() if v is not None]
        return max(vals) if vals else None

    return {
        "pos": worst(m["max_abs_pos_err_after_5s_m"]),
        "att": worst(m["max_abs_att_err_after_5s_deg"]),
        "mass": m["max_abs_mass_err_after_5s_kg"],
        "div": res.divergence_time if res.diverged else None,
        "clip": 100.0 * res.rotor_clip_steps / max(res.plant_steps, 1),
    }


def fmt(v: float | None, spec: str) -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, spec)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--taus", type=float, nargs="+", default=[0.0, 0.02, 0.05], help="motor_tau values [s]")
    ap.add_argument("--rates", type=float, nargs="+", default=[250.0, 500.0, 1000.0], help="control rates [Hz]")
    ap.add_argument("--cases", type=int, nargs="+", default=[1, 2, 3], choices=[1, 2, 3])
    ap.add_argument("--gains", nargs="+", default=list(GAINS), choices=GAINS)
    ap.add_argument("--dt", type=float, default=1e-4, help="plant step [s] (default 1e-4)")
    ap.add_argument("--duration", type=float, default=30.0, help="flight length [s]")
    ap.add_argument("--jobs", type=int, default=2, help="threads (the simulator releases the GIL)")
    ap.add_argument("--no-paper", action="store_true", help="skip the eq. (4) reference rows")
    a = ap.parse_args(argv)
    for r in a.rates:
        k = 1.0 / (r * a.dt)
        if abs(k - round(k)) > 1e-9 or round(k) < 1:
            ap.error(f"--rates {r:g}: 1 / (rate dt) = {k:g} must be a whole number of plant steps")
    flights = [Flight(g, c, "rigid_body", tau, r) for g in a.gains for c in a.cases for tau in a.taus for r in a.rates]
    if not a.no_paper:
        flights += [Flight(g, c, "paper", 0.0, r) for g in a.gains for c in a.cases for r in a.rates]
    t0 = time.perf_counter()
    with cf.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        results = list(pool.map(lambda f: fly(f, a.dt, a.duration), flights))
    wall = time.perf_counter() - t0
    print(f"dt = {a.dt:g} s, {a.duration:g} s flights, errors are maxima after 5 s (any axis); "
          f"{len(flights)} flights in {wall:.0f} s\n")
    print("| gains | case | plant | motor_tau [ms] | rate [Hz] | pos err [m] | att err [deg] | mass err [kg] "
          "| diverged at [s] | rotors clipped [% steps] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    order = sorted(range(len(flights)), key=lambda i: (GAINS.index(flights[i].gains), flights[i].case,
                                                       flights[i].plant != "paper", flights[i].tau,
                                                       flights[i].rate))
    for i in order:
        f, r = flights[i], results[i]
        plant = "eq. (4)" if f.plant == "paper" else "rigid body"
        tau = "-" if f.plant == "paper" else f"{1000 * f.tau:g}"
        print(f"| {f.gains} | {f.case} | {plant} | {tau} | {f.rate:g} | {fmt(r['pos'], '.4f')} | "
              f"{fmt(r['att'], '.4f')} | {fmt(r['mass'], '.4f')} | {fmt(r['div'], '.2f')} | {r['clip']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
