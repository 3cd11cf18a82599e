#!/usr/bin/env python3
"""The sensor point off the CoM against the tuned cascade (docs/vehicles.md, "The sensor point").

    python scripts/sensor_offset.py [--preset paper-vehicle-tuned] [--controller asmc-arsmc]

Paper case 1 with the preset, on the rigid body with 20 ms of rotor lag, 500 Hz control
(plant step 2e-4 s), 5 ms of measurement delay and velocity and rate noise of 0.02 (m/s,
rad/s), 15 s: the sensor at the CoM, 2 cm below it (told to the controller through
measurement.offset_correction, or not) and 3 cm below (not told). Prints a markdown table of
the torque-limit duty (share of controller steps with SAT_U2..U4 or MOTOR_SAT) and the outcome.
"""
from __future__ import annotations

import argparse

import quavctl

from quav_harness.scenario.files import builtin_scenario, resolve_preset
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.sim_config import to_sim_config

CASES = ((0.0, False), (-0.02, False), (-0.02, True), (-0.03, False))


def flight(preset: str, controller: str, offset: float, told: bool) -> tuple[float, str]:
    sc = apply_preset(builtin_scenario(1), resolve_preset(preset))
    sc = overlay_scenario(sc, {
        "sim": {"duration": 15.0, "dt": 2e-4, "control_every": 10, "record_interval": 0.01},
        "plant": {"model": "rigid_body", "motor_tau": 0.02},
        "vehicle": {"sensor_offset": [0.0, 0.0, offset]},
        "measurement": {"offset_correction": [0.0, 0.0, offset if told else 0.0], "vel_std": 0.02,
                        "rate_std": 0.02, "delay_s": 0.005},
    })
    s = quavctl.simulate_batch([to_sim_config(sc, controller)], threads=1,
                               summary=quavctl.SummaryParams(settle_s=5.0))
    duty = float(s["torque_sat_steps"][0]) / max(1.0, float(s["control_steps"][0]))
    outcome = f"diverges at {float(s['divergence_time'][0]):.1f} s" if bool(s["diverged"][0]) else "flies"
    return duty, outcome


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-vehicle-tuned")
    ap.add_argument("--controller", default="asmc-arsmc")
    a = ap.parse_args()
    print("| sensor | told to the controller | torque-limit duty | outcome |")
    print("|---|---|---|---|")
    for offset, told in CASES:
        duty, outcome = flight(a.preset, a.controller, offset, told)
        where = "at the CoM" if offset == 0 else f"{-100 * offset:g} cm below"
        print(f"| {where} | {'yes' if told else ('' if offset == 0 else 'no')} | {100 * duty:.1f} % | {outcome} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
