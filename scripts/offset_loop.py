#!/usr/bin/env python3
"""Which loop the untold sensor offset closes (docs/vehicles.md, "The untold offset's limit cycle").

    python scripts/offset_loop.py [--rate 500] [--flight case1] [--table all|paths|offset|gains|filter]
                                  [--vehicle paper-quad] [--preset paper-vehicle-robust] [--noise 0]
                                  [--pos-stretch S]

One judged flight (``quav_harness.design.flights``: rigid body, the vehicle's rotors and realistic limits
through its mixer, 20 ms lag, 5 ms delay) with the preset and no noise, flown

- ``paths``: with the sensor 2 cm below the CoM moving only the measured position, only the measured
  velocity, or both (``MeasurementParams.offset_channels``), and at the CoM;
- ``offset``: with the sensor at -3..+8 cm along body z (below: the tilt-to-measured-acceleration gain
  g + h w^2 rises with frequency; above: it falls, to zero at w = sqrt(g / |h|));
- ``gains``: with the position loop's gains c1, r (x, y), beta1 (x, y) and the attitude TD's eps scaled
  one at a time, the sensor 2 cm below;
- ``filter``: with ``asmc.vel_filter_tau`` (the velocity low-pass of position_asmc.hpp) on x and y at 0-80 ms,
  the sensor 3 and 2 cm below, at the CoM and 3 cm above.

Prints the tilt command's swing (max |theta_cmd| and |phi_cmd| over 5-20 s) and its main frequency,
the worst position error after 5 s and the worst m_hat error of the judged flight's score. One thread.
"""
from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from quav_harness.design.command import candidate_preset
from quav_harness.design.flights import Conditions, flight_scenario, score_columns
from quav_harness.scenario.files import load_partial, resolve_preset
from quav_harness.scenario.sim_config import to_sim_config

COLUMNS = ["t", "x", "y", "z", "x_d", "y_d", "z_d", "m", "m_hat", "phi_cmd", "theta_cmd"]
Tweak = Callable[[Any], None]


def _row(label: str, r: dict[str, Any], i: int) -> str:
    d = np.asarray(r["data"][i][: int(r["rows"][i])])
    div = bool(r["diverged"][i])
    if div:
        return f"| {label} | diverges at {float(r['divergence_time'][i]):.1f} s | - | - | - |"
    w = d[(d[:, 0] >= 5.0) & (d[:, 0] < 20.0)]
    tilt = np.maximum(np.abs(w[:, 9]), np.abs(w[:, 10]))
    th = w[:, 10] - w[:, 10].mean()
    freq = np.fft.rfftfreq(len(th), float(w[1, 0] - w[0, 0]))
    f0 = float(freq[1:][np.argmax(np.abs(np.fft.rfft(th))[1:])])
    s = score_columns(label, d[:, :9], div, 0.0)
    return (f"| {label} | {float(tilt.max()):.2f} rad | {f0:.1f} Hz | {s.pos_err_m:.3f} m | "
            f"{100 * s.mass_err_share:.1f} % |")


def fly(runs: list[tuple[str, Any, Tweak | None]]) -> None:
    import quavctl

    cfgs = []
    for _, sc, tweak in runs:
        cfg = to_sim_config(sc, "asmc-arsmc")
        if tweak is not None:
            tweak(cfg)
        cfgs.append(cfg)
    r = quavctl.simulate_batch(cfgs, threads=1, columns=COLUMNS)
    for i, (label, _, _) in enumerate(runs):
        print(_row(label, r, i), flush=True)


def _scale_xy(name: str, k: float) -> Tweak:
    def tweak(cfg: Any) -> None:
        v = np.array(getattr(cfg.controller.asmc, name), dtype=float)
        v[:2] *= k
        setattr(cfg.controller.asmc, name, v)
    return tweak


