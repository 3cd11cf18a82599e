"""The flights a designed preset is judged on: the paper's cases and a payload drop, on a vehicle's rigid body.

Every flight is a scenario: a shipped case (or the drop, case 2's trajectory with a step of
``DROP_SHARE`` of the mass at 10 s; or, for a vehicle whose file has a ``[payload]``, the
drain, case 1's trajectory with the payload drained linearly from ``DRAIN_AT_S`` over its
``drain_s``: the crop-sowing case at the vehicle's own scale), the vehicle file
(``apply_vehicle``: the mass profile scaled to it), the preset, and the test conditions of
issue 23, under which the vehicle flies as it is:

- the rigid body with the vehicle's rotor lag and its rotors: those its file describes, else
  the paper's X of its arm with rotors of thrust-to-weight 2 (the realistic mixer scaled);
- the vehicle's realistic limits (:func:`vehicle_limits`: ``realistic-vehicle``'s thrust,
  torque and 0.6 rad tilt limits and its motor mixer, moved to the vehicle), which win over
  the preset's, as they do in the robustness study's draws: the controller allocates to the
  rotors through the mixer, with desaturation, instead of commanding torques the plant clips;
- control at ``rate_hz``, ``delay_s`` of measurement delay, the robustness study's noise
  standard deviations at level ``noise_level``, the sensor ``sensor_offset_m`` below the CoM
  and not told to the controller;
- the case in the vehicle's own time when ``time_scale`` k > 1 (for a vehicle too slow for the
  paper's trajectories): trajectory, mass profile and duration stretched by k
  (``scenario.time_stretch``), the start transient judged over k x 5 s; the disturbance, the
  noise, the delay and the 3 s m_hat is given after each mass change are not stretched.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quav_harness.common.markdown import percent
from quav_harness.scenario.files import builtin_scenario
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.schema import Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.time_stretch import stretch_in_time
from quav_harness.scenario.vehicle_file import apply_vehicle, load_payload, payload_mass_points
from quav_harness.scenario.vehicle_limits import rotors_for, vehicle_limits

#: The robustness study's noise standard deviations at level 1 (docs/robustness.md):
#: position [m], velocity [m/s], attitude [rad], body rate [rad/s].
STUDY_NOISE = (0.05, 0.1, 0.01, 0.1)
DROP_SHARE = 0.3
DROP_AT_S = 10.0
#: the drain starts here and is judged from 3 s after it ends; the flight holds the empty mass this long after it
DRAIN_AT_S = 5.0
DRAIN_HOLD_S = 10.0
#: m_hat within this share of the true mass 3 s after each change (issue 23): a step, or the end of a ramp.
MASS_TOL = 0.05
PLANT_DT_S = 2e-4


@dataclass(frozen=True)
class Conditions:
    """The test conditions of one flight (module docstring)."""

    rate_hz: float = 500.0
    motor_tau: float = 0.02
    delay_s: float = 0.005
    noise_level: float = 1.0
    sensor_offset_m: float = 0.02
    duration: float = 30.0
    plant_dt: float = PLANT_DT_S
    time_scale: float = 1.0  # > 1: the case in a slower vehicle's time (module docstring)

    @property
    def settle_s(self) -> float:
        """The start transient the position error is not judged over: 5 s, in the vehicle's time."""
        return SETTLE_S * self.time_scale

    @property
    def control_every(self) -> int:
        n = self.plant_dt * self.rate_hz
        every = int(round(1.0 / n))
        if every < 1 or abs(every * n - 1.0) > 1e-9:
            raise ValueError(f"rate {self.rate_hz} Hz is not a whole number of plant steps of {self.plant_dt} s")
        return every


def flight_names(vehicle: str | Path | None = None) -> tuple[str, ...]:
    """The judged flights: cases 1-3 and the 30 % drop, and the drain for a vehicle with a ``[payload]``."""
    base = ("case1", "case2", "case3", "drop30")
    return base + ("drain",) if vehicle is not None and load_payload(vehicle) is not None else base


def _base(name: str) -> Scenario:
    if name == "drop30":
        sc = builtin_scenario(2)
        m = sc.vehicle.mass
        return overlay_scenario(sc, {"name": "drop30", "mass": {"points": [
            [0.0, m], [DROP_AT_S, m], [DROP_AT_S, m * (1.0 - DROP_SHARE)]]}}, "drop30")
    if name == "drain":
        return overlay_scenario(builtin_scenario(1), {"name": "drain"}, "drain")
    return builtin_scenario(int(name[-1]))


