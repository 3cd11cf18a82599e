"""The shipped gains on the rigid-body plant: motor lag x control rate x case.

Flies the paper's cases 1-3 (and the hold-out scenarios with --cases) with Table 2's
gains, the shipped tuned preset (python/quav_harness/scenario/presets/paper-vehicle-tuned.toml,
tuned with motor lag in the loop), the instant-actuator preset (paper-vehicle-ideal.toml)
or any preset file (--gains) on the rigid-body plant
(include/quavctl/sim/rigid_body.hpp, [plant] model = "rigid_body") for each
motor_tau and control rate, and on eq. (4) (the instant actuator) for reference,
and prints one markdown table: max position / attitude / mass errors after 5 s, the
worst mass error from 3 s after each payload step to the next one, the yaw's 10-90 %
rise time (from psi(0) to a constant psi_d), the divergence time, the share of recorded samples with
U1 on its limit, and the share of plant steps with a rotor command clipped.

    .venv/bin/python -m quav_harness.studies.rigid_body                      # 30 s flights, 2 threads
    .venv/bin/python -m quav_harness.studies.rigid_body --taus 0 0.02 --rates 500 --cases 1

The control rate is set through [sim] control_every = round(1 / (rate dt)).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import dataclasses
import math
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

import quavctl
from quav_harness.common.markdown import number_text, table
from quav_harness.flight.metrics import compute_metrics, derived_errors, mass_error_after_steps, yaw_step
from quav_harness.scenario import Scenario, apply_preset, builtin_preset_path, builtin_scenario, to_sim_config
from quav_harness.scenario.files import load_scenario
from quav_harness.scenario.schema import PlantSection

#: Named gain sets: the case files' own (Table 2) or a shipped preset.
PRESETS = {"table2": None, "tuned": "paper-vehicle-tuned", "ideal": "paper-vehicle-ideal"}
CASES = ("1", "2", "3", "holdout_figure8", "holdout_spiral")
RECOVER_S = 3.0  # the mass estimate is judged from this long after each payload step


@dataclasses.dataclass(frozen=True)
class Flight:
    gains: str
    case: str
    plant: str  # "paper" or "rigid_body"
    tau: float
    rate: float


def scenario_of(f: Flight, dt: float, duration: float | None) -> Scenario:
    if f.case.isdigit():
        sc = builtin_scenario(int(f.case))
    else:
        sc = load_scenario(builtin_scenario_path_named(f.case))
    preset = PRESETS.get(f.gains, f.gains)
    if preset is not None:
        sc = apply_preset(sc, builtin_preset_path(preset) if f.gains in PRESETS else preset)
    every = int(round(1.0 / (f.rate * dt)))
    sc = dataclasses.replace(sc, sim=dataclasses.replace(
        sc.sim, dt=dt, control_every=every, duration=sc.sim.duration if duration is None else duration))
    if f.plant == "rigid_body":
        sc = dataclasses.replace(sc, plant=PlantSection(model="rigid_body", motor_tau=f.tau))
    return sc


def builtin_scenario_path_named(name: str) -> Path:
    return Path(str(resources.files("quav_harness.scenario").joinpath("cases", f"{name}.toml")))


def u1_on_limit(u1: np.ndarray, sc: Scenario) -> float | None:
    """Percent of recorded samples with U1 on its upper limit (None: no actuator limits)."""
    act = sc.controller.actuator
    if act is None or not act.enabled or act.u1_max is None:
        return None
    return 100.0 * float(np.mean(u1 >= 0.999 * act.u1_max))


def fly(f: Flight, dt: float, duration: float | None) -> dict[str, Any]:
    sc = scenario_of(f, dt, duration)
    duration = sc.sim.duration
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
        "mass_rec": mass_error_after_steps(cols["t"], cols["m"], cols["m_hat"], RECOVER_S),
        "yaw_rise": None if (ys := yaw_step(cols["t"], cols["psi"], cols["psi_d"])) is None else ys.rise_time,
        "u1_lim": u1_on_limit(cols["U1"], sc),
        "div": res.divergence_time if res.diverged else None,
        "clip": 100.0 * res.rotor_clip_steps / max(res.plant_steps, 1),
    }


def fmt(v: float | None, spec: str) -> str:
    """A table cell: ``v`` with ``spec``, "-" when there is no value."""
    return number_text(v, spec, missing="-")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--taus", type=float, nargs="+", default=[0.0, 0.02, 0.05], help="motor_tau values [s]")
    ap.add_argument("--rates", type=float, nargs="+", default=[250.0, 500.0, 1000.0], help="control rates [Hz]")
    ap.add_argument("--cases", nargs="+", default=["1", "2", "3"], choices=CASES)
    ap.add_argument("--gains", nargs="+", default=["table2", "ideal"],
                    help=f"gain sets: {', '.join(PRESETS)} or a preset file (default table2 ideal)")
    ap.add_argument("--dt", type=float, default=1e-4, help="plant step [s] (default 1e-4)")
    ap.add_argument("--duration", type=float, default=None, help="flight length [s] (default: each file's)")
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
    print(f"dt = {a.dt:g} s, {'each file' if a.duration is None else a.duration}'s flight length, errors are maxima after 5 s (any axis); "
          f"{len(flights)} flights in {wall:.0f} s\n")
    order = sorted(range(len(flights)), key=lambda i: (a.gains.index(flights[i].gains), CASES.index(flights[i].case),
                                                       flights[i].plant != "paper", flights[i].tau,
                                                       flights[i].rate))
    rows = []
    for i in order:
        f, r = flights[i], results[i]
        rows.append([f.gains, f.case, "eq. (4)" if f.plant == "paper" else "rigid body",
                     "-" if f.plant == "paper" else f"{1000 * f.tau:g}", f"{f.rate:g}", fmt(r["pos"], ".4f"),
                     fmt(r["att"], ".4f"), fmt(r["mass"], ".4f"), fmt(r["mass_rec"], ".4f"),
                     fmt(r["yaw_rise"], ".3f"), fmt(r["div"], ".2f"), fmt(r["u1_lim"], ".1f"), f"{r['clip']:.1f}"])
    print("\n".join(table(["gains", "case", "plant", "motor_tau [ms]", "rate [Hz]", "pos err [m]", "att err [deg]",
                           "mass err [kg]", f"mass err {RECOVER_S:g} s after steps [kg]", "yaw rise [s]",
                           "diverged at [s]", "U1 on limit [%]", "rotors clipped [% steps]"], rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
