"""``quav-harness robustness``: a seeded Monte Carlo study of the controllers under faults.

    quav-harness robustness [--out DIR] [--samples N] [--jobs J] [--seed S] [--duration S]
                            [--controllers LIST] [--preset FILE] [--scheduler ADDRESS] [--chunk K]
                            [--no-figures] [--quiet]

Each *sample* is one draw of the flight conditions; every controller
(``asmc-arsmc``, ``asmc-smc``, ``asmc-bsmc``, and the PX4-style PID baseline ``pid``, beyond
the paper, with the same limits and mixer) flies the same sample (a paired
design: the controllers see identical conditions, noise included). Sample ``k``
of seed ``S`` depends only on ``(S, k)`` (``numpy.random.default_rng([S, k])``),
so a bigger study extends a smaller one. What a sample draws
(:func:`draw_sample`, ranges in :data:`RANGES`):

- the reference: the trajectory, vehicle and gains of one of the shipped
  scenario files ``case1.toml``, ``case2.toml``, ``case3.toml`` (uniform), with
  ``--preset`` overlaid (e.g. ``paper-vehicle-tuned``: the tuned gains judged here too);
- the disturbance: the ``sines`` preset (docs/scenarios.md) with every term's
  phase redrawn uniform in [0, 2 pi) and a scale uniform in [0, 3];
- the true mass profile (the controller assumes m_hat0 = the vehicle's mass, 2 kg): initial
  mass uniform in [1.7, 2.3] kg, then one of ``constant``, ``ramp`` (linear
  change of dm over 3-10 s from t1 in [1, 6] s), ``drop`` (a step of dm at t1 in
  [2, 10] s) or ``two-drops`` (dm/2 at t1 in [2, 6] s and t1 + [2, 6] s), with dm
  uniform in [-0.4, 1.0] kg (negative: a payload is picked up); with ``--vehicle`` the
  masses are relative to the vehicle's: these ranges times m / 2 kg (0.85-1.15 m, dm -0.2..0.5 m);
- with ``--sensor-offset-max R``, the sensor point: a direction uniform on the sphere and a
  distance uniform in [0, R] m from the CoM, from a stream of its own (the other draws stay
  those of the same seed); the controller is not told (``measurement.offset_correction`` 0),
  as an autopilot whose EKF2_IMU_POS_* is left at zero;
- the initial offset from rest at p_d(0): a level L uniform in [0, 1] times
  per-component uniform draws in +-(0.2 m position, 1 m/s velocity, 0.4 rad
  roll and pitch, 0.5 rad yaw, 2 rad/s body rates);
- the measurement noise (white, per controller step): a level N uniform in
  [0, 1] times the standard deviations (0.05 m, 0.1 m/s, 0.01 rad, 0.1 rad/s) of
  position, velocity, attitude and body rate, with a drawn noise seed;
- the measurement delay: an integer uniform in [0, 50] periods of 0.4 ms
  (:data:`DRAW_PERIOD_S`; 0-20 ms), flown at the controller rate as the whole number of
  its periods nearest to that time (``--rate``: 2.5 kHz by default, where they are the same).

The vehicle is a realistic 2 kg quadrotor (the shipped preset ``realistic-vehicle.toml``,
:data:`VEHICLE_PRESET`): X motor mixer with 0.4-9.8 N per motor (thrust to
weight 2 at 2 kg), collective thrust U1 in [1.6, 39.2] N, |U2|, |U3| <= 1 N m,
|U4| <= 0.3 N m, commanded tilt <= 0.6 rad (34 deg). ``--vehicle FILE`` flies another
vehicle (a vehicle file, docs/vehicles.md) in every case, with those limits scaled to it
(:func:`quav_harness.scenario.vehicle.scale_limits`: forces by the weight ratio, roll and pitch
torques also by the arm ratio). Plant RK4 step 2e-4 s,
controller every 2 steps (0.4 ms, 2.5 kHz), 15 s flights recorded every 10 ms.

Outcome of one flight (:func:`classify`), exactly one of

- ``diverges``: the simulator stopped the run (``SimResult.diverged``: a
  non-finite state, a position error above 10 m on an axis, |phi| or |theta|
  above 1.5 rad, or a body rate above 100 rad/s), or a recorded U1..U4 is not
  finite;
- ``flies``: not diverged, and max over t >= 5 s of the position error norm
  ||p - p_d|| (on the 10 ms grid) is at most :data:`FLY_THRESHOLD_M` = 0.5 m;
- ``degraded``: neither (bounded, but off the reference by more than 0.5 m);

and independently ``saturates``: ``SimResult.flags_seen`` (the OR of every
controller step's flags, not only the recorded rows) contains any of
``SAT_U1..SAT_U4``, ``TILT_LIMIT`` or ``MOTOR_SAT``.

Outputs in ``DIR/robustness/``: ``flights.csv`` (one row per flight: the draw,
the outcome, the metrics), ``summary.csv`` and ``summary.md`` (per controller:
rates with Wilson 95 % intervals), ``study.json`` (settings, ranges, summary,
wall time), ``robustness.png`` and ``scenarios/sample-NNNN.toml``: every sample as a
scenario file (:func:`sample_scenario`) that ``quav-harness run`` flies again, bit for bit,
with the study's controllers (a row of ``flights.csv`` names its sample). Flights run in chunks of ``--chunk`` on the batch
simulator (``quavctl.simulate_batch`` with summaries: no recording is kept), on
``--jobs`` local threads or, with ``--scheduler``, on a Dask cluster
(:mod:`quav_harness.common.cluster`, docs/scale.md), with a progress bar
(:mod:`quav_harness.common.progress`: tqdm on stderr on a terminal) or a progress line
every 10 % of the flights on the client. The records do not depend on where they were
flown: the same seed gives the same tables. Ctrl-C writes the flights finished by then
(marked as interrupted) and exits with status 130.
"""

from __future__ import annotations

import argparse
import csv
import functools
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from quav_harness.common.cli_args import (
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_USAGE,
    Interrupted,
    add_jobs,
    add_out,
    add_quiet,
    exit_codes,
    number,
    resolve_jobs,
)
from quav_harness.common.cluster import ClusterError, Executor, map_items, open_executor
from quav_harness.common.jsonio import write_json
from quav_harness.common.palette import OUTCOME_COLORS, controller_color
from quav_harness.common.progress import Progress
from quav_harness.scenario import disturbances as _dist
# CONTROLLERS: the controllers compared, the harness's one list (the paper's controllers 1-3,
# then the PX4-style PID baseline, beyond the paper; docs/controllers.md)
from quav_harness.scenario.files import builtin_preset_path, builtin_scenario, load_partial, resolve_preset
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import CONTROLLERS, Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.vehicle import mass_scale, scale_limits
from quav_harness.scenario.vehicle_file import apply_vehicle, load_vehicle
from quav_harness.scenario.writer import scenario_toml

