"""Fly scenarios and write their results.

For each (scenario, attitude law) pair, :func:`run_flight` runs
``quavctl.simulate`` and writes into its folder

- ``timeseries.csv``: a header row, then one row per recorded sample (1 ms
  grid): every simulator column, then the derived errors of
  :data:`quav_harness.flight.metrics.ERROR_COLUMNS`; ``%.9g``, written in C++ (``quavctl.write_csv``);
- ``metrics.json``: :func:`quav_harness.flight.metrics.compute_metrics` plus the run's
  settings (case, controller, scenario, variant, printed forms, dt, ...).

:func:`run_flights` flies several in parallel threads (``simulate`` releases
the GIL) with at most ``os.cpu_count()`` workers. Configurations are built and
validated before any flight starts, so a bad scenario fails before work begins.
A diverging flight is not an error: it stops at the divergence limits and its
metrics say ``diverged: true`` and when.

A flight's ``plant`` (default None: quavctl's own simulator) may be an adapter with
``configure(scenario, controller)``, ``simulate(config)`` (a result with the
attributes of ``quavctl.SimResult`` and ``extra_metrics``) and ``describe()``, e.g.
:class:`quav_harness.flight.rotorpy_plant.RotorPyPlant`; the files written are the same.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quav_harness.common.jsonio import write_json
from quav_harness.flight import metrics as _metrics
from quav_harness.flight.series import Run, Timeseries
from quav_harness.scenario.schema import Scenario, scenario_to_dict
from quav_harness.scenario.sim_config import printed_forms_used, to_sim_config

__all__ = [
    "Flight",
    "FlightOutcome",
    "plan_flights",
    "run_flight",
    "run_flights",
    "write_timeseries",
    "write_json",
    "default_workers",
    "recorded_runs",
]


@dataclass(frozen=True)
class Flight:
    """One flight: a scenario, one attitude law, and the folder its files go to."""

    scenario: Scenario
    controller: str
    out_dir: Path
    label: str
    case: int = 0
    plant: Any = None  # None: quavctl.simulate; else a plant adapter (module doc)


@dataclass
class FlightOutcome:
    flight: Flight
    metrics: dict[str, Any]
    timeseries_path: Path | None  #: None when the flight was run with ``timeseries=False``
    metrics_path: Path
    wall_time_s: float
    total_time_s: float
    diverged: bool
    divergence_time: float | None
    divergence_reason: str
    extra: dict[str, Any] = field(default_factory=dict)
    #: the recording in memory (every simulator column and the derived errors) with ``metrics``:
    #: what the figures and the report read in the same run (timeseries.csv is for users)
    run: Run | None = None


def default_workers(n_flights: int) -> int:
    """Threads for n flights: at most os.cpu_count(), at least 1."""
    return max(1, min(n_flights, os.cpu_count() or 1))


def plan_flights(sc: Scenario, folder: Path, case: int | None = None, label_prefix: str | None = None,
                 plant: Any = None) -> list[Flight]:
    """The flights of a scenario: one per controller, in ``folder/<controller>``."""
    prefix = label_prefix if label_prefix is not None else folder.name
    c = sc.case if case is None else case
    return [Flight(sc, ctl, folder / ctl, f"{prefix}/{ctl}", c, plant) for ctl in sc.controllers]


def _configure(flight: Flight) -> Any:
    """The validated configuration of a flight on its plant."""
    if flight.plant is None:
        return to_sim_config(flight.scenario, flight.controller)
    return flight.plant.configure(flight.scenario, flight.controller)


def write_timeseries(path: Path, columns: Sequence[str], data: np.ndarray) -> None:
    """A header row of column names, then the rows, comma separated, %.9g: the bytes of
    ``numpy.savetxt`` (tests/python/test_cli.py compares), written by ``quavctl.write_csv`` in
    C++ without the GIL (savetxt formats in Python: about 1 s a flight, holding the GIL)."""
    import quavctl

    arr = np.asarray(data, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != len(columns):
        raise ValueError(f"data of shape {arr.shape} does not match {len(columns)} columns")
    path.parent.mkdir(parents=True, exist_ok=True)
    quavctl.write_csv(str(path), list(columns), arr)


def _run_configured(flight: Flight, cfg: Any, timeseries: bool = True) -> FlightOutcome:
    import quavctl

    sc = flight.scenario
    t0 = time.perf_counter()
    res = quavctl.simulate(cfg) if flight.plant is None else flight.plant.simulate(cfg)
    wall = time.perf_counter() - t0

    columns = list(res.columns)
    data = np.asarray(res.data, dtype=float)
    if data.ndim != 2:
        data = data.reshape(-1, len(columns))
    cols = {name: data[:, i] for i, name in enumerate(columns)}
    errs = _metrics.derived_errors(cols)
    all_cols = columns + list(_metrics.ERROR_COLUMNS)
    table = np.column_stack([data] + [errs[k] for k in _metrics.ERROR_COLUMNS]) if data.size else np.empty(
        (0, len(all_cols)))

    diverged = bool(res.diverged)
    dtime = res.divergence_time if diverged else None
    reason = str(res.divergence_reason) if diverged else ""
    m = _metrics.compute_metrics({**cols, **errs}, duration=sc.sim.duration, diverged=diverged,
                                 divergence_time=dtime)
    d = sc.disturbance
    meta: dict[str, Any] = {
        "case": flight.case,
        "controller": flight.controller,
        "scenario": sc.name,
        "scenario_source": sc.source,
        "variant": sc.controller.variant,
        "printed_forms": printed_forms_used(sc),
        "dt": sc.sim.dt,
        "control_every": sc.sim.control_every,
        "record_interval_s": sc.sim.record_interval,
        "duration_s": sc.sim.duration,
        "mass_profile": (sc.mass.preset if sc.mass.preset is not None
                         else {"points": [list(p) for p in sc.mass.points]} if sc.mass.points is not None
                         else "constant"),
        "disturbance": ({"kind": d.kind, "scale": d.scale, "seed": d.seed, "band": list(d.band),
                         "rms": list(d.rms), "n_sines": d.n_sines} if d.kind == "random"
                        else {"kind": d.kind, "scale": d.scale}),
        "divergence_reason": reason,
        "fault_steps": int(res.fault_steps),
        "flags_seen": int(res.flags_seen),
        "plant": sc.plant.model,
        "rotor_clip_pct": 100.0 * int(res.rotor_clip_steps) / max(int(res.plant_steps), 1),
        "wall_time_s": wall,
        "quavctl_version": str(getattr(quavctl, "__version__", "")),
    }
    if flight.plant is not None:
        meta.update(flight.plant.describe())
        meta.update(getattr(res, "extra_metrics", {}))
    metrics_doc = {**meta, **m}

    flight.out_dir.mkdir(parents=True, exist_ok=True)
    ts_path: Path | None = None
    if timeseries:
        ts_path = flight.out_dir / "timeseries.csv"
        write_timeseries(ts_path, all_cols, table)
    total = time.perf_counter() - t0
    metrics_doc["total_time_s"] = total
    m_path = flight.out_dir / "metrics.json"
    write_json(m_path, metrics_doc)
    run = Run(flight.controller, flight.out_dir, Timeseries({**cols, **errs}, ts_path), metrics_doc)
    return FlightOutcome(flight, metrics_doc, ts_path, m_path, wall, total, diverged, dtime, reason, run=run)


def recorded_runs(outcomes: Sequence[FlightOutcome]) -> dict[Path, Run]:
    """The outcomes' recordings by flight folder, for the figures and the report (one data path)."""
    return {o.flight.out_dir: o.run for o in outcomes if o.run is not None}


