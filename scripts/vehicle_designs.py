#!/usr/bin/env python3
"""The shipped vehicles with their designed presets (docs/vehicles.md, "Gains for a vehicle").

    python scripts/vehicle_designs.py [--samples N] [--seed S]

For every shipped vehicle: its authority and the scaling law's ratios from the paper's quad
(paper-vehicle-robust, 20 ms of lag), then its preset (the shipped designed one,
``scenario/presets/VEHICLE-designed.toml``; the law's scaled start when there is none) flown on
the judged flights of ``quav_harness.design.flights`` (cases 1-3, a 30 % payload drop, and the
drain of the vehicle's ``[payload]`` where its file has one, on the rigid body with the vehicle's
rotors and rotor lag, its realistic limits through the motor mixer, 5 ms delay, the study's
noise, the sensor 2 cm below the CoM, not told) at 250 and 500 Hz, and on N draws of the
robustness study per rate (as ``design`` flies them: rotor lag up to 50 ms, the study's delay, the
sensor up to 3 cm off; the ARSMC, and SMC and BSMC on the same position loop). The vehicles of ``OWN_TIME``, too slow for the paper's trajectories (the
table's rows at x 1 show it), fly them a second time in their own time (x k_pos, the law's ratio:
``scenario.time_stretch``; their presets were designed so, ``design --time-scale own``); the draws are
the study's own in both rows. Prints a markdown table. One thread, as on the shared machine.
"""
from __future__ import annotations

import argparse

from quav_harness.design.command import DEFAULT_PRESET, RATES_HZ, evaluate
from quav_harness.design.flights import judged_cell
from quav_harness.design.scaling import scale_preset, time_scales
from quav_harness.scenario.files import builtin_preset_path, load_partial
from quav_harness.scenario.vehicle_file import _shipped_dir, load_vehicle, shipped_vehicles

#: each vehicle's rotor lag [s] (its file's header says where from); the paper's quad: the presets' 20 ms
MOTOR_TAU = {"paper-quad": 0.02, "user-quad-1300g": 0.02, "rotorpy-hummingbird": 0.005, "crazyflie-2": 0.072,
             "quad-h-800g": 0.03, "hexa-sprayer-25kg": 0.08}
#: the vehicles that do not fly the paper's trajectories at the paper's speed (k_pos 3.6 and 5.5)
OWN_TIME = ("crazyflie-2", "hexa-sprayer-25kg")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args()
    paper = load_vehicle("paper-quad")[0]
    base = load_partial(builtin_preset_path(DEFAULT_PRESET))
    print("| vehicle | lag [ms] | authority r/p/y [rad/s^2] | k_phi, k_theta, k_psi; k_pos | preset | time | "
          + " | ".join(f"{r:g} Hz: judged flights that fly; worst error; worst m_hat" for r in RATES_HZ)
          + " | " + " | ".join(f"{r:g} Hz draws: ARSMC flies / SMC or BSMC / ARSMC diverges" for r in RATES_HZ) + " |")
    print("|---|---|---|---|---|---|" + "---|" * (2 * len(RATES_HZ)))
    for name in shipped_vehicles():
        v = load_vehicle(name)[0]
        tau = MOTOR_TAU.get(name, 0.02)
        start = scale_preset(base, paper, v, to_motor_tau=tau)
        ts = time_scales(paper, v, base["controller"]["actuator"], start["controller"]["actuator"], 0.02, tau)
        designed = _shipped_dir().parent / "presets" / f"{name}-designed.toml"
        if designed.exists():
            preset, label = load_partial(designed), f"{name}-designed"
        else:  # the paper's quad: the law maps the robust preset to itself
            preset, label = start, (DEFAULT_PRESET if start == base else "scaled start")
        mc: list[str] = []
        for k in (1.0, ts.k_pos) if name in OWN_TIME else (1.0,):
            # the draws are the study's own, in the paper's time: flown once, in the first row
            c = evaluate(preset, name, 1.0, 1.0, tau, a.samples if not mc else 0, a.seed, time_scale=k)
            cells = [judged_cell(c.flights[r]) for r in RATES_HZ]
            mc = mc or [f"{m.flies}/{m.n} / {m.others_flies} / {m.diverges}" for m in c.mc]
            print(f"| {name} | {1000 * tau:g} | {ts.authority_to[0]:.1f} / {ts.authority_to[1]:.1f} / "
                  f"{ts.authority_to[2]:.1f} | {ts.k_axis[0]:.2f}, {ts.k_axis[1]:.2f}, {ts.k_axis[2]:.2f}; {ts.k_pos:.2f} | "
                  f"{label} | x {k:.3g} | " + " | ".join(cells) + " | " + " | ".join(mc) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