__all__ = [
    "CONTROLLERS",
    "FLY_THRESHOLD_M",
    "SETTLE_S",
    "RANGES",
    "sat_flags",
    "StudySettings",
    "Sample",
    "FlightRecord",
    "draw_sample",
    "draw_samples",
    "VEHICLE_PRESET",
    "sample_scenario",
    "sample_config",
    "classify",
    "classify_summary",
    "fly_chunk",
    "chunks_of",
    "run_study",
    "summarize",
    "write_outputs",
    "write_sample_scenarios",
    "plot_study",
    "setup_parser",
    "run",
]

FloatArray = npt.NDArray[np.float64]

#: the period the measurement delay is drawn in [s] (the default controller period, 2 x 2e-4 s)
DRAW_PERIOD_S = 4e-4
#: ``flies`` needs max ||p - p_d|| after SETTLE_S at most this [m].
FLY_THRESHOLD_M = 0.5
#: The error window starts here [s].
SETTLE_S = 5.0
#: a flight whose torques are limited in fewer than this share of its controller steps is *smooth*
SMOOTH_DUTY = 0.1
#: Rows at t >= SETTLE_S - SETTLE_TOL are in the window (the harness's window tolerance).
SETTLE_TOL = 1e-9

#: Sampling ranges of :func:`draw_sample` (documented in the module docstring and docs/robustness.md).
RANGES: dict[str, Any] = {
    "case": (1, 2, 3),
    "disturbance_scale": (0.0, 3.0),
    "disturbance_phase": (0.0, 2.0 * math.pi),
    "mass_kinds": ("constant", "ramp", "drop", "two-drops"),
    "mass_m0_kg": (1.7, 2.3),
    "mass_dm_kg": (-0.4, 1.0),
    "ramp_start_s": (1.0, 6.0),
    "ramp_length_s": (3.0, 10.0),
    "drop_time_s": (2.0, 10.0),
    "two_drops_first_s": (2.0, 6.0),
    "two_drops_gap_s": (2.0, 6.0),
    "offset_level": (0.0, 1.0),
    # x, y, z [m]; vx, vy, vz [m/s]; phi, theta, psi [rad]; p, q, r [rad/s]
    "offset_max": (0.2, 0.2, 0.2, 1.0, 1.0, 1.0, 0.4, 0.4, 0.5, 2.0, 2.0, 2.0),
    "noise_level": (0.0, 1.0),
    # position [m], velocity [m/s], attitude [rad], body rate [rad/s]
    "noise_std_max": (0.05, 0.1, 0.01, 0.1),
    "delay_periods": (0, 50),
}



def sat_flags() -> int:
    """The flags that count as saturation: SAT_U1..SAT_U4, TILT_LIMIT and MOTOR_SAT (``quavctl.flag``)."""
    import quavctl

    f = quavctl.flag
    return int(f.SAT_U1 | f.SAT_U2 | f.SAT_U3 | f.SAT_U4 | f.TILT_LIMIT | f.MOTOR_SAT)


#: The shipped preset with the limits of the study's 2 kg quadrotor (thrust, torque, tilt, mixer).
VEHICLE_PRESET = "realistic-vehicle"


@dataclass(frozen=True)
class StudySettings:
    samples: int = 200
    seed: int = 2024
    controllers: tuple[str, ...] = CONTROLLERS
    duration: float = 15.0
    dt: float = 2e-4
    control_every: int = 2
    record_interval: float = 0.01
    threshold_m: float = FLY_THRESHOLD_M
    settle_s: float = SETTLE_S
    preset: str | None = None  # a preset (partial scenario) overlaid on every case, e.g. tuned gains
    #: > 0: fly the rigid-body plant with a rotor lag drawn per sample, uniform in [0, motor_tau_max] s
    motor_tau_max: float = 0.0
    #: a vehicle file flown in every case (None: each case's vehicle, the paper's 2 kg quad)
    vehicle: str | None = None
    #: > 0: the sensor point drawn per sample, at most this far from the CoM [m]
    sensor_offset_max: float = 0.0

    def draw_args(self) -> dict[str, float]:
        """The keyword arguments of :func:`draw_sample` these settings imply."""
        scale = 1.0 if self.vehicle is None else mass_scale(load_vehicle(self.vehicle)[0])
        return {"motor_tau_max": self.motor_tau_max, "mass_scale": scale,
                "sensor_offset_max": self.sensor_offset_max}


@dataclass(frozen=True)
class Sample:
    """One draw of the flight conditions (shared by every controller)."""

    index: int
    case: int
    disturbance_scale: float
    disturbance_phases: tuple[tuple[float, ...], ...]  # per channel, one phase per term of SINES
    mass_kind: str
    mass_points: tuple[tuple[float, float], ...]
    offset_level: float
    x0_offset: tuple[float, ...]  # 12 values, added to rest at p_d(0)
    noise_level: float
    noise_seed: int
    delay: int
    motor_tau: float | None = None  # rotor lag [s] on the rigid-body plant; None: eq. (4)
    sensor_offset: tuple[float, float, float] | None = None  # sensor point from the CoM [m]; None: at the CoM

    def row(self) -> dict[str, Any]:
        """Flat columns for flights.csv."""
        m = [p[1] for p in self.mass_points]
        return {
            "sample": self.index, "case": self.case, "disturbance_scale": self.disturbance_scale,
            "mass_kind": self.mass_kind, "mass_start_kg": m[0], "mass_end_kg": m[-1],
            "mass_min_kg": min(m), "mass_max_kg": max(m),
            "offset_level": self.offset_level,
            **{f"x0_{n}": v for n, v in zip(_STATE_NAMES, self.x0_offset)},
            "noise_level": self.noise_level, "noise_seed": self.noise_seed, "delay_periods": self.delay,
            "motor_tau_s": "" if self.motor_tau is None else self.motor_tau,
            "sensor_offset_m": "" if self.sensor_offset is None else math.hypot(*self.sensor_offset),
        }


_STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "phi", "theta", "psi", "p", "q", "r")


