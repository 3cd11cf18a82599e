"""Vehicle files: one quadrotor's ``[vehicle]`` table, flown in any scenario with ``--vehicle``.

A vehicle file is a TOML document with a ``[vehicle]`` table (docs/vehicles.md) and optionally
``name`` and ``description`` at the top level; nothing else. :func:`apply_vehicle` puts it in a
scenario the way a user who brings their own vehicle expects:

- ``[vehicle]`` is replaced as a whole: a key the file leaves out takes the schema's default,
  not the scenario's;
- the controller's model is the new vehicle (``[controller.model]`` is dropped): what the
  controller assumes is what the file says;
- the mass profile is scaled by the mass ratio (new over old ``vehicle.mass``), so a case that
  sows half the paper vehicle's mass sows half of this one's; ``controller.asmc.m_hat0``, if the
  scenario sets it, is scaled the same way;
- every change is returned as a note for stderr.

A shipped vehicle is named without a path (``quav_harness/scenario/vehicles/<name>.toml``).

A vehicle that sheds mass in its own work (a sprayer's tank) says so in an optional top-level
``[payload]`` table, ``mass`` [kg, part of ``vehicle.mass``] and ``drain_s`` [s, to empty it
linearly]: :func:`load_payload`, :func:`payload_mass_points`. ``apply_vehicle`` does not use it
(a case keeps its own mass profile, scaled); ``quav-harness design`` flies it as one more judged
flight (``quav_harness.design.flights``, "drain").
"""

from __future__ import annotations

import dataclasses
import math
from importlib import resources
from pathlib import Path
from typing import Any

from quav_harness.scenario.files import load_partial
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.schema import MassSection, Scenario, ScenarioError, VehicleSection
from quav_harness.scenario.sim_config import vehicle_params

__all__ = ["shipped_vehicles", "resolve_vehicle", "load_vehicle", "apply_vehicle", "Payload", "load_payload",
           "payload_mass_points"]

_ALLOWED_TOP = ("vehicle", "name", "description", "payload")


def _shipped_dir() -> Path:
    return Path(str(resources.files("quav_harness.scenario").joinpath("vehicles")))


def shipped_vehicles() -> list[str]:
    """The names of the shipped vehicle files."""
    d = _shipped_dir()
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def resolve_vehicle(arg: str | Path) -> Path:
    """A ``--vehicle`` argument as a file: an existing path, else a shipped vehicle by name (with
    or without ``.toml``); ScenarioError listing the shipped ones if it is neither."""
    path = Path(arg)
    if path.exists():
        return path
    name = path.name[:-5] if path.name.endswith(".toml") else path.name
    shipped = _shipped_dir() / f"{name}.toml"
    if path.parent == Path(".") and shipped.is_file():
        return shipped
    raise ScenarioError("--vehicle", f"vehicle {str(arg)!r} is neither a file nor a shipped vehicle (shipped: "
                                     + ", ".join(shipped_vehicles()) + ")")


def load_vehicle(arg: str | Path) -> tuple[VehicleSection, Path]:
    """The ``[vehicle]`` of a vehicle file (every key checked as in a scenario) and its path."""
    path = resolve_vehicle(arg)
    data = load_partial(path)
    extra = [k for k in data if k not in _ALLOWED_TOP]
    if extra:
        raise ScenarioError(extra[0], f"{path}: a vehicle file holds [vehicle] (and name, description) only; "
                                      f"{extra[0]!r} belongs in a scenario or a preset")
    if not isinstance(data.get("vehicle"), dict):
        raise ScenarioError("vehicle", f"{path}: a vehicle file needs a [vehicle] table")
    sc = overlay_scenario(Scenario(), {"vehicle": data["vehicle"]}, str(path))
    try:  # the model's ranges (mass, inertia, arm, ...), as a flight would check them
        vehicle_params(sc.vehicle)
    except ScenarioError as exc:
        raise ScenarioError(exc.field, f"{path}: {exc}") from None
    return sc.vehicle, path


