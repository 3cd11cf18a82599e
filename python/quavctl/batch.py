"""Many flights in one call: :func:`simulate_batch` (a C++ thread pool, the GIL released once).

Three kinds of result, chosen by the keywords:

- ``simulate_batch(configs)``: a list of :class:`~quavctl.SimResult`, flight ``i`` bit
  for bit ``simulate(configs[i])``;
- ``simulate_batch(configs, columns=[...])``: a dict with ``data`` (n, max_rows, k)
  of the selected columns (rows past a flight's end are NaN), ``rows`` (n,),
  ``columns`` and the per-flight meta data below;
- ``simulate_batch(configs, summary=True)`` or ``summary=SummaryParams(...)``: a dict
  of per-flight metrics (arrays of shape (n,) or (n, k)) reduced while each flight
  runs, with no recording kept: memory stays flat with the batch size and with the
  flight length. The fields and their definitions: ``quavctl/sim/flight_summary.hpp``;
  a maximum over no row is ``-inf`` (the ``rows_*`` counts tell which).

Meta data (every dict): ``diverged`` (bool), ``divergence_time`` (NaN when not
diverged), ``divergence_reason`` (str), ``fault_steps``, ``flags_seen``.

Every configuration is validated first; a bad one raises
:class:`~quavctl.ParamError` naming ``configs[i].<field>`` (every issue of every
configuration), before any flight starts. ``threads=0`` uses every core. Results do
not depend on the number of threads.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, overload

from quavctl._core import SimConfig, SimResult, SummaryParams, _simulate_batch

__all__ = ["simulate_batch", "SUMMARY_NONE"]

#: The value of a summary maximum over no row.
SUMMARY_NONE = float("-inf")


@overload
def simulate_batch(configs: Sequence[SimConfig], threads: int = 0, *, columns: None = None,
                   summary: Literal[False] | None = None) -> list[SimResult]: ...


@overload
def simulate_batch(configs: Sequence[SimConfig], threads: int = 0, *, columns: Sequence[str],
                   summary: Literal[False] | None = None) -> dict[str, Any]: ...


@overload
def simulate_batch(configs: Sequence[SimConfig], threads: int = 0, *, columns: None = None,
                   summary: Literal[True] | SummaryParams) -> dict[str, Any]: ...


def simulate_batch(configs: Sequence[SimConfig], threads: int = 0, *, columns: Sequence[str] | None = None,
                   summary: bool | SummaryParams | None = None) -> list[SimResult] | dict[str, Any]:
    """Fly every configuration on ``threads`` C++ threads (0: every core); see the module doc."""
    if isinstance(threads, bool) or not isinstance(threads, int):
        raise TypeError(f"threads must be an int, got {type(threads).__name__}")
    cols = None if columns is None else [str(c) for c in columns]
    result: Any = _simulate_batch(list(configs), threads, cols, summary)
    return result  # type: ignore[no-any-return]