def _set(path: str, value: Any) -> Tweak:
    def tweak(cfg: Any) -> None:
        obj = cfg
        parts = path.split(".")
        for p in parts[:-1]:
            obj = getattr(obj, p)
        cur = getattr(obj, parts[-1])
        setattr(obj, parts[-1], value(cur) if callable(value) else value)
    return tweak


def _both(*tweaks: Tweak) -> Tweak:
    def tweak(cfg: Any) -> None:
        for t in tweaks:
            t(cfg)
    return tweak


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--flight", default="case1")
    ap.add_argument("--vehicle", default="paper-quad")
    ap.add_argument("--preset", default="paper-vehicle-robust")
    ap.add_argument("--motor-tau", type=float, default=0.02)
    ap.add_argument("--noise", type=float, default=0.0, help="the study's noise level (0: none)")
    ap.add_argument("--pos-stretch", type=float, default=1.0,
                    help="the position loop this many times slower (design.command.candidate_preset)")
    ap.add_argument("--table", default="all", choices=["all", "paths", "offset", "gains", "filter"])
    a = ap.parse_args()
    preset = load_partial(resolve_preset(a.preset))
    if a.pos_stretch != 1.0:
        preset = candidate_preset(preset, 1.0, a.pos_stretch, 1.0)
    cond = Conditions(rate_hz=a.rate, noise_level=a.noise, sensor_offset_m=0.02, motor_tau=a.motor_tau)

    def sc(h: float = 0.02) -> Any:
        return flight_scenario(a.flight, a.vehicle, preset, dataclasses.replace(cond, sensor_offset_m=h))

    label = a.preset + (f" (position loop x {a.pos_stretch:g} slower)" if a.pos_stretch != 1.0 else "")
    head = (f"| {a.vehicle}, {label}, {a.flight}, {a.rate:g} Hz, noise {a.noise:g} | tilt command swing (5-20 s) "
            "| main frequency | worst error after 5 s | worst m_hat error |\n|---|---|---|---|---|")
    if a.table in ("all", "paths"):
        print(head)
        fly([("sensor 2 cm below, moves position and velocity", sc(), None),
             ("moves the position only (velocity of the CoM)", sc(), _set("measurement.offset_channels", 1)),
             ("moves the velocity only (position of the CoM)", sc(), _set("measurement.offset_channels", 2)),
             ("sensor at the CoM", sc(0.0), None)])
    if a.table in ("all", "offset"):
        print(head)
        fly([(f"sensor {100 * h:+.1f} cm along body z" + (" (below)" if h > 0 else " (above)" if h < 0 else ""),
              sc(h), None) for h in (-0.03, -0.02, -0.01, 0.0, 0.005, 0.01, 0.015, 0.02, 0.03, 0.05, 0.08)])
    if a.table in ("all", "gains"):
        print(head)
        runs: list[tuple[str, Any, Tweak | None]] = [("as the preset", sc(), None)]
        for k in (0.5, 0.75, 1.5):
            runs.append((f"c1 x {k:g}", sc(), _set("controller.asmc.c1", lambda c, k=k: c * k)))
        for k in (0.5, 2.0):
            runs.append((f"r_x, r_y x {k:g}", sc(), _scale_xy("r", k)))
        for k in (0.0, 0.5, 2.0):
            runs.append((f"beta1_x, beta1_y x {k:g}", sc(), _scale_xy("beta1", k)))
        for eps in (0.06025, 0.15):
            runs.append((f"td.eps = {eps:g} s", sc(), _set("controller.td.eps", eps)))
        fly(runs)
    if a.table in ("all", "filter"):
        print(head)
        runs = []
        for tau in (0.0, 0.01, 0.02, 0.03, 0.05, 0.08):
            for h in (0.03, 0.02, 0.0, -0.03):
                runs.append((f"vel_filter_tau = {1000 * tau:g} ms, sensor {100 * h:+g} cm along body z", sc(h),
                             _set("controller.asmc.vel_filter_tau", [tau, tau, 0.0])))
        fly(runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