def _mass_points(rng: np.random.Generator, scale: float = 1.0) -> tuple[str, tuple[tuple[float, float], ...]]:
    kinds = RANGES["mass_kinds"]
    kind = str(kinds[int(rng.integers(len(kinds)))])
    m0 = float(rng.uniform(*RANGES["mass_m0_kg"])) * scale
    dm = float(rng.uniform(*RANGES["mass_dm_kg"])) * scale
    if kind == "constant":
        return kind, ((0.0, m0),)
    if kind == "ramp":
        t1 = float(rng.uniform(*RANGES["ramp_start_s"]))
        t2 = t1 + float(rng.uniform(*RANGES["ramp_length_s"]))
        return kind, ((0.0, m0), (t1, m0), (t2, m0 - dm))
    if kind == "drop":
        t1 = float(rng.uniform(*RANGES["drop_time_s"]))
        return kind, ((0.0, m0), (t1, m0), (t1, m0 - dm))
    t1 = float(rng.uniform(*RANGES["two_drops_first_s"]))
    t2 = t1 + float(rng.uniform(*RANGES["two_drops_gap_s"]))
    m1 = m0 - dm / 2
    return kind, ((0.0, m0), (t1, m0), (t1, m1), (t2, m1), (t2, m0 - dm))


def draw_sample(seed: int, index: int, motor_tau_max: float = 0.0, *, mass_scale: float = 1.0,
                sensor_offset_max: float = 0.0) -> Sample:
    """Sample ``index`` of the study with ``seed`` (independent of how many are drawn).

    ``motor_tau_max`` > 0 also draws the rotor lag, uniform in [0, motor_tau_max] s, and
    ``sensor_offset_max`` > 0 the sensor point (a direction uniform on the sphere, a distance
    uniform in [0, sensor_offset_max] m), each from a stream of its own: every other factor is
    the draw of the eq. (4) study with the same seed. ``mass_scale`` multiplies the drawn masses
    (the vehicle's mass over 2 kg).
    """
    tau = None
    if motor_tau_max > 0.0:
        tau = float(np.random.default_rng([int(seed), int(index), 1]).uniform(0.0, motor_tau_max))
    offset = None
    if sensor_offset_max > 0.0:
        r_off = np.random.default_rng([int(seed), int(index), 2])
        direction = r_off.normal(size=3)
        direction /= max(float(np.linalg.norm(direction)), 1e-12)
        dist = float(r_off.uniform(0.0, sensor_offset_max))
        offset = (float(direction[0] * dist), float(direction[1] * dist), float(direction[2] * dist))
    rng = np.random.default_rng([int(seed), int(index)])
    case = int(rng.choice(RANGES["case"]))
    scale = float(rng.uniform(*RANGES["disturbance_scale"]))
    phases = tuple(tuple(float(rng.uniform(*RANGES["disturbance_phase"])) for _ in terms) for terms in _dist.SINES)
    kind, points = _mass_points(rng, mass_scale)
    level = float(rng.uniform(*RANGES["offset_level"]))
    omax = np.asarray(RANGES["offset_max"], dtype=float)
    x0 = level * omax * rng.uniform(-1.0, 1.0, 12)
    noise = float(rng.uniform(*RANGES["noise_level"]))
    noise_seed = int(rng.integers(1, 2**62))
    lo, hi = RANGES["delay_periods"]
    delay = int(rng.integers(lo, hi + 1))
    return Sample(index, case, scale, phases, kind, points, level, tuple(float(v) for v in x0), noise, noise_seed,
                  delay, tau, offset)


def draw_samples(n: int, seed: int, motor_tau_max: float = 0.0, *, mass_scale: float = 1.0,
                 sensor_offset_max: float = 0.0) -> list[Sample]:
    """Samples 0..n-1 of the study with ``seed`` (:func:`draw_sample`: ``motor_tau_max`` its rotor lag,
    ``mass_scale`` the vehicle's mass over 2 kg, ``sensor_offset_max`` the sensor point's reach)."""
    return [draw_sample(seed, k, motor_tau_max, mass_scale=mass_scale, sensor_offset_max=sensor_offset_max)
            for k in range(n)]


def settings_samples(settings: StudySettings, indices: Sequence[int]) -> dict[int, Sample]:
    """The samples ``indices`` of a study's settings (its seed, rotor lag, vehicle, sensor offset)."""
    kw = settings.draw_args()
    return {k: draw_sample(settings.seed, k, kw["motor_tau_max"], mass_scale=kw["mass_scale"],
                           sensor_offset_max=kw["sensor_offset_max"]) for k in indices}


@functools.cache
def _base_scenario(case: int, preset: str | None, vehicle: str | None = None) -> Scenario:
    """The shipped case, the study's preset (gains) if any, the vehicle file if any, then the
    realistic vehicle's limits (scaled to the vehicle)."""
    sc = builtin_scenario(case)
    if preset is not None:
        sc = apply_preset(sc, preset)
    if vehicle is not None:
        sc, _ = apply_vehicle(sc, vehicle)
    return overlay_scenario(sc, _vehicle_limits(vehicle), VEHICLE_PRESET)


@functools.cache
def _start_position(case: int, preset: str | None, vehicle: str | None = None) -> tuple[float, float, float]:
    """p_d(0) of the case's reference, as the simulator evaluates it."""
    cfg = to_sim_config(_base_scenario(case, preset, vehicle), "asmc-arsmc")
    p = cfg.trajectory(0.0).p
    return (float(p[0]), float(p[1]), float(p[2]))


def sample_scenario(sample: Sample, settings: StudySettings = StudySettings()) -> Scenario:
    """The scenario of one sample: its case with the realistic vehicle (:data:`VEHICLE_PRESET`)
    and the draw (disturbance phases and scale, mass profile, initial offset, sensor noise and
    delay, rotor lag). Written as a file (:func:`write_outputs`), ``quav-harness run`` flies it
    again with every controller of the study, bit for bit."""
    base = _base_scenario(sample.case, settings.preset, settings.vehicle)
    p0 = _start_position(sample.case, settings.preset, settings.vehicle)
    start = [p + o for p, o in zip(p0, sample.x0_offset[:3])] + [0.0 + o for o in sample.x0_offset[3:]]
    sd = [float(v) * sample.noise_level for v in RANGES["noise_std_max"]]
    dist: dict[str, Any] = {"kind": "custom", "scale": sample.disturbance_scale}
    for axis, terms, phases in zip(_dist.CHANNELS, _dist.SINES, sample.disturbance_phases):
        dist[axis] = {"terms": [[a, w, p] for (a, w, _), p in zip(terms, phases)]}
    overlay: dict[str, Any] = {
        "name": f"robustness-{settings.seed}-{sample.index:04d}",
        "description": (f"robustness study, seed {settings.seed}, sample {sample.index}: case {sample.case}, "
                        f"{sample.mass_kind} mass, realistic vehicle"
                        + (f", preset {settings.preset}" if settings.preset else "")),
        "controllers": list(settings.controllers),
        "sim": {"dt": settings.dt, "control_every": settings.control_every, "duration": settings.duration,
                "record_interval": settings.record_interval},
        "mass": {"points": [list(p) for p in sample.mass_points]},
        "disturbance": dist,
        "initial": {"at_reference": False, "state": start},
        "measurement": {"pos_std": sd[0], "vel_std": sd[1], "att_std": sd[2], "rate_std": sd[3],
                        "seed": sample.noise_seed, "delay": delay_periods(sample, settings)},
    }
    if sample.sensor_offset is not None:
        overlay["vehicle"] = {"sensor_offset": list(sample.sensor_offset)}
    if sample.motor_tau is not None:  # the rigid body with its default rotors (thrust to weight 2 at 2 kg)
        overlay["plant"] = {"model": "rigid_body", "motor_tau": sample.motor_tau}
        if settings.vehicle is not None:  # rotors as strong as the (scaled) mixer's, thrust to weight 2
            mix = _vehicle_limits(settings.vehicle)["controller"]["mixer"]
            overlay["plant"].update({"k_f": mix["k_f"], "k_m": mix["k_m"],
                                     "w_max": math.sqrt(mix["f_max"] / mix["k_f"])})
    return overlay_scenario(base, overlay, f"robustness sample {sample.index}")


