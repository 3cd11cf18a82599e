"""Scenario and preset files: reading them (errors name the file), the shipped ones by name."""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path
from typing import Any

from quav_harness.common.toml_files import TomlFileError, parse_toml, read_text, read_toml
from quav_harness.scenario.schema import Scenario, ScenarioError
from quav_harness.scenario.validate import parse_scenario

__all__ = [
    "load_scenario",
    "loads_scenario",
    "builtin_scenario_path",
    "builtin_scenario",
    "load_partial",
    "builtin_preset_path",
    "resolve_preset",
    "resolve_scenario",
    "shipped_names",
]


def loads_scenario(text: str, source: str = "<string>") -> Scenario:
    """Parse scenario TOML text."""
    try:
        data = parse_toml(text, source)
    except TomlFileError as exc:
        raise ScenarioError("", str(exc)) from None
    return parse_scenario(data, source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and parse a scenario file."""
    p = Path(path)
    try:
        text = read_text(p, "scenario")
    except TomlFileError as exc:
        raise ScenarioError("", str(exc)) from None
    return loads_scenario(text, str(p))


def builtin_scenario_path(case: int) -> Path:
    """Path of the shipped scenario file of paper case 1, 2 or 3."""
    if case not in (1, 2, 3):
        raise ValueError(f"case = {case!r} is outside the allowed range {{1, 2, 3}}")
    res = resources.files("quav_harness.scenario").joinpath("cases", f"case{case}.toml")
    return Path(str(res))


def builtin_scenario(case: int) -> Scenario:
    """The shipped scenario of paper case 1, 2 or 3 (parsed once per process: a Scenario is
    immutable, and a Monte Carlo asks for it once per flight)."""
    return _builtin_scenario(int(case)) if case in (1, 2, 3) else load_scenario(builtin_scenario_path(case))


@functools.cache
def _builtin_scenario(case: int) -> Scenario:
    return load_scenario(builtin_scenario_path(case))


def load_partial(path: str | Path) -> dict[str, Any]:
    """Read a partial scenario (preset) file as a TOML table; ScenarioError if unreadable.

    ``path`` goes through :func:`resolve_preset`: a file, or a shipped preset by name
    (``paper-vehicle-ideal`` or ``paper-vehicle-ideal.toml``).
    """
    p = resolve_preset(path)
    try:
        return read_toml(p, "preset")
    except TomlFileError as exc:
        raise ScenarioError("", str(exc)) from None


def builtin_preset_path(name: str) -> Path:
    """Path of a shipped preset, ``quav_harness/scenario/presets/<name>.toml`` (e.g. ``paper-vehicle-tuned``)."""
    res = Path(str(resources.files("quav_harness.scenario").joinpath("presets", f"{name}.toml")))
    if not res.is_file():
        raise ScenarioError("", f"{name}: neither a file nor a shipped preset; the shipped presets "
                                f"are: {', '.join(shipped_names('presets'))}")
    return res


def shipped_names(kind: str) -> list[str]:
    """The shipped ``cases`` (case1..3 and the hold-outs) or ``presets``, by name (no ``.toml``)."""
    folder = Path(str(resources.files("quav_harness.scenario").joinpath(kind)))
    return sorted(f.stem for f in folder.glob("*.toml"))


def _resolve_shipped(arg: str | Path, kind: str) -> Path:
    path = Path(arg)
    if path.exists() or path.parent != Path("."):
        return path
    name = path.name[:-5] if path.name.endswith(".toml") else path.name
    res = Path(str(resources.files("quav_harness.scenario").joinpath(kind, f"{name}.toml")))
    if res.is_file():
        return res
    what = "scenario" if kind == "cases" else "preset"
    raise ScenarioError("", f"{arg}: neither a file nor a shipped {what}; the shipped {kind} "
                            f"are: {', '.join(shipped_names(kind))}")


def resolve_preset(arg: str | Path) -> Path:
    """A preset argument as a file: an existing path, else a shipped preset by name (with or
    without ``.toml``); ScenarioError listing the shipped presets if it is neither."""
    return _resolve_shipped(arg, "presets")


def resolve_scenario(arg: str | Path) -> Path:
    """A scenario argument as a file: an existing path, else a shipped case or hold-out by name
    (``case2``, ``case2.toml``, ``holdout_spiral``); ScenarioError listing the shipped ones if neither."""
    return _resolve_shipped(arg, "cases")
