"""The robustness study's settings (:class:`StudySettings`) and the thresholds of its outcomes."""

from __future__ import annotations

from dataclasses import dataclass

from quav_harness.scenario.schema import CONTROLLERS
from quav_harness.scenario.vehicle import mass_scale
from quav_harness.scenario.vehicle_file import load_vehicle
from quav_harness.scenario.vehicle_limits import REALISTIC_PRESET


#: the period the measurement delay is drawn in [s] (the default controller period, 2 x 2e-4 s)
DRAW_PERIOD_S = 4e-4


#: ``flies`` needs max ||p - p_d|| after SETTLE_S at most this [m].
FLY_THRESHOLD_M = 0.5


#: The error window starts here [s].
SETTLE_S = 5.0


#: The shipped preset with the limits of the study's 2 kg quadrotor (thrust, torque, tilt, mixer).
VEHICLE_PRESET = REALISTIC_PRESET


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
        """The keyword arguments of :func:`~quav_harness.studies.robustness.draws.draw_sample` these settings imply."""
        scale = 1.0 if self.vehicle is None else mass_scale(load_vehicle(self.vehicle)[0])
        return {"motor_tau_max": self.motor_tau_max, "mass_scale": scale,
                "sensor_offset_max": self.sensor_offset_max}
