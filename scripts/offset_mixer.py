#!/usr/bin/env python3
"""Why the paper's quad diverged on the judged flights (docs/vehicles.md, "The judged flights before and after").

    python scripts/offset_mixer.py [--rate 500] [--flight case1]

Paper case 1 as a judged flight of ``quav_harness.design.flights`` (rigid body, 20 ms lag,
5 ms delay) with ``paper-vehicle-robust``, no noise, the sensor 2 cm below the CoM and not told,
flown three ways: with the preset's own limits and no mixer (the judged flights until commit
392a8ea), through the realistic limits and the motor mixer (now), and now with the sensor at the
CoM. Prints whether it diverges and when, the share of controller steps with a rotor clipped by
the plant, the tilt command's swing and its main frequency over 5-20 s, the largest pitch and yaw
torques commanded there, and the judged flight's scores. One thread.
"""
from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from quav_harness.design.flights import Conditions, flight_scenario, score_columns
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.sim_config import to_sim_config

COLUMNS = ["t", "x", "y", "z", "x_d", "y_d", "z_d", "m", "m_hat", "theta_cmd", "U3", "U4"]


def main() -> int:
    import quavctl

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--flight", default="case1")
    a = ap.parse_args()
    preset = load_partial(resolve_preset("paper-vehicle-robust"))
    cond = Conditions(rate_hz=a.rate, noise_level=0.0, sensor_offset_m=0.02)
    now = flight_scenario(a.flight, "paper-quad", preset, cond)
    before = overlay_scenario(now, {"controller": {"actuator": preset["controller"]["actuator"],
                                                   "mixer": {"enabled": False}}}, "the preset's own limits")
    at_com = flight_scenario(a.flight, "paper-quad", preset, dataclasses.replace(cond, sensor_offset_m=0.0))
    runs = (("preset's limits, no mixer (before)", before), ("realistic limits and mixer (now)", now),
            ("now, sensor at the CoM", at_com))
    r = quavctl.simulate_batch([to_sim_config(sc, "asmc-arsmc") for _, sc in runs], threads=1, columns=COLUMNS)
    print(f"| paper-quad, {a.flight}, {a.rate:g} Hz, no noise | diverges | rotor clipped | tilt command swing, "
          "main frequency (5-20 s) | max abs U3, U4 (5-20 s) | worst error after 5 s | worst m_hat error |")
    print("|---|---|---|---|---|---|---|")
    for i, (label, _) in enumerate(runs):
        d = np.asarray(r["data"][i][: int(r["rows"][i])])
        w = d[(d[:, 0] >= 5.0) & (d[:, 0] < 20.0)]
        th = w[:, 9] - w[:, 9].mean()
        freq = np.fft.rfftfreq(len(th), float(w[1, 0] - w[0, 0]))
        f0 = float(freq[1:][np.argmax(np.abs(np.fft.rfft(th))[1:])])
        div = bool(r["diverged"][i])
        s = score_columns(label, d[:, :9], div, 0.0)
        clip = float(r["rotor_clip_steps"][i]) / max(1.0, float(r["control_steps"][i]))
        print(f"| {label} | {'at %.1f s' % float(r['divergence_time'][i]) if div else 'no'} | {100 * clip:.0f} % | "
              f"{float(np.abs(w[:, 9]).max()):.2f} rad, {f0:.1f} Hz | {float(np.abs(w[:, 10]).max()):.2f}, "
              f"{float(np.abs(w[:, 11]).max()):.2f} N m | "
              + ("-" if div else f"{s.pos_err_m:.3f} m") + " | " + ("-" if div else f"{100 * s.mass_err_share:.1f} %")
              + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
