"""A scenario's trajectory and mass profile in a slower vehicle's time: t -> t / k.

A vehicle k times slower than the paper's quad (``design.scaling.time_scales``: k_pos) flies the
paper's cases "in its own time" when every signal it is asked to follow is stretched by k:

- each reference axis f(t) = offset + rate t + sum amp sin(omega t + phase) becomes f(t / k):
  rate / k, omega / k (amplitudes, offsets and phases kept, so the path is the same, k times slower);
- the mass profile's breakpoints move to k t (the same masses, sown or dropped k times later);
- the duration is k times longer.

The disturbance, the measurement noise and the delay are the environment's and the sensor's, not
the mission's: they are kept as they are. k = 1 returns the scenario unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.schema import Scenario, SeriesSection

__all__ = ["stretch_in_time"]

_AXES = ("x", "y", "z", "psi")


def _series(s: SeriesSection, k: float) -> dict[str, Any]:
    return {"offset": s.offset, "rate": s.rate / k, "terms": [[a, w / k, ph] for a, w, ph in s.terms]}


def stretch_in_time(sc: Scenario, k: float) -> Scenario:
    """``sc`` with its reference trajectory, mass profile and duration stretched by k >= 1 (module docstring)."""
    if not (math.isfinite(k) and k >= 1.0):
        raise ValueError(f"time stretch k = {k!r} is outside the allowed range [1, inf)")
    if k == 1.0:
        return sc
    ov: dict[str, Any] = {
        "trajectory": {ax: _series(getattr(sc.trajectory, ax), k) for ax in _AXES},
        "sim": {"duration": sc.sim.duration * k},
    }
    if sc.mass.points is not None:
        ov["mass"] = {"points": [[t * k, m] for t, m in sc.mass.points]}
    elif sc.mass.preset not in (None, "constant"):
        raise ValueError(f"{sc.name}: the mass profile preset {sc.mass.preset!r} cannot be stretched in time; "
                         "give it as [mass] points")
    return overlay_scenario(sc, ov, f"stretched in time x {k:g}")
