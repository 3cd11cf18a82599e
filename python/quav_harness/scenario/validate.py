"""A parsed TOML table -> a checked :class:`~quav_harness.scenario.schema.Scenario`.

Parsing is pure Python (no extension needed): every key is checked for its
name (unknown keys are rejected with the list of allowed ones), its type and,
for harness-owned settings, its range; then the harness's cross-field rules
(:func:`check_semantics`). Ranges of the simulator's own parameters (gains, vehicle,
step, ...) are checked by the C++ validation when the scenario is turned into a
``quavctl.SimConfig`` (:mod:`quav_harness.scenario.sim_config`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
import typing
from typing import Any

from quav_harness.scenario.schema import (
    AXES6,
    CONTROLLERS,
    MAX_ROTORS,
    PlantSection,
    Scenario,
    ScenarioError,
    VehicleSection,
    _join,
    _unwrap_optional,
)

_PI_RE = re.compile(
    r"^\s*(?P<sign>[+-])?\s*(?:(?P<num>\d+(?:\.\d*)?|\.\d+)\s*\*?\s*)?pi\s*(?:/\s*(?P<den>\d+(?:\.\d*)?|\.\d+))?\s*$"
)


__all__ = [
    "parse_scenario",
]


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return repr(value)


#: TOML's names of the Python types a TOML table holds, bool before int (a bool is an int).
_TOML_TYPE_NAMES: tuple[tuple[type, str], ...] = (
    (bool, "boolean"), (int, "integer"), (float, "number"), (str, "string"), (dict, "table"), (list, "array"))


def _type_name(value: Any) -> str:
    return next((name for t, name in _TOML_TYPE_NAMES if isinstance(value, t)), type(value).__name__)


def _wrong_type(path: str, value: Any, expected: str) -> ScenarioError:
    return ScenarioError(path, f"{path} = {_describe(value)} has the wrong type ({_type_name(value)}): "
                               f"expected {expected}")


def _number(value: Any, path: str) -> float:
    """A finite or infinite float from a TOML number or a 'pi' expression like "pi/6"."""
    if isinstance(value, bool):
        raise _wrong_type(path, value, "a number")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        m = _PI_RE.match(value)
        if m:
            num = float(m.group("num")) if m.group("num") else 1.0
            den = float(m.group("den")) if m.group("den") else 1.0
            if den == 0.0:
                raise ScenarioError(path, f"{path} = {value!r}: division by zero")
            v = num * math.pi / den
            return -v if m.group("sign") == "-" else v
        raise ScenarioError(path, f"{path} = {value!r} has the wrong type (string): expected a number "
                                  f"(or a multiple of pi written like \"pi/6\", \"-2*pi\", \"0.5pi/3\")")
    raise _wrong_type(path, value, "a number")


def _n(k: int) -> str:
    return f"{k} element" if k == 1 else f"{k} elements"


def _check_range(path: str, v: float | int, rng: tuple[float, float, bool, bool]) -> None:
    lo, hi, lo_in, hi_in = rng
    ok = (v >= lo if lo_in else v > lo) and (v <= hi if hi_in else v < hi)
    if not ok or (isinstance(v, float) and math.isnan(v)):
        raise ScenarioError(path, f"{path} = {v:g} is outside the allowed range {_range_text(rng)}")


def _range_text(rng: tuple[float, float, bool, bool]) -> str:
    lo, hi, lo_in, hi_in = rng

    def fmt(x: float) -> str:
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:g}"

    return f"{'[' if lo_in else '('}{fmt(lo)}, {fmt(hi)}{']' if hi_in else ')'}"


def _convert(value: Any, tp: Any, path: str, md: typing.Mapping[str, Any]) -> Any:
    tp, optional = _unwrap_optional(tp)
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if not isinstance(value, dict):
            raise _wrong_type(path, value, f"a table [{path}]")
        return _parse_table(value, tp, path)
    if tp is bool:
        if not isinstance(value, bool):
            raise _wrong_type(path, value, "true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _wrong_type(path, value, "an integer")
        if "range" in md:
            _check_range(path, value, md["range"])
        return value
    if tp is float:
        v = _number(value, path)
        if "range" in md:
            _check_range(path, v, md["range"])
        return v
    if tp is str:
        if not isinstance(value, str):
            raise _wrong_type(path, value, "a string")
        choices = md.get("choices")
        if choices and value not in choices:
            raise ScenarioError(path, f"{path} = {value!r} is not allowed: choose one of "
                                      + ", ".join(repr(c) for c in choices))
        return value
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        variadic = len(args) == 2 and args[1] is Ellipsis
        if variadic and args[0] is float and md.get("scalar_ok") and not isinstance(value, list):
            # one number for every element, e.g. rms = 0.2
            v = _number(value, path)
            items: list[Any] = [v] * int(md["len"])
        elif not isinstance(value, list):
            n = md.get("len") or (None if variadic else len(args))
            raise _wrong_type(path, value, f"an array of {n} numbers" if n else "an array")
        else:
            items = value
        if variadic:
            want = md.get("len")
            if want is not None and len(items) != want:
                raise ScenarioError(path, f"{path} has {_n(len(items))}: expected exactly {want}")
            maxlen = md.get("maxlen")
            if maxlen is not None and len(items) > maxlen:
                raise ScenarioError(path, f"{path} has {_n(len(items))}: at most {maxlen} allowed")
            sub_md = {k: v for k, v in md.items() if k in ("choices",)}
            out = tuple(_convert(it, args[0], f"{path}[{i}]", sub_md) for i, it in enumerate(items))
            choices = md.get("choices")
            if choices and len(set(out)) != len(out):
                raise ScenarioError(path, f"{path} lists an entry twice: {list(out)}")
            return out
        if len(items) != len(args):
            raise ScenarioError(path, f"{path} has {_n(len(items))}: expected exactly {len(args)}")
        return tuple(_convert(it, a, f"{path}[{i}]", {}) for i, (it, a) in enumerate(zip(items, args)))
    raise TypeError(f"unsupported schema type {tp!r} at {path}")  # pragma: no cover - schema bug


@functools.cache
def _table_schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """The type hints and the public fields of table class `cls` (resolved once per class:
    typing.get_type_hints was most of the time of loading a scenario)."""
    hints = typing.get_type_hints(cls)
    return hints, {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}


def _checked_keys(data: dict[str, Any], cls: type, path: str) -> tuple[dict[str, Any], dict[str, dataclasses.Field[Any]]]:
    """The type hints and the public fields of table class `cls`; ScenarioError for a key it lacks."""
    hints, fields = _table_schema(cls)
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = _join(path, unknown[0])
        where = f"[{path}]" if path else "the top level"
        raise ScenarioError(key, f"unknown key {key!r} in {where}; allowed keys: " + ", ".join(fields))
    return hints, fields


def _parse_table(data: dict[str, Any], cls: type, path: str) -> Any:
    hints, fields = _checked_keys(data, cls, path)
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields[name]
        kwargs[name] = _convert(value, hints[name], _join(path, name), f.metadata)
    return cls(**kwargs)


_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


def _check_semantics(sc: Scenario) -> None:
    """Cross-field checks owned by the harness (the simulator checks its own ranges)."""
    if not _NAME_RE.match(sc.name) or sc.name in (".", ".."):
        raise ScenarioError("name", f"name = {sc.name!r} is not allowed: use letters, digits, '.', '_' and '-' "
                                    "(it names the output folder)")
    if not sc.controllers:
        raise ScenarioError("controllers", "controllers is empty: list at least one of "
                                           + ", ".join(repr(c) for c in CONTROLLERS))
    m = sc.mass
    if m.preset is not None and m.points is not None:
        raise ScenarioError("mass.points", "mass.points and mass.preset are exclusive: give only one")
    if m.value is not None and m.preset != "constant":
        raise ScenarioError("mass.value", "mass.value is only used with preset = \"constant\"")
    if m.points is not None and len(m.points) == 0:
        raise ScenarioError("mass.points", "mass.points is empty: give 1 to 32 [t, m] breakpoints")
    d = sc.disturbance
    lo, hi = d.band
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ScenarioError("disturbance.band", f"disturbance.band = [{lo:g}, {hi:g}] is outside the allowed range "
                                                "0 < lo < hi < inf")
    for i, r in enumerate(d.rms):
        if not (math.isfinite(r) and r >= 0.0):
            raise ScenarioError(f"disturbance.rms[{i}]",
                                f"disturbance.rms[{i}] = {r:g} is outside the allowed range [0, inf)")
    custom = [a for a in AXES6 if getattr(d, a) is not None]
    if custom and d.kind != "custom":
        raise ScenarioError(f"disturbance.{custom[0]}",
                            f"disturbance.{custom[0]} is only used with kind = \"custom\" (kind is {d.kind!r})")
    if sc.plant.model == "paper":
        given = [f.name for f in dataclasses.fields(PlantSection) if f.name != "model"
                 and getattr(sc.plant, f.name) is not None]
        if given:
            raise ScenarioError(f"plant.{given[0]}",
                                f"plant.{given[0]} is only used with model = \"rigid_body\" (model is 'paper')")
    _check_rotors(sc.vehicle, "vehicle")
    if sc.controller.model is not None:
        _check_rotors(sc.controller.model, "controller.model")
    ini = sc.initial
    if ini.state is None and not ini.at_reference:
        raise ScenarioError("initial.state", "initial.state is missing: initial.at_reference = false needs "
                                             "initial.state = [12 numbers]")


def _check_rotors(v: VehicleSection, path: str) -> None:
    """The rotor description: one of frame / rotors / px4_rotors, 4-8 rotors, every rotor complete."""
    if v.rotors is not None and v.px4_rotors is not None:
        raise ScenarioError(f"{path}.px4_rotors", f"{path}.px4_rotors and {path}.rotors are exclusive: describe "
                                                  "the rotors one way")
    given = v.rotors if v.rotors is not None else v.px4_rotors
    key = f"{path}.rotors" if v.rotors is not None else f"{path}.px4_rotors"
    if given is not None:
        if not 4 <= len(given) <= MAX_ROTORS:
            raise ScenarioError(key, f"{key} has {_n(len(given))}: a vehicle has 4 to {MAX_ROTORS}")
        if v.frame != "paper_x" or v.frame_size is not None:
            raise ScenarioError(f"{path}.frame", f"{path}.frame is only used without {key}: the rotors say where "
                                                 "they are")
    for i, r in enumerate(v.rotors or ()):
        for name in ("position", "spin"):
            if getattr(r, name) is None:
                raise ScenarioError(f"{path}.rotors[{i}].{name}", f"{path}.rotors[{i}].{name} is missing")
    needs_size = v.frame in ("quad_rectangle", "quad_h")
    if needs_size and v.frame_size is None:
        raise ScenarioError(f"{path}.frame_size", f"{path}.frame = {v.frame!r} needs {path}.frame_size = [lx, ly] "
                                                  "(front-rear and left-right rotor spacing, m)")
    if not needs_size and v.frame_size is not None:
        raise ScenarioError(f"{path}.frame_size", f"{path}.frame_size is only used with frame = 'quad_rectangle' "
                                                  f"or 'quad_h' (frame is {v.frame!r})")


def parse_scenario(data: dict[str, Any], source: str = "") -> Scenario:
    """Build a :class:`~quav_harness.scenario.schema.Scenario` from a parsed TOML document (a dict)."""
    if not isinstance(data, dict):
        raise ScenarioError("", "a scenario must be a TOML table")
    # "state" given without at_reference means: start there.
    ini = data.get("initial")
    if isinstance(ini, dict) and "state" in ini and "at_reference" not in ini:
        data = {**data, "initial": {**ini, "at_reference": False}}
    sc: Scenario = _parse_table(data, Scenario, "")
    ini_s = sc.initial
    if ini_s.state is not None and ini_s.at_reference:
        raise ScenarioError("initial.state", "initial.state is given but initial.at_reference = true: "
                                             "set at_reference = false (or drop it) to use the state")
    _check_semantics(sc)
    return dataclasses.replace(sc, source=source)