def run_flight(flight: Flight, timeseries: bool = True) -> FlightOutcome:
    """Validate, fly and write one flight (raises ScenarioError on a bad scenario); ``timeseries``:
    write timeseries.csv (about 30 MB for a 30 s flight) beside metrics.json."""
    return _run_configured(flight, _configure(flight), timeseries)


def _import_control() -> None:
    """Import python-control (used for the yaw rise time); it takes seconds (scipy.signal)."""
    try:
        import control  # noqa: F401
    except ImportError:  # reported by the metrics when they need it
        pass


ProgressFn = Callable[[FlightOutcome, int, int], None]
HeartbeatFn = Callable[[list[str], float], None]


def run_flights(
    flights: Sequence[Flight],
    jobs: int | None = None,
    progress: ProgressFn | None = None,
    heartbeat: HeartbeatFn | None = None,
    heartbeat_s: float = 10.0,
    timeseries: bool = True,
) -> list[FlightOutcome]:
    """Fly in parallel threads; returns the outcomes in the order of ``flights``.

    Every configuration is built (and validated) first, so a bad scenario raises
    :class:`~quav_harness.scenario.schema.ScenarioError` before any flight starts.
    ``progress(outcome, n_done, n_total)`` is called as each flight finishes;
    ``heartbeat(running_labels, elapsed_s)`` every ``heartbeat_s`` seconds while
    flights are still running. ``timeseries=False``: no timeseries.csv (metrics.json, the
    figures and the report need only the recording in memory).
    """
    configs = [_configure(f) for f in flights]
    if not flights:
        return []
    workers = default_workers(len(flights)) if jobs is None else max(1, min(int(jobs), len(flights)))
    max_workers = os.cpu_count() or 1
    workers = min(workers, max_workers)
    for f in flights:
        f.out_dir.mkdir(parents=True, exist_ok=True)
    # the effective scenario (after command-line overrides), once per scenario folder
    by_dir = {f.out_dir.parent: f.scenario for f in flights}
    for sc_dir, sc in by_dir.items():
        write_json(sc_dir / "scenario.json", scenario_to_dict(sc))
    results: list[FlightOutcome | None] = [None] * len(flights)
    # python-control's import (seconds) overlaps the first flights, which release the GIL
    threading.Thread(target=_import_control, name="import-control", daemon=True).start()
    t_start = time.perf_counter()
    last_beat = t_start
    with cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="flight") as pool:
        futs = {pool.submit(_run_configured, f, c, timeseries): i for i, (f, c) in enumerate(zip(flights, configs))}
        pending = set(futs)
        done_count = 0
        while pending:
            done, pending = cf.wait(pending, timeout=min(1.0, heartbeat_s), return_when=cf.FIRST_COMPLETED)
            for fut in done:
                i = futs[fut]
                outcome = fut.result()
                results[i] = outcome
                done_count += 1
                if progress is not None:
                    progress(outcome, done_count, len(flights))
            now = time.perf_counter()
            if pending and heartbeat is not None and now - last_beat >= heartbeat_s:
                last_beat = now
                running = sorted(flights[futs[f]].label for f in pending)
                heartbeat(running, now - t_start)
    return [r for r in results if r is not None]
