"""Scenarios and presets written back as TOML files that load to the same values.

- :func:`dumps_toml`: a nested dict (tables, strings, booleans, integers, floats, arrays of
  those) as TOML text; floats as the shortest text that reads back exactly (``repr``), so a
  written file flies bit for bit what was built in memory;
- :func:`scenario_toml`: a whole :class:`~quav_harness.scenario.schema.Scenario` as a
  scenario file (keys left at their default, ``None``, are omitted).

Python's ``tomllib`` reads TOML but does not write it; this is the small writer the harness
needs for its own data (no dates, no inline tables).
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

from quav_harness.scenario.schema import Scenario, scenario_to_dict

__all__ = ["dumps_toml", "scenario_toml"]


def _value(v: Any, path: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):  # numpy floats too
        f = float(v)
        if not math.isfinite(f):
            return ("-inf" if f < 0 else "inf") if math.isinf(f) else "nan"
        s = repr(f)
        return s if any(c in s for c in ".en") else s + ".0"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a JSON string is a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, path) for x in v) + "]"
    raise TypeError(f"{path}: cannot write a {type(v).__name__} as TOML")


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k)


def dumps_toml(data: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """``data`` as TOML: ``# header`` lines, then each table's values before its sub-tables.

    ``None`` values are left out (TOML has no null; the schema's default applies).
    """
    lines = [f"# {h}" if h else "#" for h in header]
    if lines:
        lines.append("")

    def table(path: str, node: Mapping[str, Any]) -> None:
        values = {k: v for k, v in node.items() if v is not None and not isinstance(v, Mapping)}
        if values:
            if path:
                lines.append(f"[{path}]")
            lines.extend(f"{_key(k)} = {_value(v, f'{path}.{k}' if path else k)}" for k, v in values.items())
            lines.append("")
        for k, v in node.items():
            if isinstance(v, Mapping):
                table(f"{path}.{_key(k)}" if path else _key(k), v)

    table("", data)
    return "\n".join(lines).rstrip() + "\n"


def scenario_toml(sc: Scenario, header: Sequence[str] = ()) -> str:
    """The scenario file of ``sc``: every key it sets (``load_scenario`` reads back ``sc``)."""
    return dumps_toml(scenario_to_dict(sc), header)
