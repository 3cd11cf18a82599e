"""A vehicle's realistic limits and rotors: what its allocation can do (docs/allocation.md), and
the realistic vehicle's limits (the shipped ``realistic-vehicle`` preset, stated for the paper's
2 kg quad) moved to it, the same for the robustness study's draws and the design's judged flights.

Without a rotor description the square-X rule of :func:`~quav_harness.scenario.vehicle.scale_limits`
(forces by the weight ratio, roll and pitch torques also by the arm ratio); with one, the ratio of the
rotors' capabilities (:func:`rotor_capability`: the largest thrust and each axis's authority at hover
through ``quavctl.ControlAllocator``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from quav_harness.scenario.files import builtin_preset_path, load_partial
from quav_harness.scenario.schema import VehicleSection
from quav_harness.scenario.vehicle import has_rotor_description, rotor_layout, scale_limits
from quav_harness.scenario.vehicle_file import load_vehicle

#: the shipped preset whose limits are the realistic vehicle's (stated for the paper's 2 kg quad)
REALISTIC_PRESET = "realistic-vehicle"


def plain_copy(x: Any) -> Any:
    """A deep copy of a TOML-shaped table: every mapping a dict, every sequence a list."""
    if isinstance(x, Mapping):
        return {k: plain_copy(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain_copy(v) for v in x]
    return x


@functools.cache
def _realistic() -> dict[str, Any]:
    return load_partial(builtin_preset_path(REALISTIC_PRESET))


def realistic_limits() -> dict[str, Any]:
    """The realistic vehicle's preset as stated, for the paper's 2 kg quad (read once; a copy)."""
    out: dict[str, Any] = plain_copy(_realistic())
    return out


@dataclass(frozen=True)
class RotorCapability:
    """What a vehicle's rotors can do at hover (its take-off mass): from its layout's allocation."""

    max_thrust: float                               # [N] the largest collective thrust with zero torques
    authority: tuple[float, float, float]           # [N m] roll, pitch, yaw torque each axis alone can add


def rotor_capability(v: VehicleSection) -> RotorCapability:
    """``v``'s rotors (its rotor description, or the paper's X of ``arm_length`` with rotors of
    thrust-to-weight 2 when it has none) through ``quavctl.ControlAllocator``: the largest collective
    thrust and each axis's torque authority at the hover thrust m g (docs/allocation.md, "Limits
    derived from the layout")."""
    import quavctl

    alloc = quavctl.ControlAllocator(rotor_layout(quavctl, v))
    a = [float(x) for x in alloc.authority(float(v.mass) * float(v.gravity))]
    return RotorCapability(max_thrust=float(alloc.max_thrust()), authority=(a[0], a[1], a[2]))


def uses_rotors(*vehicles: VehicleSection) -> bool:
    """True when any of ``vehicles`` describes its rotors: the limits then move by :func:`rotor_capability`."""
    return any(has_rotor_description(v) for v in vehicles)


def target_limits(preset: Mapping[str, Any], from_vehicle: VehicleSection,
                  to_vehicle: VehicleSection) -> dict[str, Any]:
    """The preset's ``[controller.actuator]``/``[controller.mixer]`` moved to ``to_vehicle``.

    Without rotor descriptions: ``scale_limits`` states the rule from the paper's vehicle; the
    ratio of its results for the two vehicles is the same rule from ``from_vehicle`` (weight
    ratio, arm ratio). When either vehicle describes its rotors: ``u1_max`` and the torques move
    by the ratio of the two :func:`rotor_capability` (largest thrust; authority per axis), the
    other forces (``u1_min``, the mixer's ``f_min``, ``f_max``, which the controller's mixer does not
    use for a vehicle whose rotors it knows) by the weight ratio.
    """
    ctl = preset.get("controller", {})
    sub = {k: ctl[k] for k in ("actuator", "mixer") if isinstance(ctl.get(k), Mapping)}
    if uses_rotors(from_vehicle, to_vehicle):
        return _moved_by_rotors(sub, from_vehicle, to_vehicle)
    a = scale_limits({"controller": sub}, from_vehicle)["controller"]
    b = scale_limits({"controller": sub}, to_vehicle)["controller"]
    out: dict[str, Any] = plain_copy(sub)
    for table, keys in (("actuator", ("u1_min", "u1_max", "torque_max")), ("mixer", ("f_min", "f_max"))):
        for key in keys:
            if table in out and key in out[table]:
                va, vb, v0 = a[table][key], b[table][key], sub[table][key]
                if isinstance(v0, list | tuple):
                    out[table][key] = [x if fa == fb else x * (fb / fa) for x, fa, fb in zip(v0, va, vb)]
                elif va != vb:
                    out[table][key] = float(v0) * (vb / va)
    return out


def _moved_by_rotors(sub: Mapping[str, Any], from_vehicle: VehicleSection,
                     to_vehicle: VehicleSection) -> dict[str, Any]:
    cf, ct = rotor_capability(from_vehicle), rotor_capability(to_vehicle)
    w = (to_vehicle.mass * to_vehicle.gravity) / (from_vehicle.mass * from_vehicle.gravity)
    out: dict[str, Any] = plain_copy(sub)
    act = out.get("actuator")
    if isinstance(act, dict):
        if "u1_max" in act:
            act["u1_max"] = float(act["u1_max"]) * (ct.max_thrust / cf.max_thrust)
        if "u1_min" in act:
            act["u1_min"] = float(act["u1_min"]) * w
        if "torque_max" in act:
            act["torque_max"] = [float(x) * (b / a) for x, a, b in zip(act["torque_max"], cf.authority, ct.authority)]
    mix = out.get("mixer")
    if isinstance(mix, dict):
        for key in ("f_min", "f_max"):
            if key in mix:
                mix[key] = float(mix[key]) * w
    return out


def rotors_for(vehicle: VehicleSection) -> dict[str, float]:
    """``[plant]`` rotor keys: none for a vehicle that describes its rotors (the plant flies them);
    else rotors of thrust-to-weight 2, the realistic mixer's scaled to the vehicle."""
    if has_rotor_description(vehicle):
        return {}
    mix = scale_limits(realistic_limits(), vehicle)["controller"]["mixer"]
    return {"k_f": float(mix["k_f"]), "k_m": float(mix["k_m"]), "w_max": math.sqrt(float(mix["f_max"]) / float(mix["k_f"]))}


def vehicle_limits(vehicle: VehicleSection) -> dict[str, Any]:
    """The realistic vehicle's limits (``[controller.actuator]`` with tilt 0.6 rad, ``[controller.mixer]``)
    for ``vehicle``, as an overlay.

    Without a rotor description, exactly the robustness study's (``scale_limits``: forces by the
    weight ratio, roll and pitch torques also by the arm ratio). With one, moved from the paper's
    quad by the ratio of the rotors' capabilities (:func:`target_limits`: the largest
    thrust and each axis's authority at hover from the layout's allocation); the controller's mixer
    then allocates to the described rotors with their own thrust limits.
    """
    real = realistic_limits()
    if not has_rotor_description(vehicle):
        return scale_limits(real, vehicle)
    paper = load_vehicle("paper-quad")[0]
    return {"controller": target_limits(real, paper, vehicle)}
