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
"""

from __future__ import annotations

import dataclasses
from importlib import resources
from pathlib import Path
from typing import Any

from quav_harness.scenario.files import load_partial
from quav_harness.scenario.overlay import overlay_scenario
from quav_harness.scenario.schema import MassSection, Scenario, ScenarioError, VehicleSection

__all__ = ["shipped_vehicles", "resolve_vehicle", "load_vehicle", "apply_vehicle"]

_ALLOWED_TOP = ("vehicle", "name", "description")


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
    return sc.vehicle, path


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
