#!/usr/bin/env python3
"""Which test condition of the judged flights breaks a vehicle (docs/vehicles.md, "The shipped vehicles").

    python scripts/judged_flight_factors.py VEHICLE [--preset NAME|FILE] [--flight case1] [--rate 500]
                                            [--motor-tau S] [--time-scale K]

Flies one judged flight (``quav_harness.design.flights``) of VEHICLE with the preset (default: the
law's scaled start, ``paper-vehicle-robust`` mapped to the vehicle and its rotor lag) under the
full conditions, with each condition removed in turn (noise, sensor offset, delay), nominally, and
with each noise channel alone; prints the worst error after 5 s, the worst m_hat error and the
share of steps on a torque or motor limit. ``--time-scale K``: the flight in the vehicle's time
(trajectory and mass profile stretched by K, the error judged after K x 5 s). One thread.
"""
from __future__ import annotations

import argparse
import dataclasses
from typing import Any

from quav_harness.design.flights import STUDY_NOISE, Conditions, fly, flight_scenario
from quav_harness.design.scaling import scale_preset
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.vehicle_file import load_vehicle

CHANNELS = ("pos_std", "vel_std", "att_std", "rate_std")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vehicle")
    ap.add_argument("--preset", default=None)
    ap.add_argument("--flight", default="case1")
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--motor-tau", type=float, default=0.02)
    ap.add_argument("--time-scale", type=float, default=1.0)
    a = ap.parse_args()
    if a.preset is None:
        base = load_partial(resolve_preset("paper-vehicle-robust"))
        preset: dict[str, Any] = scale_preset(base, load_vehicle("paper-quad")[0], load_vehicle(a.vehicle)[0],
                                              to_motor_tau=a.motor_tau)
    else:
        preset = load_partial(resolve_preset(a.preset))
    full = Conditions(rate_hz=a.rate, motor_tau=a.motor_tau, time_scale=a.time_scale)
    quiet = dataclasses.replace(full, sensor_offset_m=0.0, delay_s=0.0)
    rows: list[tuple[str, Conditions, dict[str, Any] | None]] = [
        ("full conditions", full, None),
        ("no noise", dataclasses.replace(full, noise_level=0.0), None),
        ("no sensor offset", dataclasses.replace(full, sensor_offset_m=0.0), None),
        ("no delay", dataclasses.replace(full, delay_s=0.0), None),
        ("nominal (none of them)", dataclasses.replace(quiet, noise_level=0.0), None)]
    for i, ch in enumerate(CHANNELS):
        rows.append((f"only {ch} = {STUDY_NOISE[i]:g}", quiet,
                     {"measurement": {c: (STUDY_NOISE[i] if c == ch else 0.0) for c in CHANNELS}}))
    print(f"| {a.vehicle}, {a.flight}, {a.rate:g} Hz | worst error after {5 * a.time_scale:g} s | worst m_hat error | on a limit |")
    print("|---|---|---|---|")
    for label, cond, extra in rows:
        sc = flight_scenario(a.flight, a.vehicle, preset, cond)
        if extra is not None:
            sc = overlay_scenario(sc, extra, label)
        s = fly([sc], settle_s=cond.settle_s)[0]
        cells = ("diverges", "-") if s.diverged else (f"{s.pos_err_m:.3f} m", f"{100 * s.mass_err_share:.1f} %")
        print(f"| {label} | {cells[0]} | {cells[1]} | {100 * s.torque_duty:.1f} % |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
