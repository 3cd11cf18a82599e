#!/usr/bin/env python3
"""Why the tuned ARSMC diverged in the Monte Carlo (docs/robustness.md, "Mechanism").

    python scripts/arsmc_mechanism.py [--samples 40] [--seed 2024] [--part sweeps|onset|ablation|all]
                                      [--ablation-samples 200]

ablation: the tuned gains (paper-vehicle-tuned.toml) on the first --ablation-samples draws, with
0-50 ms of rotor lag as drawn, one change at a time: sigma unbounded (the paper's law), the
shipped sigma_max = 1, the boundary layer and dead zone on top, no b_hat adaptation, k1 of roll
and pitch halved, the TD's eps 0.06 -> 0.1, and paper-vehicle-robust's changes; the ARSMC's
flies and diverges per change.

sweeps: one factor at a time on the first --samples draws of the robustness study (seed --seed):
the measurement delay over 0-20 ms with 20 ms of rotor lag, and the rotor lag over 0-50 ms with
10 ms of delay (every other factor as drawn); per law and preset, how many of the draws fly.

onset: the draws on which the tuned gains with sigma of (12) unbounded (the paper's law)
diverge, flown again with the recording: for each, when each internal signal first leaves its
normal range, before the divergence: |sigma| > 1 (the bound the shipped presets set),
J |b0_hat| > 0.05 N m (the adaptive switching term of (19)), |m_hat - m| > 0.5 kg, |TD
rate reference| > 5 rad/s (x2 of the roll/pitch TDs; x3 is not recorded), and the attitude
error above 0.3 rad. Prints markdown tables.
"""
from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from typing import Any

import numpy as np

import quavctl
from quav_harness.scenario.files import builtin_preset_path
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.studies.robustness import StudySettings, draw_samples, draw_scenario, fly_draws
from quav_harness.tune.space import merge_overlays

UNBOUNDED = {"controller": {"arsmc": {"sigma_max": 0.0}}}
#: (label, preset, controller, overlay)
ROWS: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("ARSMC, tuned gains, sigma unbounded (the paper's law)", "paper-vehicle-tuned", "asmc-arsmc", UNBOUNDED),
    ("ARSMC, paper-vehicle-tuned (sigma_max = 1)", "paper-vehicle-tuned", "asmc-arsmc", {}),
    ("ARSMC, paper-vehicle-robust", "paper-vehicle-robust", "asmc-arsmc", {}),
    ("SMC, paper-vehicle-tuned's position loop", "paper-vehicle-tuned", "asmc-smc", {}),
    ("BSMC, paper-vehicle-tuned's position loop", "paper-vehicle-tuned", "asmc-bsmc", {}),
    ("ARSMC, Table 2 (eq. 19 gains of the paper)", "", "asmc-arsmc", {}),
    ("SMC, Table 2's position loop", "", "asmc-smc", {}),
)
PERIOD_S = 4e-4  # the study's controller period (2 plant steps of 2e-4 s)


def _settings(preset: str, controller: str) -> StudySettings:
    return StudySettings(seed=0, controllers=(controller,), preset=str(builtin_preset_path(preset)) if preset else None,
                         motor_tau_max=0.05)


def _outcomes(samples: list[Any], preset: str, controller: str, overlay: dict[str, Any]) -> list[str]:
    recs = fly_draws(overlay, samples, _settings(preset, controller), controller, threads=2)
    return [r.outcome for r in recs]


def _flies(samples: list[Any], preset: str, controller: str, overlay: dict[str, Any]) -> int:
    return _outcomes(samples, preset, controller, overlay).count("flies")


def sweeps(samples: list[Any]) -> None:
    delays_ms = (0, 5, 10, 15, 20)
    lags_ms = (0, 10, 20, 35, 50)
    n = len(samples)
    print(f"One factor at a time, {n} draws (seed {args_seed}): flies of {n}\n")
    print("| law, preset | " + " | ".join(f"delay {d} ms" for d in delays_ms) + " | "
          + " | ".join(f"lag {t} ms" for t in lags_ms) + " |")
    print("|---|" + "---|" * (len(delays_ms) + len(lags_ms)))
    for label, preset, ctl, overlay in ROWS:
        cells = []
        for d in delays_ms:
            ss = [dataclasses.replace(s, delay=round(d * 1e-3 / PERIOD_S), motor_tau=0.02) for s in samples]
            cells.append(str(_flies(ss, preset, ctl, overlay)))
        for t in lags_ms:
            ss = [dataclasses.replace(s, delay=round(10e-3 / PERIOD_S), motor_tau=t * 1e-3) for s in samples]
            cells.append(str(_flies(ss, preset, ctl, overlay)))
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
    print("\n(delay sweep at 20 ms of rotor lag; lag sweep at 10 ms of delay)\n")


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    i = np.flatnonzero(mask)
    return float(t[i[0]]) if i.size else None


