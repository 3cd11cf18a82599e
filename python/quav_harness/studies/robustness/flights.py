"""Flying the study: chunks of (sample, controller) pairs on the batch simulator, on local threads or a
Dask cluster (:mod:`quav_harness.common.cluster`); Ctrl-C keeps the finished flights."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from quav_harness.common.cli_args import Interrupted
from quav_harness.common.cluster import Executor, map_items
from quav_harness.scenario.sim_config import to_sim_config
from .draws import Sample, settings_samples
from .outcome import FlightRecord, classify_summary
from .scenarios import draw_scenario, sample_config, sample_scenario
from .settings import StudySettings


ProgressFn = Callable[[FlightRecord, int, int], None]


#: One unit of work: the study settings and (sample index, controller) pairs. Only these
#: small values travel to a worker, which redraws the samples from (seed, index).
Chunk = tuple[StudySettings, tuple[tuple[int, str], ...]]


def fly_chunk(chunk: Chunk) -> list[FlightRecord]:
    """Fly a chunk with the batch simulator (summaries only, one C++ thread) and classify."""
    import quavctl

    settings, pairs = chunk
    samples = settings_samples(settings, sorted({k for k, _ in pairs}))
    scenarios = {k: sample_scenario(s, settings) for k, s in samples.items()}  # one per sample, not per controller
    configs = [to_sim_config(scenarios[k], c) for k, c in pairs]
    t0 = time.perf_counter()
    summ = quavctl.simulate_batch(configs, threads=1, summary=quavctl.SummaryParams(settle_s=settings.settle_s))
    per = (time.perf_counter() - t0) / len(pairs)
    return [classify_summary(summ, i, samples[k], c, settings, per) for i, (k, c) in enumerate(pairs)]


def fly_draws(overlay: Mapping[str, Any], samples: Sequence[Sample], settings: StudySettings,
              controller: str = "asmc-arsmc", threads: int = 1) -> list[FlightRecord]:
    """Fly ``samples`` by one controller with ``overlay`` laid over each (:func:`~quav_harness.studies.robustness.scenarios.draw_scenario`),
    classified as the study classifies them: the Monte Carlo term of ``quav-harness tune``
    (common random numbers: the caller passes the same draws for every trial)."""
    import quavctl

    configs = [to_sim_config(draw_scenario(s, settings, overlay), controller) for s in samples]
    summ = quavctl.simulate_batch(configs, threads=max(1, min(threads, len(configs))),
                                  summary=quavctl.SummaryParams(settle_s=settings.settle_s))
    return [classify_summary(summ, i, s, controller, settings) for i, s in enumerate(samples)]


def chunks_of(settings: StudySettings, size: int) -> list[Chunk]:
    """Every (sample, controller) pair in (sample, controller) order, in chunks of ``size`` pairs."""
    pairs = [(k, c) for k in range(settings.samples) for c in settings.controllers]
    return [(settings, tuple(pairs[i:i + size])) for i in range(0, len(pairs), max(1, size))]


def run_study(settings: StudySettings, jobs: int | None = None, progress: ProgressFn | None = None,
              executor: Executor | None = None, chunk: int = 4) -> list[FlightRecord]:
    """Fly every (sample, controller) pair; records in (sample, controller) order.

    Chunks of ``chunk`` flights run on ``executor`` (default: ``jobs`` local threads,
    :mod:`quav_harness.common.cluster`); the records do not depend on the executor, the
    chunk size or the order the chunks finish in. Ctrl-C raises
    :class:`~quav_harness.common.cli_args.Interrupted` whose ``partial`` is the records
    of the chunks finished by then (in the same order).
    """
    for c in settings.controllers[:1]:
        sample_config(settings_samples(settings, [0])[0], c, settings)  # fail early on a bad setting
    ex = executor or Executor(jobs or os.cpu_count() or 1)
    chunks = chunks_of(settings, chunk)
    results: list[list[FlightRecord] | None] = [None] * len(chunks)
    total = settings.samples * len(settings.controllers)
    n_done = 0

    def got(i: int, recs: list[FlightRecord]) -> None:
        nonlocal n_done
        results[i] = recs
        for rec in recs:
            n_done += 1
            if progress is not None:
                progress(rec, n_done, total)

    try:
        map_items(ex, fly_chunk, chunks, got)
    except KeyboardInterrupt:
        done = [r for recs in results if recs is not None for r in recs]
        raise Interrupted(done, f"{len(done)} of {total} flights finished") from None
    out = [r for recs in results if recs is not None for r in recs]
    if len(out) != total:  # pragma: no cover - map_items yields every item or raises
        raise RuntimeError(f"robustness: {len(out)} of {total} flights came back")
    return out
