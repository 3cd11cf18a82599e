"""Scenarios and presets written back as TOML files that load to the same values.

- :func:`dumps_toml`: a nested dict (tables, strings, booleans, integers, floats, arrays of
  those; numpy scalars too) as TOML text, written by ``tomli_w``; floats as the shortest text
  that reads back exactly, so a written file flies bit for bit what was built in memory;
- :func:`scenario_toml`: a whole :class:`~quav_harness.scenario.schema.Scenario` as a
  scenario file (keys left at their default, ``None``, are omitted).

Python's ``tomllib`` reads TOML but does not write it; ``tomli_w`` is its writing half.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import tomli_w

from quav_harness.scenario.schema import Scenario, scenario_to_dict

__all__ = ["dumps_toml", "scenario_toml"]


def _plain(v: Any, path: str) -> Any:
    """``v`` as the plain Python types tomli_w writes (numpy scalars to int / float, tuples to
    lists). A table's ``None`` values are left out (TOML has no null), and so is a sub-table
    left with no values: a table that sets nothing is not written (its defaults apply)."""
    if isinstance(v, (bool, str)):
        return v
    if isinstance(v, numbers.Integral):
        return int(v)
    if isinstance(v, numbers.Real):  # numpy floats too
        return float(v)
    if isinstance(v, Mapping):
        out: dict[str, Any] = {}
        for k, x in v.items():
            if x is not None:
                x = _plain(x, f"{path}.{k}" if path else str(k))
                if not (isinstance(x, dict) and not x):
                    out[str(k)] = x
        return out
    if isinstance(v, (list, tuple)):
        return [_plain(x, path) for x in v]
    raise TypeError(f"{path}: cannot write a {type(v).__name__} as TOML")


def dumps_toml(data: Mapping[str, Any], header: Sequence[str] = ()) -> str:
    """``data`` as TOML: ``# header`` lines, then each table's values before its sub-tables.

    ``None`` values are left out (TOML has no null; the schema's default applies).
    """
    lines = [f"# {h}" if h else "#" for h in header]
    text = tomli_w.dumps(_plain(data, ""))
    return ("\n".join(lines) + "\n\n" + text if lines else text).rstrip() + "\n"


def scenario_toml(sc: Scenario, header: Sequence[str] = ()) -> str:
    """The scenario file of ``sc``: every key it sets (``load_scenario`` reads back ``sc``)."""
    return dumps_toml(scenario_to_dict(sc), header)