def delay_periods(sample: Sample, settings: StudySettings) -> int:
    """The sample's drawn delay (periods of :data:`DRAW_PERIOD_S`) in the study's controller periods."""
    period = settings.dt * settings.control_every
    return int(round(sample.delay * DRAW_PERIOD_S / period))


def sample_config(sample: Sample, controller: str, settings: StudySettings = StudySettings()) -> Any:
    """The ``quavctl.SimConfig`` of one sample flown by one controller (:func:`sample_scenario`)."""
    return to_sim_config(sample_scenario(sample, settings), controller)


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
    """The outcome of one flight (definitions in the module docstring)."""
    import quavctl

    cols = list(result.columns)
    data = np.asarray(result.data, dtype=float).reshape(-1, len(cols))
    col = {n: data[:, i] for i, n in enumerate(cols)}
    u = np.column_stack([col[f"U{k}"] for k in range(1, 5)]) if data.size else np.zeros((0, 4))
    nonfinite_u = bool(u.size and not np.all(np.isfinite(u)))
    err = np.sqrt((col["x"] - col["x_d"]) ** 2 + (col["y"] - col["y_d"]) ** 2 + (col["z"] - col["z_d"]) ** 2) \
        if data.size else np.zeros(0)
    late = col["t"] >= settings.settle_s - SETTLE_TOL if data.size else np.zeros(0, dtype=bool)
    diverged = bool(result.diverged) or nonfinite_u
    max_err = float(np.max(err[late])) if np.any(late) else math.inf
    if diverged:
        outcome = "diverges"
        if not np.isfinite(max_err):
            max_err = math.inf
    elif max_err <= settings.threshold_m:
        outcome = "flies"
    else:
        outcome = "degraded"
    seen = int(result.flags_seen)
    sat = seen & sat_flags()
    reason = str(result.divergence_reason) if result.diverged else ("non-finite U" if nonfinite_u else "")
    return FlightRecord(
        sample=sample, controller=controller, outcome=outcome, saturates=bool(sat),
        sat_flags=list(quavctl.flag.names(sat)), max_err_m=max_err,
        final_err_m=float(err[-1]) if err.size else math.nan,
        divergence_time=(float(result.divergence_time) if result.diverged else None),
        divergence_reason=reason, fault_steps=int(result.fault_steps), nonfinite_u=nonfinite_u,
        adapt_clamp=bool(seen & quavctl.flag.ADAPT_CLAMP), wall_s=wall_s,
        torque_sat_share=int(result.torque_sat_steps) / max(1, int(result.control_steps)))


# ------------------------------------------------------------------------- running

ProgressFn = Callable[[FlightRecord, int, int], None]


def classify_summary(summ: Mapping[str, Any], i: int, sample: Sample, controller: str,
                     settings: StudySettings = StudySettings(), wall_s: float = 0.0) -> FlightRecord:
    """:func:`classify` from flight ``i`` of a ``quavctl.simulate_batch(..., summary=...)`` result
    (the same record as from the full recording: tests/python/test_batch.py)."""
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


#: One unit of work: the study settings and (sample index, controller) pairs. Only these
#: small values travel to a worker, which redraws the samples from (seed, index).
Chunk = tuple[StudySettings, tuple[tuple[int, str], ...]]


def fly_chunk(chunk: Chunk) -> list[FlightRecord]:
    """Fly a chunk with the batch simulator (summaries only, one C++ thread) and classify."""
    import quavctl

    settings, pairs = chunk
    samples = settings_samples(settings, sorted({k for k, _ in pairs}))
    scenarios = {k: sample_scenario(s, settings) for k, s in samples.items()}  # one per sample, not per controller
    configs = [to_sim_config(scenarios[k], c) for k, c in pairs]
    t0 = time.perf_counter()
    summ = quavctl.simulate_batch(configs, threads=1, summary=quavctl.SummaryParams(settle_s=settings.settle_s))
    per = (time.perf_counter() - t0) / len(pairs)
    return [classify_summary(summ, i, samples[k], c, settings, per) for i, (k, c) in enumerate(pairs)]


@functools.cache
def _vehicle_limits(vehicle: str | None = None) -> dict[str, Any]:
    """The realistic vehicle's preset (:data:`VEHICLE_PRESET`), read once, scaled to ``vehicle``'s
    weight and arm (:func:`~quav_harness.scenario.vehicle.scale_limits`) when one is given."""
    limits = load_partial(builtin_preset_path(VEHICLE_PRESET))
    return limits if vehicle is None else scale_limits(limits, load_vehicle(vehicle)[0])


def draw_scenario(sample: Sample, settings: StudySettings, overlay: Mapping[str, Any]) -> Scenario:
    """:func:`sample_scenario` with ``overlay`` (a partial scenario, e.g. a tuning trial's gains)
    laid over it; the realistic limits win over the overlay's, as they win over the study's preset."""
    sc = sample_scenario(sample, settings)
    if not overlay:
        return sc
    return overlay_scenario(overlay_scenario(sc, dict(overlay), "gains"), _vehicle_limits(settings.vehicle),
                            VEHICLE_PRESET)


