"""One recorded flight (:class:`Run`): its columns in memory and its metrics.

Within one ``quav-harness`` run a flight's recording reaches the metrics, the
figures and the report in memory: the runner hands its :class:`Run` objects on as a
``recorded`` mapping (flight folder -> Run), and :func:`load_run` returns those
without touching the disk. Only a folder flown by another process is read back from
``<case_dir>/<controller>/timeseries.csv`` and ``metrics.json`` (written by
``numpy.savetxt`` with a header row naming the columns, ``# t,x,y,...`` or without
the ``#``, comma- or whitespace-delimited; only the columns a caller needs are parsed).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from quav_harness.common.numbers import finite_or_none

FloatArray = NDArray[np.float64]

TIMESERIES_NAME = "timeseries.csv"
METRICS_NAME = "metrics.json"


def _split_header(line: str) -> tuple[list[str], str | None]:
    text = line.strip()
    if text.startswith("#"):
        text = text[1:].strip()
    if "," in text:
        return [c.strip() for c in text.split(",")], ","
    return text.split(), None


def read_header(path: Path) -> tuple[list[str], str | None]:
    """Column names and delimiter (None: whitespace) of a timeseries CSV."""
    with path.open("r", encoding="utf-8") as f:
        return _split_header(f.readline())


@dataclass
class Timeseries:
    """Named columns of one flight; ``ts["x"]`` is a 1-D float array."""

    columns: dict[str, FloatArray]
    path: Path | None = None

    def __getitem__(self, name: str) -> FloatArray:
        return self.columns[name]

    def __contains__(self, name: object) -> bool:
        return name in self.columns

    def get(self, name: str) -> FloatArray | None:
        return self.columns.get(name)

    @property
    def t(self) -> FloatArray:
        return self.columns["t"]

    def __len__(self) -> int:
        return int(self.t.size)

    def window(self, t0: float, t1: float) -> NDArray[np.bool_]:
        """Boolean mask of the samples with t0 <= t <= t1."""
        t = self.t
        return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def load_timeseries(path: Path, columns: Iterable[str] | None = None) -> Timeseries:
    """Load ``path``; with ``columns``, only those that exist (plus ``t``) are parsed."""
    names, delim = read_header(path)
    if columns is None:
        wanted = list(range(len(names)))
    else:
        want = {"t", *columns}
        wanted = [i for i, n in enumerate(names) if n in want]
    data = np.loadtxt(path, delimiter=delim, skiprows=1, usecols=wanted, ndmin=2, dtype=np.float64)
    cols = {names[i]: np.ascontiguousarray(data[:, j]) for j, i in enumerate(wanted)}
    return Timeseries(cols, path)


def load_metrics(path: Path) -> dict[str, Any]:
    """metrics.json as a dict, {} when the file is missing."""
    if not path.is_file():
        return {}
    with path.open("r", encoding="utf-8") as f:
        loaded = json.load(f)
    return loaded if isinstance(loaded, dict) else {}


@dataclass
class Run:
    """One controller's flight of one case."""

    controller: str
    directory: Path
    series: Timeseries
    metrics: dict[str, Any] = field(default_factory=dict)

    @property
    def diverged(self) -> bool:
        return bool(self.metrics.get("diverged", False))

    @property
    def divergence_time(self) -> float | None:
        f = finite_or_none(self.metrics.get("divergence_time_s"))
        return f if f is not None and f >= 0 else None


#: Flights recorded in this process: flight folder (``<case_dir>/<controller>``) -> Run.
Recorded = Mapping[Path, Run]


def load_run(case_dir: Path, controller: str, columns: Iterable[str] | None = None,
             recorded: Recorded | None = None) -> Run:
    """The flight in ``case_dir/controller``: from ``recorded`` when it is there, else from its files."""
    d = case_dir / controller
    if recorded is not None and d in recorded:
        return recorded[d]
    return Run(controller, d, load_timeseries(d / TIMESERIES_NAME, columns), load_metrics(d / METRICS_NAME))


def has_run(case_dir: Path, controller: str, recorded: Recorded | None = None) -> bool:
    """Whether ``case_dir/controller`` holds a flight (recorded in memory or a timeseries file)."""
    d = case_dir / controller
    return (recorded is not None and d in recorded) or (d / TIMESERIES_NAME).is_file()


def controllers_in(case_dir: Path, order: Iterable[str] = (), recorded: Recorded | None = None) -> list[str]:
    """Controller sub-directories holding a flight, in ``order`` first, then by name."""
    found = {d.name for d in (recorded or {}) if d.parent == case_dir}
    if case_dir.is_dir():
        found |= {p.name for p in case_dir.iterdir() if (p / TIMESERIES_NAME).is_file()}
    present = sorted(found)
    ordered = [c for c in order if c in present]
    return ordered + [c for c in present if c not in ordered]


def nested_get(mapping: Mapping[str, Any], *keys: str) -> Any:
    """mapping[k0][k1]... or None when any level is missing."""
    cur: Any = mapping
    for k in keys:
        if not isinstance(cur, Mapping) or k not in cur:
            return None
        cur = cur[k]
    return cur
