"""Control-rate sensitivity of each shipped preset (docs/rates.md).

Flies cases 1 and 2 with Table 2's gains (the case files) and with the tuned preset
(paper-vehicle-ideal.toml, the instant-actuator gains) on eq. (4) at dt = 1e-4 s, the controller every
`control_every` plant steps, with the TD's acceleration reference as the step mean
(default) and as the raw x3 (the paper's reading). Prints a Markdown table of the max
|p - p_d| after 5 s [m] ("div t" when the flight diverged at t).

    .venv/bin/python scripts/rate_table.py
"""

from __future__ import annotations

import dataclasses
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import quavctl
from quav_harness.scenario import apply_preset, builtin_preset_path, builtin_scenario, to_sim_config

RATES_HZ = (1000, 500, 400, 333, 250, 200, 100, 50)


def max_error(case: int, tuned: bool, step_mean: bool, hz: int) -> str:
    sc = builtin_scenario(case)
    if tuned:
        sc = apply_preset(sc, builtin_preset_path("paper-vehicle-ideal"))
    sc = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, control_every=int(round(1e4 / hz))))
    cfg = to_sim_config(sc, "asmc-arsmc")
    cfg.controller.td.step_mean_accel = step_mean
    if cfg.control_every * cfg.dt > 0.25 * cfg.controller.td.eps:
        return "rejected"  # the TD's step bound dt <= td.eps / 4 (tracking_differentiator.hpp): configure() refuses it
    res = quavctl.simulate(cfg)
    if res.diverged:
        return f"div {res.divergence_time:.1f} s"
    t = res.column("t")
    e = np.sqrt(sum((res.column(a) - res.column(a + "_d")) ** 2 for a in ("x", "y", "z")))
    return f"{e[t > 5].max():.3f}"


def main() -> int:
    rows = [(case, tuned, sm) for tuned in (False, True) for case in (1, 2) for sm in (True, False)]
    jobs = [(r, hz) for r in rows for hz in RATES_HZ]
    with ThreadPoolExecutor(max_workers=2) as ex:
        vals = list(ex.map(lambda j: max_error(j[0][0], j[0][1], j[0][2], j[1]), jobs))
    out = iter(vals)
    print("| preset | case | TD accel reference | " + " | ".join(f"{hz} Hz" for hz in RATES_HZ) + " |")
    print("|---|---|---|" + "---|" * len(RATES_HZ))
    for case, tuned, sm in rows:
        cells = [next(out) for _ in RATES_HZ]
        name = "paper-vehicle-ideal" if tuned else "Table 2 (case files)"
        ref = "step mean (default)" if sm else "x3 (paper)"
        print(f"| {name} | {case} | {ref} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
