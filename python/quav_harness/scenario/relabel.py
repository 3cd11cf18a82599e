"""The C++ validation's and the bindings' messages, re-labelled with the scenario's dotted key path.

``quavctl``'s setters and ``SimConfig.validate()`` name the simulator's fields
(``controller.arsmc.phi.alpha``, ``plant.mass``, ``dt``); a scenario names its own keys
(``vehicle.mass``, ``sim.dt``). :class:`_Setter` assigns a value and turns a setter's error
into a :class:`~quav_harness.scenario.schema.ScenarioError` on the scenario's key;
:func:`_relabel` does the same for a message of the C++ validation.
"""

from __future__ import annotations

import re
from typing import Any

from quav_harness.scenario.schema import AXES6, Scenario, ScenarioError

# Top-level names of a quavctl.SimConfig -> scenario sections.
_TOP_MAP: dict[str, str] = {
    "plant": "vehicle",
    "controller": "controller",
    "trajectory": "trajectory",
    "mass": "mass",
    "disturbance": "disturbance",
    "limits": "limits",
    "measurement": "measurement",
    "dt": "sim.dt",
    "duration": "sim.duration",
    "control_every": "sim.control_every",
    "record_interval": "sim.record_interval",
    "x0": "initial.state",
    "controller_kind": "controllers",
    "x0_at_reference": "initial.at_reference",
    "rigid_body": "plant",
    "plant_model": "plant.model",
}


# Names of a quavctl.CascadeParams (as they may appear without "controller.").
_CONTROLLER_NAMES = frozenset({"model", "asmc", "arsmc", "smc", "bsmc", "td", "printed", "uz_min", "actuator",
                               "mixer", "windup_scale", "td_on_position", "td_on_yaw", "attitude_law", "pid"})


_ISSUE_RE = re.compile(r"^(?P<field>[A-Za-z_][\w.\[\]]*)\s*(?P<rest>(?:=|:).*)$")


_HEAD_RE = re.compile(r"^([A-Za-z_]\w*)(.*)$")


def _scenario_path(cxx_field: str, sc: Scenario | None = None) -> str:
    """The scenario key path of a field name from the C++ validation."""
    f = cxx_field.strip()
    if f.startswith("config."):
        f = f[len("config."):]
    m = _HEAD_RE.match(f)
    if not m:
        return f
    head, rest = m.group(1), m.group(2)
    if head in _CONTROLLER_NAMES:
        head, rest = "controller", "." + f
    if head == "controller":
        if rest.startswith(".attitude_law"):
            return "controllers"
        return "controller" + rest
    mapped = _TOP_MAP.get(head, head)
    path = mapped + rest
    if mapped == "mass":
        path = re.sub(r"^mass\.(?:t|m|points)\[", "mass.points[", path)
    if mapped == "disturbance" and sc is not None and sc.disturbance.kind != "custom":
        chan = rest.lstrip(".").split(".")[0].split("[")[0]
        if chan in AXES6:
            return "disturbance"
    return path


def _relabel(message: str, sc: Scenario | None = None) -> tuple[str, str]:
    """A C++ validation message with the scenario's dotted path; returns (path, message)."""
    msg = message.strip()
    m = _ISSUE_RE.match(msg)
    if not m:
        return "", msg
    path = _scenario_path(m.group("field"), sc)
    rest = m.group("rest")
    r2 = re.match(r"^=\s*(?P<val>\S+) is outside the allowed range (?P<range>.+)$", rest)
    if r2:
        return path, _range_message(path, r2.group("val"), r2.group("range"))
    return path, f"{path} {rest}"


class _Setter:
    """Assign attributes of quavctl objects, turning setter errors into ScenarioError."""

    def __init__(self, sc: Scenario) -> None:
        self.sc = sc

    def __call__(self, obj: Any, attr: str, value: Any, path: str) -> None:
        try:
            setattr(obj, attr, value)
        except AttributeError:
            raise ScenarioError(path, f"{path} is not supported by the installed quavctl extension "
                                      f"(no attribute {attr!r} on {type(obj).__name__}); rebuild it") from None
        except (ValueError, TypeError) as exc:
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            m = _BINDING_RE.search(text)
            if m:
                # a setter that validates a whole table names the field inside it: keep that name
                inner = m.group("name").startswith(path + ".")
                where = (m.group("name") if inner else path) + (m.group("idx") or "")
                raise ScenarioError(where, _named_bounds(_range_message(where, m.group("val"), m.group("range")),
                                                         obj)) from None
            m2 = re.search(r"(is outside the allowed range .*|must be .*|is not .*)$", text)
            if m2:
                raise ScenarioError(path, _named_bounds(f"{path} = {_show(value)} {m2.group(1)}", obj)) from None
            raise ScenarioError(path, f"{path} = {_show(value)} is not accepted: {text}") from None


def _named_bounds(msg: str, obj: Any, mass: float | None = None) -> str:
    """A range named by other fields ('[m_hat_min, m_hat_max]') with their values in force; with
    the controller's vehicle ``mass``, a bound left at 0 shows the value it stands for
    (0.05 m and 50 m, include/quavctl/position_asmc.hpp)."""
    names = [n for n in ("m_hat_min", "m_hat_max") if n in msg and hasattr(obj, n)]
    relative = {"m_hat_min": 0.05, "m_hat_max": 50.0}

    def value(n: str) -> float:
        v = float(getattr(obj, n))
        return relative[n] * mass if v == 0.0 and mass is not None else v
    return msg + (f" ({', '.join(f'{n} = {value(n):g}' for n in names)} kg)" if names else "")


_BINDING_RE = re.compile(
    r"(?P<name>[A-Za-z_][\w.]*)(?P<idx>\[\d+\])?\s*=\s*(?P<val>\S+) is outside the allowed range (?P<range>.+)$")


def _range_message(path: str, value: str, rng: str) -> str:
    """'<path> = <value> is outside the allowed range (a, b)', or '... must be <rule>' for a rule."""
    rng = rng.strip()
    if rng[:1] in "([{":
        return f"{path} = {value} is outside the allowed range {rng}"
    return f"{path} = {value} must be {rng}"


def _get(obj: Any, attr: str, path: str) -> Any:
    """getattr on a quavctl object; a missing attribute means an older extension."""
    try:
        return getattr(obj, attr)
    except AttributeError:
        raise ScenarioError(path, f"{path} is not supported by the installed quavctl extension "
                                  f"(no attribute {attr!r} on {type(obj).__name__}); rebuild it") from None


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    try:
        import numpy as np

        if isinstance(value, np.ndarray):
            return "[" + ", ".join(_show(float(v)) for v in value.ravel()) + "]"
    except ImportError:  # pragma: no cover
        pass
    return str(value)
