"""Where a study's work runs: local threads, or a Dask cluster (``--scheduler ADDRESS``).

One job: map a function over a list of small, picklable work items and hand each
result to a callback on the client as it arrives, in completion order, whatever the
executor. The caller orders the results (by item index), so a study's output does not
depend on where or in which order its items ran.

- ``scheduler=None``: a thread pool of ``jobs`` threads in this process (the
  simulator releases the GIL);
- ``scheduler="local"``: a ``dask.distributed.LocalCluster`` started for the run
  (``jobs`` single-threaded worker processes) and closed after it;
- any other text: the address of a running scheduler (``tcp://host:8786``).

On Dask every item is submitted as its own task with a key derived from its content
(``pure=True``): when a worker dies, the scheduler runs its lost tasks again on the
others, so every item still yields exactly one result. Dask is optional
(``pip install .[dask]``); asking for a scheduler without it is a one-line error, exit status 1.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from quav_harness.common.cli_args import MissingDependency

__all__ = ["ClusterError", "Executor", "open_executor", "map_items", "dask_available", "require_dask"]

Item = TypeVar("Item")
Result = TypeVar("Result")


class ClusterError(RuntimeError):
    """The scheduler cannot be reached (one line; bad input). Dask missing is
    :class:`~quav_harness.common.cli_args.MissingDependency`."""


def dask_available() -> bool:
    """Whether Dask (``distributed``) can be imported."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def require_dask(scheduler: str | None) -> None:
    """MissingDependency when ``--scheduler`` is given and Dask is not installed: a command
    calls it before any work (no study file made, no flight flown)."""
    if scheduler is not None and not dask_available():
        raise MissingDependency("--scheduler needs Dask (dask[distributed])", "'quavctl[dask]'")


class Executor:
    """Threads (``client is None``) or a Dask client; see :func:`open_executor`."""

    def __init__(self, jobs: int, client: Any = None, description: str = "") -> None:
        self.jobs = max(1, int(jobs))
        self.client = client
        self.description = description or f"{self.jobs} local threads"

    @property
    def is_dask(self) -> bool:
        return self.client is not None

    def workers(self) -> int:
        """Dask workers connected now (threads: 1)."""
        if self.client is None:
            return 1
        return len(self.client.scheduler_info().get("workers", {}))


@contextlib.contextmanager
def open_executor(scheduler: str | None, jobs: int | None = None) -> Iterator[Executor]:
    """The executor of ``--scheduler`` (module doc); closes what it started."""
    n = jobs or os.cpu_count() or 1
    if scheduler is None:
        yield Executor(n)
        return
    try:
        import distributed
    except ImportError:
        raise MissingDependency("--scheduler needs Dask (dask[distributed])", "'quavctl[dask]'") from None
    dd: Any = distributed  # untyped
    Client, LocalCluster = dd.Client, dd.LocalCluster
    if scheduler == "local":
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
        try:
            yield Executor(n, client, f"a LocalCluster of {n} worker processes")
        finally:
            client.close()
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout="20s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"cannot reach the Dask scheduler {scheduler!r}: {exc}") from None
    try:
        nw = len(client.scheduler_info().get("workers", {}))
        yield Executor(max(1, nw), client, f"the Dask scheduler {scheduler} ({nw} workers now)")
    finally:
        client.close()


def map_items(ex: Executor, fn: Callable[[Item], Result], items: Sequence[Item],
              on_result: Callable[[int, Result], None]) -> None:
    """``on_result(i, fn(items[i]))`` for every item, as results arrive (on the calling thread).

    The first exception raised by ``fn`` is re-raised here (after cancelling the rest).
    """
    if not items:
        return
    if ex.client is None:
        with cf.ThreadPoolExecutor(max_workers=min(ex.jobs, len(items)), thread_name_prefix="study") as pool:
            futs = {pool.submit(fn, it): i for i, it in enumerate(items)}
            try:
                for fut in cf.as_completed(futs):
                    on_result(futs[fut], fut.result())
            except BaseException:
                for f in futs:
                    f.cancel()
                raise
        return
    import distributed

    as_completed: Any = getattr(distributed, "as_completed")
    futures = ex.client.map(fn, list(items), pure=True)
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures):
            on_result(index[fut.key], fut.result())
    except BaseException:
        ex.client.cancel(futures)
        raise
