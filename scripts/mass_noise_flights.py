#!/usr/bin/env python3
"""m_hat under the study's noise, flown: bias against spread, and what beta2 trades (docs/vehicles.md).

    python scripts/mass_noise_flights.py VEHICLE [--preset NAME|FILE] [--motor-tau S] [--rate 500]
                                         [--beta2 0.3,1,3] [--flight drop30] [--offset 0.02]
                                         [--vel-filter-tau XY,Z]

The judged flight (default the 30 % drop at 10 s, ``quav_harness.design.flights``) of VEHICLE with the
preset (default VEHICLE-designed; paper-vehicle-robust for paper-quad), beta2 scaled, under: no noise;
the study's full noise (level 1); each noise channel alone (the others, offset and delay kept); the full
noise with the sensor at the CoM. For the last constant-mass stretch (3 s after the change to the end) it
prints the mean of (m_hat - m) / m (the bias), its standard deviation about that mean (the spread), the
worst |m_hat - m| / m (the judged flight's score), the time after the change until m_hat is within 5 %
for good, the share of steps on a torque or motor limit, and the vertical thrust the law gets for
the vertical force it asks, mean(U1 cos(phi) cos(theta)) / mean(U_z) over that stretch (U1 as commanded,
the true attitude: below 1 when attitude jitter the command does not have tilts the thrust away). Every noise draw is the flight's own seed.
"""
from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np

from quav_harness.design.flights import DROP_AT_S, STUDY_NOISE, Conditions, flight_scenario
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.sim_config import to_sim_config

CHANNELS = ("pos_std", "vel_std", "att_std", "rate_std")


def main() -> int:
    import quavctl

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vehicle")
    ap.add_argument("--preset", default=None)
    ap.add_argument("--motor-tau", type=float, default=0.02)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--beta2", default="0.3,1,3")
    ap.add_argument("--flight", default="drop30")
    ap.add_argument("--offset", type=float, default=0.02)
    ap.add_argument("--vel-filter-tau", default="0,0", metavar="XY,Z",
                    help="asmc.vel_filter_tau [s] on x, y and on z (position_asmc.hpp; default off)")
    a = ap.parse_args()
    name = a.preset or ("paper-vehicle-robust" if a.vehicle == "paper-quad" else f"{a.vehicle}-designed")
    base = load_partial(resolve_preset(name))
    full = Conditions(rate_hz=a.rate, motor_tau=a.motor_tau, sensor_offset_m=a.offset)
    change = DROP_AT_S if a.flight == "drop30" else 0.0
    print(f"| {a.vehicle} ({name}), {a.flight}, {a.rate:g} Hz, beta2 x | conditions | m_hat bias | spread (sd) | "
          "worst error | within 5 % after | on a limit | vertical thrust / U_z |")
    print("|---|---|---|---|---|---|---|---|")
    for b2 in (float(s) for s in a.beta2.split(",")):
        preset: dict[str, Any] = {**base, "controller": {**base["controller"], "asmc": {
            **base["controller"]["asmc"], "beta2": [float(x) * b2 for x in base["controller"]["asmc"]["beta2"]]}}}
        rows: list[tuple[str, Any]] = [
            ("no noise", flight_scenario(a.flight, a.vehicle, preset, dataclasses.replace(full, noise_level=0.0))),
            ("full noise", flight_scenario(a.flight, a.vehicle, preset, full)),
            ("full noise, sensor at the CoM",
             flight_scenario(a.flight, a.vehicle, preset, dataclasses.replace(full, sensor_offset_m=0.0)))]
        for i, ch in enumerate(CHANNELS):
            sc = flight_scenario(a.flight, a.vehicle, preset, full)
            rows.append((f"{ch} = {STUDY_NOISE[i]:g} alone", overlay_scenario(
                sc, {"measurement": {c: (STUDY_NOISE[i] if c == ch else 0.0) for c in CHANNELS}}, ch)))
        cfgs = [to_sim_config(sc, "asmc-arsmc") for _, sc in rows]
        txy, tz = (float(x) for x in a.vel_filter_tau.split(","))
        for cfg in cfgs:
            cfg.controller.asmc.vel_filter_tau = [txy, txy, tz]
        r = quavctl.simulate_batch(cfgs, threads=1, columns=["t", "m", "m_hat", "U1", "Uz", "phi", "theta"])
        for i, (label, _) in enumerate(rows):
            if bool(r["diverged"][i]):
                print(f"| {b2:g} | {label} | diverges | - | - | - | - | - |")
                continue
            d = np.asarray(r["data"][i][: int(r["rows"][i])])
            t, err = d[:, 0], (d[:, 2] - d[:, 1]) / d[:, 1]
            steady = t >= change + 3.0
            after = t >= change
            out = np.abs(err) > 0.05
            idx = np.nonzero(out & after)[0]
            settle = (float(t[idx[-1]]) - change + 0.01) if len(idx) else 0.0
            settle_s = "never" if len(idx) and idx[-1] == len(t) - 1 else f"{settle:.2f} s"
            duty = float(r["torque_sat_steps"][i]) / max(1.0, float(r["control_steps"][i]))
            e = err[steady]
            w = d[steady]
            vert = float(np.mean(w[:, 3] * np.cos(w[:, 5]) * np.cos(w[:, 6])) / np.mean(w[:, 4]))
            print(f"| {b2:g} | {label} | {100 * float(e.mean()):+.2f} % | {100 * float(e.std()):.2f} % | "
                  f"{100 * float(np.abs(e).max()):.1f} % | {settle_s} | {100 * duty:.1f} % | {vert:.4f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