@dataclasses.dataclass(frozen=True)
class Payload:
    """What a vehicle sheds in flight: ``mass`` [kg] of its take-off mass, linearly over ``drain_s`` [s]."""

    mass: float
    drain_s: float


def load_payload(arg: str | Path) -> Payload | None:
    """The ``[payload]`` of a vehicle file (None without one); ScenarioError naming the key if it is wrong."""
    vehicle, path = load_vehicle(arg)
    data = load_partial(path).get("payload")
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ScenarioError("payload", f"{path}: [payload] must be a table (mass, drain_s)")
    extra = [k for k in data if k not in ("mass", "drain_s")]
    if extra:
        raise ScenarioError(f"payload.{extra[0]}", f"{path}: payload.{extra[0]} is not a key of [payload] "
                                                   "(mass, drain_s)")
    out = {}
    for key, hi in (("mass", float(vehicle.mass)), ("drain_s", math.inf)):
        val = data.get(key)
        if isinstance(val, bool) or not isinstance(val, int | float) or not (0.0 < float(val) < hi):
            raise ScenarioError(f"payload.{key}", f"{path}: payload.{key} = {val!r} must be a number in (0, {hi:g})"
                                + (" (the payload is part of vehicle.mass)" if key == "mass" else ""))
        out[key] = float(val)
    return Payload(mass=out["mass"], drain_s=out["drain_s"])


def payload_mass_points(mass: float, payload: Payload, start_s: float) -> list[list[float]]:
    """``[mass] points``: ``mass`` until ``start_s``, then the payload drained linearly over its ``drain_s``."""
    return [[0.0, mass], [start_s, mass], [start_s + payload.drain_s, mass - payload.mass]]


def _scaled_mass(m: MassSection, k: float) -> MassSection:
    points = None if m.points is None else tuple((t, mk * k) for t, mk in m.points)
    value = None if m.value is None else m.value * k
    return dataclasses.replace(m, points=points, value=value)


def apply_vehicle(sc: Scenario, arg: str | Path) -> tuple[Scenario, list[str]]:
    """``sc`` flown with the vehicle of file ``arg``, and the notes of what changed (see the module)."""
    vehicle, path = load_vehicle(arg)
    old = sc.controller.model if sc.controller.model is not None else sc.vehicle
    k = vehicle.mass / old.mass
    notes = [f"vehicle: {path}"]
    mass = sc.mass
    if mass.preset is not None and mass.preset != "constant":
        # the named profiles are the paper's 2 kg ones: as breakpoints, scaled
        import quavctl  # the profile's breakpoints come from the simulator's definition

        pts = getattr(quavctl.MassProfile, mass.preset)().points
        mass = MassSection(points=tuple((float(t), float(mk)) for t, mk in pts))
    if k != 1.0:
        mass = _scaled_mass(mass, k)
        notes.append(f"vehicle: the mass profile is scaled by {k:.4g} (vehicle.mass {old.mass:g} -> "
                     f"{vehicle.mass:g} kg)")
    asmc = sc.controller.asmc
    if asmc.m_hat0 is not None and k != 1.0:
        asmc = dataclasses.replace(asmc, m_hat0=asmc.m_hat0 * k)
        notes.append(f"vehicle: controller.asmc.m_hat0 scaled to {asmc.m_hat0:g} kg")
    if sc.controller.model is not None:
        notes.append("vehicle: [controller.model] replaced by the vehicle file's [vehicle]")
    controller = dataclasses.replace(sc.controller, model=None, asmc=asmc)
    return dataclasses.replace(sc, vehicle=vehicle, controller=controller, mass=mass), notes


def vehicle_dict(v: VehicleSection) -> dict[str, Any]:
    """The vehicle as a TOML-ready table (None fields left out)."""
    return {k: (list(x) if isinstance(x, tuple) else x) for k, x in dataclasses.asdict(v).items() if x is not None}
