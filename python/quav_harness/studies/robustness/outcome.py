"""The outcome of one flight (flies, degraded, diverges; saturates), from its C++ summary (a recording
is reduced to the same summary first)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from quav_harness.flight.flight_summary import summary_of_result
from .draws import Sample
from .settings import StudySettings


def sat_flags() -> int:
    """The flags that count as saturation: SAT_U1..SAT_U4, TILT_LIMIT and MOTOR_SAT (``quavctl.flag``)."""
    import quavctl

    f = quavctl.flag
    return int(f.SAT_U1 | f.SAT_U2 | f.SAT_U3 | f.SAT_U4 | f.TILT_LIMIT | f.MOTOR_SAT)


@dataclass
class FlightRecord:
    sample: Sample
    controller: str
    outcome: str  # flies | degraded | diverges
    saturates: bool
    sat_flags: list[str]
    max_err_m: float  # max ||p - p_d|| for t >= settle_s (inf when diverged before it)
    final_err_m: float  # ||p - p_d|| at the last recorded row
    divergence_time: float | None
    divergence_reason: str
    fault_steps: int
    nonfinite_u: bool
    adapt_clamp: bool
    wall_s: float = 0.0
    #: share of the controller steps with a torque limited (SAT_U2..U4 or MOTOR_SAT): a flight that
    #: "flies" with its torques on their limits most of the time is a limit cycle, not a flight
    torque_sat_share: float = 0.0

    def row(self) -> dict[str, Any]:
        return {
            **self.sample.row(), "controller": self.controller, "outcome": self.outcome,
            "saturates": int(self.saturates), "sat_flags": "|".join(self.sat_flags),
            "max_err_after_settle_m": self.max_err_m, "final_err_m": self.final_err_m,
            "divergence_time_s": "" if self.divergence_time is None else self.divergence_time,
            "divergence_reason": self.divergence_reason, "fault_steps": self.fault_steps,
            "nonfinite_u": int(self.nonfinite_u), "adapt_clamp": int(self.adapt_clamp), "wall_s": self.wall_s,
            "torque_sat_share": self.torque_sat_share,
        }


def classify(result: Any, sample: Sample, controller: str, settings: StudySettings = StudySettings(),
             wall_s: float = 0.0) -> FlightRecord:
    """:func:`classify_summary` of a recorded flight (a ``quavctl.SimResult``): the recording reduced
    to the batch summary (:func:`~quav_harness.flight.flight_summary.summary_of_result`) and
    classified by the one definition."""
    import quavctl

    summ = summary_of_result(result, quavctl.SummaryParams(settle_s=settings.settle_s))
    return classify_summary(summ, 0, sample, controller, settings, wall_s)


def classify_summary(summ: Mapping[str, Any], i: int, sample: Sample, controller: str,
                     settings: StudySettings = StudySettings(), wall_s: float = 0.0) -> FlightRecord:
    """The outcome of flight ``i`` of a ``quavctl.simulate_batch(..., summary=...)`` result (the
    definitions in the package docstring; a recording is classified through :func:`classify`)."""
    import quavctl

    rows = int(summ["rows"][i])
    nonfinite_u = bool(summ["nonfinite_u"][i])
    sim_div = bool(summ["diverged"][i])
    diverged = sim_div or nonfinite_u
    max_err = float(summ["max_err_norm_after_settle"][i]) if int(summ["rows_after_settle"][i]) else math.inf
    if diverged:
        outcome = "diverges"
        if not np.isfinite(max_err):
            max_err = math.inf
    elif max_err <= settings.threshold_m:
        outcome = "flies"
    else:
        outcome = "degraded"
    seen = int(summ["flags_seen"][i])
    sat = seen & sat_flags()
    reason = str(summ["divergence_reason"][i]) if sim_div else ("non-finite U" if nonfinite_u else "")
    return FlightRecord(
        sample=sample, controller=controller, outcome=outcome, saturates=bool(sat),
        sat_flags=list(quavctl.flag.names(sat)), max_err_m=max_err,
        final_err_m=float(summ["final_err_norm"][i]) if rows else math.nan,
        divergence_time=(float(summ["divergence_time"][i]) if sim_div else None),
        divergence_reason=reason, fault_steps=int(summ["fault_steps"][i]), nonfinite_u=nonfinite_u,
        adapt_clamp=bool(seen & quavctl.flag.ADAPT_CLAMP), wall_s=wall_s,
        torque_sat_share=int(summ["torque_sat_steps"][i]) / max(1, int(summ["control_steps"][i])))