def onset(samples: list[Any]) -> None:
    label, preset, ctl, overlay = ROWS[0]
    inertia = np.array([4e-3, 4e-3, 8e-3])
    leads: dict[str, list[float]] = {k: [] for k in ("sigma", "switch", "m_hat", "td_rate", "att_err")}
    count: dict[str, int] = {k: 0 for k in leads}
    n_div = 0
    for s in samples:
        res = quavctl.simulate(to_sim_config(draw_scenario(s, _settings(preset, ctl), overlay), ctl))
        if not res.diverged:
            continue
        n_div += 1
        c = {k: np.asarray(res.column(k), dtype=float) for k in res.columns}
        t, t_div = c["t"], float(res.divergence_time)
        sig = np.max(np.abs(np.c_[c["sigma_phi"], c["sigma_theta"], c["sigma_psi"]]), axis=1)
        sw = np.max(np.abs(np.c_[c["b0_phi"], c["b0_theta"], c["b0_psi"]]) * inertia, axis=1)
        td = np.max(np.abs(np.c_[c["phi_ref_dot"], c["theta_ref_dot"]]), axis=1)
        att = np.max(np.abs(np.c_[c["e_phi"], c["e_theta"]]), axis=1)
        signals = {"sigma": sig > 1.0, "switch": sw > 0.05, "m_hat": np.abs(c["m_hat"] - c["m"]) > 0.5,
                   "td_rate": td > 5.0, "att_err": att > 0.3}
        for k, mask in signals.items():
            t0 = _first(t, mask)
            if t0 is not None:
                count[k] += 1
                leads[k].append(t_div - t0)
    print(f"Onset: {label}, {len(samples)} draws (seed {args_seed}), {n_div} diverge\n")
    print("| signal | leaves its range in | median lead before the divergence [s] |")
    print("|---|---|---|")
    names = {"sigma": "abs(sigma) > 1", "switch": "J abs(b0_hat) > 0.05 N m", "m_hat": "abs(m_hat - m) > 0.5 kg",
             "td_rate": "abs(TD rate reference) > 5 rad/s", "att_err": "abs(e_phi), abs(e_theta) > 0.3 rad"}
    for k in leads:
        med = f"{statistics.median(leads[k]):.2f}" if leads[k] else "-"
        print(f"| {names[k]} | {count[k]}/{n_div} | {med} |")
    print()


def _rp(key: str, value: float) -> dict[str, Any]:
    return {"controller": {"arsmc": {"phi": {key: value}, "theta": {key: value}}}}


def ablation(samples: list[Any]) -> None:
    from quav_harness.scenario.files import load_partial

    k1 = float(load_partial(builtin_preset_path("paper-vehicle-tuned"))["controller"]["arsmc"]["phi"]["k1"])
    layer = {"controller": {"arsmc": {"adapt_dead_zone": True, **{a: {"s_layer": 0.05} for a in ("phi", "theta", "psi")}}}}
    no_adapt = {"controller": {"arsmc": {a: {"eta0": 0.0, "eta1": 0.0, "eta2": 0.0} for a in ("phi", "theta", "psi")}}}
    rows: tuple[tuple[str, dict[str, Any]], ...] = (
        ("sigma unbounded (the paper's (12))", UNBOUNDED),
        ("sigma unbounded, no b_hat adaptation (eta = 0)", merge_overlays(UNBOUNDED, no_adapt)),
        ("sigma unbounded, boundary layer 0.05 and dead zone", merge_overlays(UNBOUNDED, layer)),
        ("sigma unbounded, roll/pitch k1 halved", merge_overlays(UNBOUNDED, _rp("k1", k1 / 2))),
        ("sigma unbounded, TD eps 0.1", merge_overlays(UNBOUNDED, {"controller": {"td": {"eps": 0.1}}})),
        ("sigma_max = 1 (paper-vehicle-tuned as shipped)", {}),
        ("sigma_max = 1, boundary layer 0.05 and dead zone", layer),
        ("sigma_max = 1, TD eps 0.1", {"controller": {"td": {"eps": 0.1}}}),
        ("sigma_max = 1, TD eps 0.1, roll/pitch k1 80 (paper-vehicle-robust)",
         merge_overlays({"controller": {"td": {"eps": 0.1}}}, _rp("k1", 80.0))),
    )
    n = len(samples)
    print(f"Ablation: the tuned gains, {n} draws (seed {args_seed}, 0-50 ms of rotor lag), the ARSMC\n")
    print("| change | flies | diverges |")
    print("|---|---|---|")
    for label, overlay in rows:
        out = _outcomes(samples, "paper-vehicle-tuned", "asmc-arsmc", overlay)
        print(f"| {label} | {out.count('flies')}/{n} | {out.count('diverges')}/{n} |", flush=True)
    print()


args_seed = 2024


def main(argv: list[str] | None = None) -> int:
    global args_seed
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=40)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--part", choices=("sweeps", "onset", "ablation", "all"), default="all")
    ap.add_argument("--ablation-samples", type=int, default=200)
    a = ap.parse_args(argv)
    args_seed = a.seed
    samples = draw_samples(a.samples, a.seed, 0.05)
    if a.part in ("onset", "all"):
        onset(samples)
    if a.part in ("sweeps", "all"):
        sweeps(samples)
    if a.part in ("ablation", "all"):
        ablation(draw_samples(a.ablation_samples, a.seed, 0.05))
    print("arsmc_mechanism: done", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
