"""A sample as a scenario: its case with the realistic vehicle's limits and the draw laid over it."""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from quav_harness.scenario import disturbances as _dist
from quav_harness.scenario.files import builtin_scenario
from quav_harness.scenario.overlay import apply_preset, overlay_scenario
from quav_harness.scenario.schema import Scenario
from quav_harness.scenario.sim_config import to_sim_config
from quav_harness.scenario.vehicle_file import apply_vehicle, load_vehicle
from quav_harness.scenario.vehicle_limits import realistic_limits, rotors_for, vehicle_limits
from .draws import RANGES, Sample
from .settings import DRAW_PERIOD_S, VEHICLE_PRESET, StudySettings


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
    """The scenario of one sample: its case with the realistic vehicle (:data:`~quav_harness.studies.robustness.settings.VEHICLE_PRESET`)
    and the draw (disturbance phases and scale, mass profile, initial offset, sensor noise and
    delay, rotor lag). Written as a file (:func:`~quav_harness.studies.robustness.outputs.write_outputs`), ``quav-harness run`` flies it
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
        if settings.vehicle is not None:  # its described rotors, else the (scaled) mixer's, thrust to weight 2
            overlay["plant"].update(rotors_for(load_vehicle(settings.vehicle)[0]))
    return overlay_scenario(base, overlay, f"robustness sample {sample.index}")


def delay_periods(sample: Sample, settings: StudySettings) -> int:
    """The sample's drawn delay (periods of :data:`~quav_harness.studies.robustness.settings.DRAW_PERIOD_S`) in the study's controller periods."""
    period = settings.dt * settings.control_every
    return int(round(sample.delay * DRAW_PERIOD_S / period))


def sample_config(sample: Sample, controller: str, settings: StudySettings = StudySettings()) -> Any:
    """The ``quavctl.SimConfig`` of one sample flown by one controller (:func:`sample_scenario`)."""
    return to_sim_config(sample_scenario(sample, settings), controller)


@functools.cache
def _vehicle_limits(vehicle: str | None = None) -> dict[str, Any]:
    """The realistic vehicle's preset (:data:`~quav_harness.studies.robustness.settings.VEHICLE_PRESET`), read once, moved to
    ``vehicle`` (:func:`~quav_harness.scenario.vehicle_limits.vehicle_limits`: by its rotors when it describes them,
    else by its weight and arm) when one is given."""
    return realistic_limits() if vehicle is None else vehicle_limits(load_vehicle(vehicle)[0])


def draw_scenario(sample: Sample, settings: StudySettings, overlay: Mapping[str, Any]) -> Scenario:
    """:func:`sample_scenario` with ``overlay`` (a partial scenario, e.g. a tuning trial's gains)
    laid over it; the realistic limits win over the overlay's, as they win over the study's preset."""
    sc = sample_scenario(sample, settings)
    if not overlay:
        return sc
    return overlay_scenario(overlay_scenario(sc, dict(overlay), "gains"), _vehicle_limits(settings.vehicle),
                            VEHICLE_PRESET)
