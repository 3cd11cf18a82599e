"""Which printed form makes the as-printed controller diverge: one short flight per switch.

Case 1 is flown for a few seconds with the consistent controller and exactly one
``quavctl.PrintedForms`` switch on (plus one flight with all of them and one with none,
as references). ``quavctl.simulate`` releases the GIL, so the flights run in threads.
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
    from .scenario import PRINTED_FORM_NAMES

    return PRINTED_FORM_NAMES


def _config(switches: dict[str, bool], case: int, controller: str, dt: float, duration: float) -> Any:
    from . import scenario as scn

    sc = scn.builtin_scenario(case)
    printed = scn.PrintedSection(**switches)
    ctl = dataclasses.replace(sc.controller, variant="consistent", printed=printed)
    rec = dt * max(1, round(1e-3 / dt))
    sim = dataclasses.replace(sc.sim, dt=dt, duration=duration, record_interval=rec)
    return scn.to_sim_config(dataclasses.replace(sc, controller=ctl, sim=sim), controller)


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


def attribute_printed_forms(dt: float = 1e-4, duration: float = 3.0, case: int = 1,
                            controller: str = "asmc-arsmc", max_workers: int = 8) -> list[FormFlight]:
    """One flight per printed-form switch alone, then all of them, then none; in that order.

    Raises ImportError / RuntimeError when the quavctl extension is not importable.
    """
    import quavctl  # noqa: F401  (fail early and clearly)

    names = _printed_names()
    jobs: list[tuple[str, dict[str, bool]]] = [(n, {n: True}) for n in names]
    jobs.append((ALL, {n: True for n in names}))
    jobs.append((NONE, {}))
    configs = [(label, _config(sw, case, controller, dt, duration)) for label, sw in jobs]
    with ThreadPoolExecutor(max_workers=max_workers) as pool:
        futures = [pool.submit(_fly, label, cfg, duration) for label, cfg in configs]
        return [f.result() for f in futures]