def fly_draws(overlay: Mapping[str, Any], samples: Sequence[Sample], settings: StudySettings,
              controller: str = "asmc-arsmc", threads: int = 1) -> list[FlightRecord]:
    """Fly ``samples`` by one controller with ``overlay`` laid over each (:func:`draw_scenario`),
    classified as the study classifies them: the Monte Carlo term of ``quav-harness tune``
    (common random numbers: the caller passes the same draws for every trial)."""
    import quavctl

    configs = [to_sim_config(draw_scenario(s, settings, overlay), controller) for s in samples]
    summ = quavctl.simulate_batch(configs, threads=max(1, min(threads, len(configs))),
                                  summary=quavctl.SummaryParams(settle_s=settings.settle_s))
    return [classify_summary(summ, i, s, controller, settings) for i, s in enumerate(samples)]


def chunks_of(settings: StudySettings, size: int) -> list[Chunk]:
    """Every (sample, controller) pair in (sample, controller) order, in chunks of ``size`` pairs."""
    pairs = [(k, c) for k in range(settings.samples) for c in settings.controllers]
    return [(settings, tuple(pairs[i:i + size])) for i in range(0, len(pairs), max(1, size))]


def run_study(settings: StudySettings, jobs: int | None = None, progress: ProgressFn | None = None,
              executor: Executor | None = None, chunk: int = 4) -> list[FlightRecord]:
    """Fly every (sample, controller) pair; records in (sample, controller) order.

    Chunks of ``chunk`` flights run on ``executor`` (default: ``jobs`` local threads,
    :mod:`quav_harness.common.cluster`); the records do not depend on the executor, the
    chunk size or the order the chunks finish in. Ctrl-C raises
    :class:`~quav_harness.common.cli_args.Interrupted` whose ``partial`` is the records
    of the chunks finished by then (in the same order).
    """
    for c in settings.controllers[:1]:
        sample_config(settings_samples(settings, [0])[0], c, settings)  # fail early on a bad setting
    ex = executor or Executor(jobs or os.cpu_count() or 1)
    chunks = chunks_of(settings, chunk)
    results: list[list[FlightRecord] | None] = [None] * len(chunks)
    total = settings.samples * len(settings.controllers)
    n_done = 0

    def got(i: int, recs: list[FlightRecord]) -> None:
        nonlocal n_done
        results[i] = recs
        for rec in recs:
            n_done += 1
            if progress is not None:
                progress(rec, n_done, total)

    try:
        map_items(ex, fly_chunk, chunks, got)
    except KeyboardInterrupt:
        done = [r for recs in results if recs is not None for r in recs]
        raise Interrupted(done, f"{len(done)} of {total} flights finished") from None
    out = [r for recs in results if recs is not None for r in recs]
    if len(out) != total:  # pragma: no cover - map_items yields every item or raises
        raise RuntimeError(f"robustness: {len(out)} of {total} flights came back")
    return out


# ------------------------------------------------------------------------- summary

