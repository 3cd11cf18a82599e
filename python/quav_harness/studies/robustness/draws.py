"""What a sample draws: :data:`RANGES`, :class:`Sample` and :func:`draw_sample` (seeded by (seed, index))."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from quav_harness.scenario import disturbances as _dist
from quav_harness.scenario.vehicle import mass_scale
from .settings import StudySettings


FloatArray = npt.NDArray[np.float64]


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