def flight_scenario(name: str, vehicle: str | Path, preset: Mapping[str, Any], cond: Conditions) -> Scenario:
    """One judged flight (:func:`flight_names`) of ``vehicle`` with ``preset`` under ``cond``."""
    sc, _ = apply_vehicle(_base(name), vehicle)
    sc = stretch_in_time(sc, cond.time_scale)
    duration = cond.duration * cond.time_scale
    if name == "drain":
        payload = load_payload(vehicle)
        if payload is None:
            raise ValueError(f"the drain flight needs a [payload] in the vehicle file {vehicle}")
        sc = overlay_scenario(sc, {"mass": {"points": payload_mass_points(sc.vehicle.mass, payload, DRAIN_AT_S)}},
                              "the vehicle's payload")
        duration = max(duration, DRAIN_AT_S + payload.drain_s + DRAIN_HOLD_S)
    sc = overlay_scenario(sc, dict(preset), "preset")
    sc = overlay_scenario(sc, vehicle_limits(sc.vehicle), "the vehicle's realistic limits")
    sd = [s * cond.noise_level for s in STUDY_NOISE]
    ov: dict[str, Any] = {
        "sim": {"dt": cond.plant_dt, "control_every": cond.control_every, "duration": duration,
                "record_interval": 0.01},
        "plant": {"model": "rigid_body", "motor_tau": cond.motor_tau, **rotors_for(sc.vehicle)},
        "vehicle": {"sensor_offset": [0.0, 0.0, -cond.sensor_offset_m]},
        "measurement": {"pos_std": sd[0], "vel_std": sd[1], "att_std": sd[2], "rate_std": sd[3],
                        "delay_s": cond.delay_s, "offset_correction": [0.0, 0.0, 0.0]},
    }
    return overlay_scenario(sc, ov, f"design flight {name}")


@dataclass(frozen=True)
class FlightScore:
    name: str
    diverged: bool
    pos_err_m: float        # max ||p - p_d|| after the settle time (SETTLE_S in the vehicle's time)
    mass_err_share: float   # max |m_hat - m| / m over the rows where m has been constant for MASS_WAIT_S
    torque_duty: float      # share of controller steps on a torque or motor limit

    @property
    def flies(self) -> bool:
        """The robustness study's criterion (bounded, within 0.5 m after 5 s) and m_hat within 5 %."""
        return (not self.diverged) and self.pos_err_m <= FLY_THRESHOLD_M and self.mass_err_share <= MASS_TOL


def judged_cell(flights: Sequence[FlightScore]) -> str:
    """A rate's judged flights as one table cell (docs/vehicles.md): "flies/n; worst error; worst
    m_hat error" over the bounded ones, and how many diverge when any does."""
    ok = [f for f in flights if not f.diverged]
    worst = f"{max(f.pos_err_m for f in ok):.3f} m" if ok else "-"
    mass = percent(max(f.mass_err_share for f in ok), 1) if ok else "-"
    div = len(flights) - len(ok)
    return f"{sum(f.flies for f in flights)}/{len(flights)}; {worst}; {mass}" + (f"; {div} diverge" if div else "")


SETTLE_S = 5.0
MASS_WAIT_S = 3.0
FLY_THRESHOLD_M = 0.5
_COLUMNS = ["t", "x", "y", "z", "x_d", "y_d", "z_d", "m", "m_hat"]


def score_columns(name: str, data: Any, diverged: bool, torque_duty: float, settle_s: float = SETTLE_S) -> FlightScore:
    """A flight's score from its recorded columns (:data:`_COLUMNS`, rows of the 10 ms grid); the
    position error is judged after ``settle_s``."""
    import numpy as np

    d = np.asarray(data, dtype=float)
    d = d[np.isfinite(d[:, 0])]
    t = d[:, 0]
    err = np.linalg.norm(d[:, 1:4] - d[:, 4:7], axis=1)
    late = t >= settle_s
    pos = float(err[late].max()) if late.any() else math.inf
    m, m_hat = d[:, 7], d[:, 8]
    changed = np.concatenate([[False], np.abs(np.diff(m)) > 1e-9])
    last_change = np.maximum.accumulate(np.where(changed, t, -math.inf))
    steady = (t - np.maximum(last_change, 0.0)) >= MASS_WAIT_S
    mass = float((np.abs(m_hat - m) / m)[steady].max()) if steady.any() else math.inf
    return FlightScore(name=name, diverged=diverged, pos_err_m=pos if not diverged else math.inf,
                       mass_err_share=mass if not diverged else math.inf, torque_duty=torque_duty)


def fly(scenarios: Sequence[Scenario], controller: str = "asmc-arsmc", threads: int = 1,
        settle_s: float = SETTLE_S) -> list[FlightScore]:
    """Fly the scenarios (``threads`` simulator threads, the columns only) and score them
    (the position error after ``settle_s``: ``Conditions.settle_s`` of the flights' conditions)."""
    import quavctl

    cfgs = [to_sim_config(sc, controller) for sc in scenarios]
    r = quavctl.simulate_batch(cfgs, threads=threads, columns=_COLUMNS)
    out = []
    for i, sc in enumerate(scenarios):
        rows = int(r["rows"][i])
        duty = float(r["torque_sat_steps"][i]) / max(1.0, float(r["control_steps"][i]))
        out.append(score_columns(sc.name, r["data"][i][:rows], bool(r["diverged"][i]), duty, settle_s))
    return out