def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion k/n (scipy.stats.binomtest(...).proportion_ci)."""
    if n == 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (max(0.0, float(ci.low)), min(1.0, float(ci.high)))


def summarize(records: Sequence[FlightRecord], controllers: Sequence[str] = CONTROLLERS) -> list[dict[str, Any]]:
    """Per controller: counts and rates of each outcome, saturation, and error percentiles."""
    rows: list[dict[str, Any]] = []
    for ctl in controllers:
        rs = [r for r in records if r.controller == ctl]
        n = len(rs)
        if n == 0:
            continue
        row: dict[str, Any] = {"controller": ctl, "flights": n}
        for name in ("flies", "degraded", "diverges"):
            k = sum(1 for r in rs if r.outcome == name)
            lo, hi = wilson(k, n)
            row.update({name: k, f"{name}_rate": k / n, f"{name}_ci_lo": lo, f"{name}_ci_hi": hi})
        k = sum(1 for r in rs if r.saturates)
        lo, hi = wilson(k, n)
        row.update({"saturates": k, "saturates_rate": k / n, "saturates_ci_lo": lo, "saturates_ci_hi": hi})
        sat = [r for r in rs if r.saturates]
        row["flies_given_saturated"] = sum(1 for r in sat if r.outcome == "flies")
        row["fault_flights"] = sum(1 for r in rs if r.fault_steps > 0)
        row["nonfinite_u_flights"] = sum(1 for r in rs if r.nonfinite_u)
        errs = np.array([r.max_err_m for r in rs if r.outcome != "diverges"], dtype=float)
        duty = np.array([r.torque_sat_share for r in rs], dtype=float)
        row["median_torque_sat_share"] = float(np.median(duty))
        row["p90_torque_sat_share"] = float(np.percentile(duty, 90))
        row["flies_smooth"] = sum(1 for r in rs if r.outcome == "flies" and r.torque_sat_share < SMOOTH_DUTY)
        row["median_max_err_m"] = float(np.median(errs)) if errs.size else math.nan
        row["p90_max_err_m"] = float(np.percentile(errs, 90)) if errs.size else math.nan
        for flag_name in ("SAT_U1", "SAT_U2", "SAT_U3", "SAT_U4", "TILT_LIMIT", "MOTOR_SAT"):
            row[f"n_{flag_name}"] = sum(1 for r in rs if flag_name in r.sat_flags)
        rows.append(row)
    return rows


def paired(records: Sequence[FlightRecord], a: str, b: str) -> tuple[int, int]:
    """(samples where a flies and b does not, samples where b flies and a does not)."""
    by: dict[tuple[int, str], str] = {(r.sample.index, r.controller): r.outcome for r in records}
    idx = sorted({r.sample.index for r in records})
    ab = sum(1 for i in idx if by.get((i, a)) == "flies" and by.get((i, b), "flies") != "flies")
    ba = sum(1 for i in idx if by.get((i, b)) == "flies" and by.get((i, a), "flies") != "flies")
    return ab, ba


#: Drawn factors of the breakdown table: (label, getter, lo, hi) with three equal bins over [lo, hi].
Factor = tuple[str, Callable[[Sample], float], float, float]


def _factor(label: str, getter: Callable[[Sample], float], key: str) -> Factor:
    """One row of FACTORS: the bins span RANGES[key] (a (lo, hi) pair)."""
    lo, hi = RANGES[key]
    return (label, getter, float(lo), float(hi))


FACTORS: tuple[Factor, ...] = (
    _factor("disturbance scale", lambda s: s.disturbance_scale, "disturbance_scale"),
    _factor("initial-offset level", lambda s: s.offset_level, "offset_level"),
    _factor("noise level", lambda s: s.noise_level, "noise_level"),
    _factor("delay [periods]", lambda s: float(s.delay), "delay_periods"),
)


def factor_table(records: Sequence[FlightRecord], controllers: Sequence[str]) -> list[str]:
    """Markdown rows: the flies count per controller in three bins of every drawn factor,
    then per mass-profile kind and per reference case."""
    lines = ["| factor | bin | " + " | ".join(f"{c} flies" for c in controllers) + " |",
             "|---|---|" + "---|" * len(controllers)]

    def cells(pred: Callable[[Sample], bool]) -> str:
        out = []
        for c in controllers:
            rs = [r for r in records if r.controller == c and pred(r.sample)]
            k = sum(1 for r in rs if r.outcome == "flies")
            out.append(f"{k}/{len(rs)}" + (f" ({100 * k / len(rs):.0f} %)" if rs else ""))
        return " | ".join(out)

    factors = list(FACTORS)
    taus = [r.sample.motor_tau for r in records if r.sample.motor_tau is not None]
    if taus:  # the rigid-body study: the rotor lag is one more factor, binned over its drawn range
        factors.append(("rotor lag [ms]", lambda s: -1.0 if s.motor_tau is None else 1000.0 * s.motor_tau,
                        0.0, 1000.0 * max(max(taus), 1e-12)))
    for label, get, lo, hi in factors:
        edges = np.linspace(lo, hi, 4)
        for i in range(3):
            a, b = float(edges[i]), float(edges[i + 1])
            last = i == 2

            def pred(s: Sample, a: float = a, b: float = b, last: bool = last, get: Any = get) -> bool:
                v = get(s)
                return a <= v < b or (last and v == b)

            lines.append(f"| {label} | [{a:.3g}, {b:.3g}{']' if last else ')'} | {cells(pred)} |")
    def is_kind(kind: str) -> Callable[[Sample], bool]:
        return lambda s: s.mass_kind == kind

    def is_case(case: int) -> Callable[[Sample], bool]:
        return lambda s: s.case == case

    for kind in RANGES["mass_kinds"]:
        lines.append(f"| mass profile | {kind} | {cells(is_kind(kind))} |")
    for case in RANGES["case"]:
        lines.append(f"| reference | case {case} | {cells(is_case(case))} |")
    return lines


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100 * x:.0f} %"


def summary_markdown(rows: Sequence[dict[str, Any]], records: Sequence[FlightRecord], settings: StudySettings
                     ) -> str:
    lines = [
        f"{settings.samples} samples x {len(settings.controllers)} controllers, seed {settings.seed}, "
        f"{settings.duration:g} s flights, control at {1.0 / (settings.dt * settings.control_every):g} Hz; "
        f"flies = no divergence and max ||p - p_d|| <= "
        f"{settings.threshold_m:g} m for t >= {settings.settle_s:g} s. Brackets: Wilson 95 % interval."
        + ("" if settings.motor_tau_max <= 0 else
           f" Plant: the rigid body with a rotor lag uniform in [0, {1000 * settings.motor_tau_max:g}] ms.")
        + ("" if settings.vehicle is None else f" Vehicle: `{settings.vehicle}` (masses and limits scaled to it).")
        + ("" if settings.sensor_offset_max <= 0 else
           f" Sensor point: up to {100 * settings.sensor_offset_max:g} cm from the CoM, not told to the controller."),
        "",
        "| controller | flies | degraded | diverges | saturates | flies when saturated | median / p90 max error "
        "after 5 s [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        def cell(name: str) -> str:
            return (f"{r[name]}/{r['flights']} = {_pct(r[name + '_rate'])} "
                    f"[{_pct(r[name + '_ci_lo'])}, {_pct(r[name + '_ci_hi'])}]")
        lines.append(
            f"| {r['controller']} | {cell('flies')} | {cell('degraded')} | {cell('diverges')} | "
            f"{cell('saturates')} | {r['flies_given_saturated']}/{r['saturates']} | "
            f"{r['median_max_err_m']:.3f} / {r['p90_max_err_m']:.3f} |")
    lines += ["", "Saturation flags seen (flights): " + "; ".join(
        f"{r['controller']}: " + ", ".join(f"{f} {r['n_' + f]}" for f in
                                           ("SAT_U1", "SAT_U2", "SAT_U3", "SAT_U4", "TILT_LIMIT", "MOTOR_SAT"))
        for r in rows) + "."]
    lines.append("Flights with fault steps: " + ", ".join(f"{r['controller']} {r['fault_flights']}" for r in rows)
                 + "; with a non-finite recorded U: " + ", ".join(f"{r['controller']} {r['nonfinite_u_flights']}"
                                                                  for r in rows) + ".")
    lines += ["", f"Torque-limit duty (share of the controller steps with U2, U3, U4 limited or a motor saturated; "
              f"a flight that flies with its torques on their limits is a limit cycle): flies with a duty under "
              f"{SMOOTH_DUTY:.0%} / median / p90 duty:", "",
              "| controller | flies, duty < " + f"{SMOOTH_DUTY:.0%}" + " | median duty | p90 duty |", "|---|---|---|---|"]
    lines += [f"| {r['controller']} | {r['flies_smooth']}/{r['flights']} | {_pct(r['median_torque_sat_share'])} | "
              f"{_pct(r['p90_torque_sat_share'])} |" for r in rows]
    ctls = [r["controller"] for r in rows]
    lines += ["", "Where the flights fail (flies per bin of each drawn factor):", ""]
    lines += factor_table(records, ctls)
    lines.append("")
    if "asmc-arsmc" in ctls:
        pairs = []
        for other in ctls:
            if other != "asmc-arsmc":
                ab, ba = paired(records, "asmc-arsmc", other)
                pairs.append(f"vs {other}: ARSMC alone flies {ab}, {other} alone flies {ba}")
        if pairs:
            lines.append("Paired (same samples): " + "; ".join(pairs) + ".")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------- figure



def plot_study(records: Sequence[FlightRecord], settings: StudySettings, path: Path) -> Path:
    """Outcome bars per controller and max error after 5 s against each drawn factor."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7.2), dpi=80)
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 3)
    ctls = [c for c in settings.controllers if any(r.controller == c for r in records)]
    ax = axs[0, 0]
    x = np.arange(len(ctls))
    bottoms = np.zeros(len(ctls))
    for name, color in OUTCOME_COLORS.items():
        vals = np.array([sum(1 for r in records if r.controller == c and r.outcome == name) for c in ctls], float)
        n = np.array([sum(1 for r in records if r.controller == c) for c in ctls], float)
        ax.bar(x, vals / n, bottom=bottoms, color=color, label=name, width=0.6)
        bottoms += vals / n
    sat = np.array([sum(1 for r in records if r.controller == c and r.saturates) for c in ctls], float)
    n = np.array([sum(1 for r in records if r.controller == c) for c in ctls], float)
    ax.plot(x, sat / n, "kD", label="saturates")
    ax.set_xticks(x, [c.replace("asmc-", "") for c in ctls])
    ax.set_ylim(0, 1.3)
    ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_ylabel("fraction of flights")
    ax.set_title(f"outcomes ({settings.samples} samples each)")
    ax.legend(fontsize=7, loc="upper center", ncol=4, handletextpad=0.3, columnspacing=0.8)

    top = 30.0
    factors: list[tuple[str, Callable[[Sample], float]]] = [
        ("disturbance scale", lambda s: s.disturbance_scale),
        ("initial-offset level", lambda s: s.offset_level),
        ("noise level", lambda s: s.noise_level),
        ("delay [ms]", lambda s: s.delay * DRAW_PERIOD_S * 1e3),
        ("mass change m_end - m_0 [kg]", lambda s: s.mass_points[-1][1] - s.mass_points[0][1]),
    ]
    rng = np.random.default_rng(0)
    for k, (label, get) in enumerate(factors):
        ax = axs.flat[k + 1]
        for j, c in enumerate(ctls):
            rs = [r for r in records if r.controller == c]
            xs = np.array([get(r.sample) for r in rs], float)
            ys = np.array([min(r.max_err_m, top) if r.outcome != "diverges" else top for r in rs], float)
            ys = np.where(ys > 0, ys, 1e-3)
            jitter = rng.uniform(-0.1, 0.1, ys.size) * (top / 10) * (ys >= top)
            div = np.array([r.outcome == "diverges" for r in rs])
            ax.scatter(xs[~div], ys[~div], s=12, color=controller_color(c, j), alpha=0.7,
                       label=c.replace("asmc-", "") if k == 0 else None)
            ax.scatter(xs[div], ys[div] + jitter[div], s=22, marker="x", color=controller_color(c, j))
        ax.axhline(settings.threshold_m, color="k", linestyle="--", linewidth=1)
        ax.set_yscale("log")
        ax.set_ylim(1e-2, top * 1.6)
        ax.set_xlabel(label)
        ax.set_ylabel("max ||p - p_d|| after 5 s [m]")
        if k == 0:
            ax.legend(fontsize=7, title="x at top: diverged", title_fontsize=7)
    fig.suptitle("Robustness study: realistic 2 kg quad, limits on (dashed: flies threshold)", fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    return path


# ------------------------------------------------------------------------- outputs

def write_outputs(records: Sequence[FlightRecord], settings: StudySettings, out_dir: Path, wall_s: float,
                  figures: bool = True, command: str = "", interrupted: bool = False) -> dict[str, Path]:
    """flights.csv, summary.csv, summary.md, study.json and (figures) robustness.png in out_dir.

    ``interrupted``: the study was stopped (Ctrl-C) and ``records`` are the flights finished
    by then; summary.md and study.json say so.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    rows = [r.row() for r in records]
    p = out_dir / "flights.csv"
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["sample"])
        w.writeheader()
        w.writerows(rows)
    paths["flights"] = p
    summ = summarize(records, settings.controllers)
    p = out_dir / "summary.csv"
    with p.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(summ[0]) if summ else ["controller"])
        w.writeheader()
        w.writerows(summ)
    paths["summary_csv"] = p
    md = summary_markdown(summ, records, settings)
    planned = settings.samples * len(settings.controllers)
    if interrupted:
        md = (f"**Interrupted** (Ctrl-C) after {len(records)} of {planned} flights: the tables below cover "
              "the finished flights only.\n\n" + md)
    p = out_dir / "summary.md"
    p.write_text(md, encoding="utf-8")
    paths["summary_md"] = p
    doc = {
        "command": command, "settings": asdict(settings), "ranges": RANGES,
        "vehicle_preset": f"{VEHICLE_PRESET}.toml", "vehicle": load_partial(builtin_preset_path(VEHICLE_PRESET)),
        "wall_time_s": wall_s, "cpu_count": os.cpu_count(), "summary": summ,
        "interrupted": interrupted, "flights_done": len(records), "flights_planned": planned,
    }
    p = out_dir / "study.json"
    write_json(p, doc)
    paths["json"] = p
    paths["scenarios"] = write_sample_scenarios(records, settings, out_dir / "scenarios", command)
    if figures and records:
        paths["figure"] = plot_study(records, settings, out_dir / "robustness.png")
    return paths


def write_sample_scenarios(records: Sequence[FlightRecord], settings: StudySettings, folder: Path,
                           command: str = "") -> Path:
    """``folder/sample-NNNN.toml`` for every sample in ``records`` (:func:`sample_scenario`)."""
    folder.mkdir(parents=True, exist_ok=True)
    by_sample: dict[int, list[FlightRecord]] = {}
    for r in records:
        by_sample.setdefault(r.sample.index, []).append(r)
    for recs in by_sample.values():
        sample = recs[0].sample
        outcomes = ", ".join(f"{r.controller} {r.outcome}" for r in recs)
        header = [f"Sample {sample.index} of the robustness study ({command or 'quav-harness robustness'}):",
                  f"{outcomes}. Fly it again:",
                  f"    quav-harness run {folder.name}/sample-{sample.index:04d}.toml"]
        text = scenario_toml(sample_scenario(sample, settings), header)
        (folder / f"sample-{sample.index:04d}.toml").write_text(text, encoding="utf-8")
    return folder


# ------------------------------------------------------------------------- command line

def _controllers(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    bad = [n for n in names if n not in CONTROLLERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: choose from {', '.join(CONTROLLERS)} (comma separated)")
    return names


def _rate(text: str) -> float:
    """``--rate``: a controller rate whose period is a whole number of plant steps (2e-4 s)."""
    try:
        hz = float(text)
    except ValueError:
        hz = math.nan
    k = 1.0 / (hz * StudySettings.dt) if math.isfinite(hz) and hz > 0 else math.nan
    if not (math.isfinite(k) and k >= 1.0 - 1e-9 and abs(k - round(k)) < 1e-6):
        raise argparse.ArgumentTypeError(f"{text} Hz: the controller period must be a whole number of plant steps "
                                         f"of {StudySettings.dt:g} s: 5000 / k Hz for k = 1, 2, ... (2500, 1000, "
                                         "500, 250, ...)")
    return hz


def setup_parser(p: argparse.ArgumentParser) -> None:
    """``quav-harness robustness``: the arguments (see :func:`run`)."""
    d = StudySettings()
    p.description = ("Seeded Monte Carlo of the controllers over disturbance scale and phase, mass "
                     "profile, initial offset, measurement noise and delay, with the actuator limits of a "
                     "realistic 2 kg quad; writes DIR/robustness/{flights.csv,summary.csv,summary.md,"
                     "study.json,robustness.png}. See docs/robustness.md.")
    add_out(p, "robustness/")
    p.add_argument("--samples", type=number(int, 1), default=d.samples, metavar="N",
                   help=f"samples (each flown by every controller; default {d.samples})")
    add_jobs(p, "flight chunks")
    p.add_argument("--seed", type=number(int, 0), default=d.seed, metavar="S", help=f"study seed (default {d.seed})")
    p.add_argument("--duration", type=number(float, SETTLE_S, 3600, lo_closed=False), default=d.duration, metavar="S",
                   help=f"flight length [s] (default {d.duration:g})")
    p.add_argument("--controllers", type=_controllers, default=d.controllers, metavar="LIST",
                   help="comma-separated subset of " + ", ".join(CONTROLLERS))
    p.add_argument("--preset", default=None, metavar="FILE",
                   help="overlay a preset (a partial scenario, e.g. paper-vehicle-tuned) on every case, so tuned "
                        "gains are judged here too")
    p.add_argument("--motor-tau-max", type=number(float, 0.0, 0.2), default=d.motor_tau_max, metavar="S",
                   help="fly the rigid-body plant ([plant] model = \"rigid_body\", its default rotors) with a rotor "
                        "lag drawn per sample, uniform in [0, S] s; the other draws stay those of the same seed "
                        "(default 0: eq. (4))")
    p.add_argument("--vehicle", default=None, metavar="FILE",
                   help="fly this vehicle (a vehicle file or a shipped vehicle's name, docs/vehicles.md) in every "
                        "case: masses drawn relative to its mass, the realistic limits scaled to it")
    p.add_argument("--sensor-offset-max", type=number(float, 0.0, 0.5), default=d.sensor_offset_max, metavar="M",
                   help="draw the sensor point per sample, up to M metres from the CoM in a uniform direction, "
                        "not told to the controller (default 0: at the CoM)")
    p.add_argument("--rate", type=_rate, default=1.0 / (d.dt * d.control_every), metavar="HZ",
                   help="controller rate [Hz]: 5000 / k for a whole k, e.g. 2500 (the default), 1000, 500, 250; "
                        "the drawn delays keep their length in seconds")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="fly on a Dask cluster: a scheduler address (tcp://host:8786) or 'local' for a "
                        "LocalCluster of --jobs workers (default: local threads; docs/scale.md)")
    p.add_argument("--chunk", type=number(int, 1, 10_000), default=4, metavar="K",
                   help="flights per task (default 4); the results do not depend on it")
    p.add_argument("--no-figures", action="store_true", help="no robustness.png")
    add_quiet(p, "the last line")
    p.epilog = exit_codes(done="done (a diverging flight is a result, not a failure)",
                          interrupted="the flights finished by then are written, marked as interrupted")


def run(args: argparse.Namespace) -> int:
    """``quav-harness robustness ...``; the exit status (the epilog of :func:`setup_parser`)."""
    preset = args.preset
    if preset is not None:
        try:
            preset = str(resolve_preset(preset))  # a file, or a shipped preset by name
        except (OSError, ValueError):
            pass  # reported below, as the file it names
    vehicle = args.vehicle
    if vehicle is not None:
        try:
            vehicle = str(load_vehicle(vehicle)[1])  # a file, or a shipped vehicle by name
        except (OSError, ValueError) as exc:
            print(f"quav-harness robustness: --vehicle {vehicle}: {str(exc).splitlines()[0]}", file=sys.stderr)
            return EXIT_USAGE
    settings = StudySettings(samples=args.samples, seed=args.seed, duration=args.duration,
                             controllers=args.controllers, preset=preset, motor_tau_max=args.motor_tau_max,
                             control_every=int(round(1.0 / (args.rate * StudySettings.dt))), vehicle=vehicle,
                             sensor_offset_max=args.sensor_offset_max)
    if settings.preset is not None:
        try:
            apply_preset(builtin_scenario(1), settings.preset)
        except (OSError, ValueError) as exc:
            print(f"quav-harness robustness: --preset {settings.preset}: {str(exc).splitlines()[0]}", file=sys.stderr)
            return EXIT_USAGE
    n = settings.samples * len(settings.controllers)
    # local threads: at most one per chunk; a LocalCluster: --jobs worker processes (a scheduler: its own workers)
    jobs = resolve_jobs(args.jobs, math.ceil(n / args.chunk) if args.scheduler is None else n)
    interrupted = False
    records: list[FlightRecord] = []
    t0 = time.perf_counter()
    try:
        with open_executor(args.scheduler, jobs) as ex:
            if not args.quiet:
                print(f"robustness: {settings.samples} samples x {len(settings.controllers)} controllers = {n} "
                      f"flights of {settings.duration:g} s on {ex.description} (seed {settings.seed})", flush=True)
            with Progress(n, "flight", args.quiet) as prog:
                every = max(1, n // 10)

                def on_flight(rec: FlightRecord, n_done: int, n_total: int) -> None:
                    prog.advance()
                    if not prog.has_bar and (n_done % every == 0 or n_done == n_total):
                        prog.line(f"[{n_done}/{n_total}] {prog.elapsed:.0f} s elapsed, ~{prog.eta():.0f} s to go "
                                  f"(last: sample {rec.sample.index} {rec.controller}: {rec.outcome})")

                try:
                    t0 = time.perf_counter()
                    records = run_study(settings, jobs=jobs, progress=on_flight, executor=ex, chunk=args.chunk)
                except Interrupted as exc:
                    records, interrupted = list(exc.partial), True
    except ClusterError as exc:
        print(f"quav-harness robustness: error: {exc}", file=sys.stderr, flush=True)
        return EXIT_USAGE
    except KeyboardInterrupt:  # Ctrl-C before run_study's own handler (executor start-up): nothing finished
        interrupted = True
    wall = time.perf_counter() - t0
    out_dir = args.out / "robustness"
    paths = write_outputs(records, settings, out_dir, wall, figures=not args.no_figures,
                          command=getattr(args, "command_line", "quav-harness robustness"), interrupted=interrupted)
    if interrupted:
        print(f"robustness: interrupted after {len(records)} of {n} flights ({wall:.1f} s); the finished flights "
              f"are written in {out_dir} (marked as interrupted)", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED
    if not args.quiet:
        print(paths["summary_md"].read_text(encoding="utf-8"), end="")
    print(f"robustness: {n} flights in {wall:.1f} s wall time; results in {out_dir}", flush=True)
    return EXIT_OK
