#!/usr/bin/env python3
"""Candidate fixes for the untold offset's limit cycle on the judged flights and the design's draws.

    python scripts/offset_fix.py VEHICLE [--preset NAME|FILE] [--motor-tau S] [--samples 20] [--seed 11]
                                 [--variants base,lpf:0.03,pos:1.25,pos:1.25+lpf:0.03] [--offset 0.02]

Each variant is the preset (default: VEHICLE-designed, paper-vehicle-robust for paper-quad) with
``lpf:TAU``, the ASMC's lateral velocity low-pass ``asmc.vel_filter_tau = (TAU, TAU, 0)`` [s], and/or
``pos:S``, the position loop S times slower by the scaling law's own table (``design.command.candidate_preset``:
c1, r / S, beta1, beta2 / S^2), flown as ``quav-harness design`` scores a candidate
(``design.command.evaluate``: the judged flights at 250 and 500 Hz, the study's noise, 5 ms delay, the
sensor ``--offset`` below the CoM and not told, and ``--samples`` robustness draws per rate). Prints per
variant and rate: judged flights that fly, the worst error and m_hat error over them, the draws that fly
and diverge. One thread.
"""
from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import quav_harness.design.command as dc
import quav_harness.design.flights as df
from quav_harness.design.command import RATES_HZ, candidate_preset, evaluate
from quav_harness.scenario.files import load_partial, resolve_preset

_TAU: list[float] = [0.0]
_ORIGINAL = df.to_sim_config


def _patched(*args: Any, **kwargs: Any) -> Any:
    cfg = _ORIGINAL(*args, **kwargs)
    if _TAU[0] > 0.0:
        cfg.controller.asmc.vel_filter_tau = [_TAU[0], _TAU[0], 0.0]
    return cfg


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("vehicle")
    ap.add_argument("--preset", default=None)
    ap.add_argument("--motor-tau", type=float, default=0.02)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--offset", type=float, default=0.02)
    ap.add_argument("--variants", default="base,lpf:0.03,pos:1.25,pos:1.25+lpf:0.03")
    a = ap.parse_args()
    name = a.preset or ("paper-vehicle-robust" if a.vehicle == "paper-quad" else f"{a.vehicle}-designed")
    base = load_partial(resolve_preset(name))
    df.to_sim_config = _patched  # type: ignore[assignment]
    dc.to_sim_config = _patched  # type: ignore[assignment]
    cond0 = df.Conditions()
    if a.offset != cond0.sensor_offset_m:
        orig_cond = df.Conditions

        def cond(**kw: Any) -> df.Conditions:
            return dataclasses.replace(orig_cond(**kw), sensor_offset_m=a.offset)
        dc.Conditions = cond  # type: ignore[assignment,misc]
    print(f"| {a.vehicle} ({name}), sensor {100 * a.offset:g} cm below, {a.samples} draws, seed {a.seed} | "
          + " | ".join(f"{r:g} Hz: judged fly; worst error; worst m_hat | {r:g} Hz draws fly / diverge"
                       for r in RATES_HZ) + " |")
    print("|---|" + "---|---|" * len(RATES_HZ))
    for var in a.variants.split(","):
        tau, stretch = 0.0, 1.0
        for part in var.split("+"):
            if part.startswith("lpf:"):
                tau = float(part[4:])
            elif part.startswith("pos:"):
                stretch = float(part[4:])
            elif part != "base":
                raise SystemExit(f"unknown variant part {part!r}")
        _TAU[0] = tau
        preset = candidate_preset(base, 1.0, stretch, 1.0) if stretch != 1.0 else base
        c = evaluate(preset, a.vehicle, 1.0, stretch, a.motor_tau, a.samples, a.seed)
        cells = []
        for i, r in enumerate(RATES_HZ):
            cells.append(df.judged_cell(c.flights[r]))
            cells.append(f"{c.mc[i].flies}/{c.mc[i].n} / {c.mc[i].diverges}" if c.mc else "-")
        print(f"| {var} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
