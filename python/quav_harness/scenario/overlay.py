"""Partial scenarios (presets): a document with some keys only, overlaid on a scenario."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from quav_harness.scenario.files import load_partial
from quav_harness.scenario.schema import Scenario, ScenarioError, _join, _unwrap_optional
from quav_harness.scenario.validate import _check_semantics, _checked_keys, _convert, _wrong_type

__all__ = [
    "overlay_scenario",
    "apply_preset",
]


def _overlay_table(obj: Any, data: dict[str, Any], cls: type, path: str) -> Any:
    hints, fields = _checked_keys(data, cls, path)
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = fields[name]
        tp, _ = _unwrap_optional(hints[name])
        sub = _join(path, name)
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            if not isinstance(value, dict):
                raise _wrong_type(sub, value, f"a table [{sub}]")
            base = getattr(obj, name)
            kwargs[name] = _overlay_table(base if base is not None else tp(), value, tp, sub)
        else:
            kwargs[name] = _convert(value, hints[name], sub, f.metadata)
    return dataclasses.replace(obj, **kwargs)


def overlay_scenario(sc: Scenario, data: dict[str, Any], source: str = "") -> Scenario:
    """``sc`` with the keys of a partial scenario document replaced; every other key is kept.

    The keys are checked exactly as in a scenario file (names, types, harness ranges;
    the simulator's ranges when the result goes through :func:`~quav_harness.scenario.sim_config.to_sim_config`). A table
    that ``sc`` leaves out (e.g. ``[controller.actuator]``) starts from its defaults.
    Errors name ``source`` (the preset file) and the dotted key.
    """
    if not isinstance(data, dict):
        raise ScenarioError("", f"{source or 'a preset'}: a partial scenario must be a TOML table")
    try:
        out: Scenario = _overlay_table(sc, data, Scenario, "")
        _check_semantics(out)
    except ScenarioError as exc:
        if source and not str(exc).startswith(source):
            raise ScenarioError(exc.field, f"{source}: {exc}") from None
        raise
    return dataclasses.replace(out, source=sc.source)


def apply_preset(sc: Scenario, preset: str | Path) -> Scenario:
    """``sc`` overlaid with a preset file (a partial scenario, e.g. gain tables only)."""
    return overlay_scenario(sc, load_partial(preset), str(preset))
