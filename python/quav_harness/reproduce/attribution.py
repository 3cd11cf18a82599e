"""Which printed forms make the as-printed controller diverge: short case-1 flights.

Case 1 is flown for a few seconds (a) with the consistent controller and exactly one
``quavctl.PrintedForms`` switch on, (b) with all of them and with none, (c) with every
switch but one (does removing one printed form save the flight?), and (d) with every
pair of switches that alone stay bounded (interactions, e.g. a sign error that only
matters once a missing scale factor makes the term large). ``quavctl.simulate``
releases the GIL, so the flights run in threads; a 3 s flight costs a few tens of ms.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

ALL = "all as printed"
NONE = "none (consistent)"


@dataclass(frozen=True)
class FormFlight:
    switch: str               # a PrintedForms field name, or ALL / NONE
    diverged: bool
    divergence_time: float | None
    reason: str
    duration: float
    max_tilt_deg: float       # max |phi|, |theta| over the recorded flight
    max_pos_err_m: float      # max position error over the recorded flight


def _printed_names() -> tuple[str, ...]:
    from quav_harness.scenario.schema import PRINTED_FORM_NAMES

    return PRINTED_FORM_NAMES


def _config(switches: dict[str, bool], case: int, controller: str, dt: float, duration: float) -> Any:
    from quav_harness.scenario.files import builtin_scenario
    from quav_harness.scenario.schema import PrintedSection
    from quav_harness.scenario.sim_config import to_sim_config

    sc = builtin_scenario(case)
    printed = PrintedSection(**switches)
    ctl = dataclasses.replace(sc.controller, variant="consistent", printed=printed)
    rec = dt * max(1, round(1e-3 / dt))
    sim = dataclasses.replace(sc.sim, dt=dt, duration=duration, record_interval=rec)
    return to_sim_config(dataclasses.replace(sc, controller=ctl, sim=sim), controller)


def _fly(label: str, cfg: Any, duration: float) -> FormFlight:
    import quavctl

    res = quavctl.simulate(cfg)
    tilt = np.maximum(np.abs(res.column("phi")), np.abs(res.column("theta")))
    pos = np.max(np.abs(np.vstack([res.column(a) - res.column(f"{a}_d") for a in "xyz"])), axis=0)
    t_div = res.divergence_time if res.diverged else None
    return FormFlight(
        switch=label,
        diverged=bool(res.diverged),
        divergence_time=None if t_div is None or not math.isfinite(t_div) else float(t_div),
        reason=str(res.divergence_reason) if res.diverged else "",
        duration=duration,
        max_tilt_deg=float(np.nanmax(tilt)) * 180.0 / math.pi if tilt.size else math.nan,
        max_pos_err_m=float(np.nanmax(pos)) if pos.size else math.nan,
    )


@dataclass(frozen=True)
class Attribution:
    """The attribution flights, grouped."""

    duration: float
    dt: float
    singles: list[FormFlight]        # one switch on
    all_on: FormFlight               # every switch on (the as-printed controller)
    none_on: FormFlight              # no switch on (the consistent controller)
    leave_one_out: list[FormFlight]  # every switch but one on; switch = the one left off
    pairs: list[FormFlight]          # two switches on (only pairs of switches that alone stay bounded)
    fixes: list[FormFlight]          # every switch on but the diverging ones and one of each diverging pair;
                                     # switch = the switches left off, joined by " + "

    @property
    def diverging_singles(self) -> list[FormFlight]:
        return [f for f in self.singles if f.diverged]

    @property
    def diverging_pairs(self) -> list[FormFlight]:
        return [f for f in self.pairs if f.diverged]


def attribute_printed_forms(dt: float = 1e-4, duration: float = 3.0, case: int = 1,
                            controller: str = "asmc-arsmc", max_workers: int = 8) -> Attribution:
    """Short flights: each switch alone, all, none, all but one, and pairs of benign switches.

    Raises ImportError / RuntimeError when the quavctl extension is not importable.
    """
    import quavctl  # noqa: F401  (fail early and clearly)

    names = _printed_names()

    def run(jobs: list[tuple[str, dict[str, bool]]]) -> list[FormFlight]:
        configs = [(label, _config(sw, case, controller, dt, duration)) for label, sw in jobs]
        with ThreadPoolExecutor(max_workers=max_workers) as pool:
            futures = [pool.submit(_fly, label, cfg, duration) for label, cfg in configs]
            return [f.result() for f in futures]

    first = run([(n, {n: True}) for n in names]
                + [(ALL, {n: True for n in names}), (NONE, {})]
                + [(n, {m: m != n for m in names}) for n in names])
    k = len(names)
    singles, all_on, none_on, loo = first[:k], first[k], first[k + 1], first[k + 2:]
    benign = [f.switch for f in singles if not f.diverged]
    pair_jobs = [(f"{a} + {b}", {a: True, b: True}) for i, a in enumerate(benign) for b in benign[i + 1:]]
    pairs = run(pair_jobs) if pair_jobs else []
    off0 = [f.switch for f in singles if f.diverged]
    bad_pairs = [f.switch.split(" + ") for f in pairs if f.diverged]
    choices: list[list[str]] = [off0]
    for pair in bad_pairs:
        choices = [c + [m] for c in choices for m in pair if m not in c] or choices
    seen: set[tuple[str, ...]] = set()
    fix_jobs: list[tuple[str, dict[str, bool]]] = []
    for c in choices:
        key = tuple(sorted(set(c), key=names.index))
        if key and key not in seen and len(key) < len(names):
            seen.add(key)
            fix_jobs.append((" + ".join(key), {n: n not in key for n in names}))
    fixes = run(fix_jobs) if fix_jobs else []
    return Attribution(duration, dt, singles, all_on, none_on, loo, pairs, fixes)
