"""Studies on a Dask LocalCluster of 2 worker processes (the ``dask`` extra).

- the same seed gives the same robustness records and tables with local threads and on Dask;
- a 6-trial tune study on Dask writes the outputs of a local one, and the same seed and
  --batch give the same trials on both;
- killing a worker in the middle of a robustness run loses no flight.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
from pathlib import Path
from typing import Any

import pytest

distributed = pytest.importorskip("distributed")
q = pytest.importorskip("quavctl")
if not hasattr(q, "simulate_batch"):  # pragma: no cover
    pytest.skip("the quavctl extension is not built", allow_module_level=True)

from quav_harness import cli  # noqa: E402
from quav_harness.studies import robustness  # noqa: E402
from quav_harness.common.cluster import ClusterError, Executor, open_executor  # noqa: E402


@pytest.fixture(scope="module")
def cluster() -> Any:
    lc = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = distributed.Client(lc)
    yield lc, client
    client.close()
    lc.close()


def _plain(records: list[robustness.FlightRecord]) -> list[dict[str, Any]]:
    return [{**dataclasses.asdict(r), "wall_s": 0.0} for r in records]


SETTINGS = robustness.StudySettings(samples=4, seed=11, duration=6.0)


@pytest.fixture(scope="module")
def threaded() -> list[robustness.FlightRecord]:
    return robustness.run_study(SETTINGS, jobs=2, chunk=3)


def test_same_seed_same_robustness_table_with_threads_and_dask(cluster: Any, threaded: Any, tmp_path: Path) -> None:
    _, client = cluster
    ex = Executor(2, client, "test cluster")
    seen: list[int] = []
    on_dask = robustness.run_study(SETTINGS, executor=ex, chunk=2, progress=lambda r, n, t: seen.append(n))
    assert seen == list(range(1, SETTINGS.samples * len(SETTINGS.controllers) + 1))  # one call per flight, on the client
    assert _plain(on_dask) == _plain(threaded)
    assert robustness.summarize(on_dask) == robustness.summarize(threaded)
    a = robustness.write_outputs(threaded, SETTINGS, tmp_path / "a", 1.0, figures=False)
    b = robustness.write_outputs(on_dask, SETTINGS, tmp_path / "b", 1.0, figures=False)
    assert a["summary_md"].read_text() == b["summary_md"].read_text()
    assert a["summary_csv"].read_text() == b["summary_csv"].read_text()


def test_robustness_command_line_on_a_scheduler_address(cluster: Any, threaded: Any, tmp_path: Path) -> None:
    lc, _ = cluster
    rc = cli.main(["robustness", "--out", str(tmp_path), "--samples", "4", "--duration", "6", "--seed", "11",
                   "--scheduler", lc.scheduler_address, "--no-figures", "--quiet"])
    assert rc == 0
    rows = list(csv.DictReader((tmp_path / "robustness" / "flights.csv").open()))
    assert [(int(r["sample"]), r["controller"], r["outcome"]) for r in rows] == \
           [(r.sample.index, r.controller, r.outcome) for r in threaded]


def test_tune_on_dask_writes_the_outputs_of_a_local_study(cluster: Any, tmp_path: Path) -> None:
    lc, _ = cluster
    common = ["tune", "case1", "--trials", "6", "--batch", "3", "--duration", "6", "--dt", "5e-4", "--seed", "3",
              "--quiet"]
    assert cli.main([*common, "--out", str(tmp_path / "local"), "--jobs", "2"]) == 0
    assert cli.main([*common, "--out", str(tmp_path / "dask"), "--scheduler", lc.scheduler_address]) == 0
    names = ("best.toml", "best.md", "trials.csv", "summary.json", "pareto.png", "study.db")
    for d in ("local", "dask"):
        for n in names:
            assert (tmp_path / d / n).is_file(), (d, n)
    rows = {d: list(csv.DictReader((tmp_path / d / "trials.csv").open())) for d in ("local", "dask")}
    assert len(rows["dask"]) == 6 and {r["state"] for r in rows["dask"]} <= {"COMPLETE", "PRUNED"}

    def key(r: dict[str, str]) -> dict[str, str]:
        return {k: v for k, v in r.items() if k != "duration_s"}

    # the same seed and rounds give the same study whatever ran it
    assert [key(r) for r in rows["dask"]] == [key(r) for r in rows["local"]]
    s = {d: json.loads((tmp_path / d / "summary.json").read_text()) for d in ("local", "dask")}
    assert s["dask"]["n_trials"] == 6 and s["dask"]["best"] == s["local"]["best"]
    assert (tmp_path / "dask" / "best.toml").read_text().split("Command:")[0] == \
           (tmp_path / "local" / "best.toml").read_text().split("Command:")[0]


def test_an_unreachable_scheduler_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch) -> None:
    # open_executor gives a remote scheduler 20 s to answer (Client(..., timeout="20s")) and the
    # Client retries a refused connection until then; the port here refuses at once, so the same
    # Client with a 2 s timeout reaches the same error 18 s sooner. The 20 s is still checked.
    real_client = distributed.Client
    asked: list[Any] = []

    def client_with_a_short_timeout(address: Any, *args: Any, timeout: Any = None, **kwargs: Any) -> Any:
        asked.append(timeout)
        return real_client(address, *args, timeout="2s", **kwargs)

    monkeypatch.setattr(distributed, "Client", client_with_a_short_timeout)
    with pytest.raises(ClusterError, match="cannot reach the Dask scheduler 'tcp://127.0.0.1:9'"):
        with open_executor("tcp://127.0.0.1:9"):
            pass
    assert asked == ["20s"]


def test_killing_a_worker_mid_run_loses_no_flight(cluster: Any) -> None:
    _, client = cluster
    settings = robustness.StudySettings(samples=6, seed=4, duration=6.0, controllers=("asmc-arsmc", "asmc-smc"))
    want = robustness.run_study(settings, jobs=2, chunk=1)
    ex = Executor(2, client, "test cluster")
    killed: list[int] = []

    def progress(rec: Any, n: int, total: int) -> None:
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        if busy:
            pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    got = robustness.run_study(settings, executor=ex, chunk=1, progress=progress)
    assert killed, "no worker was busy to kill"
    assert len(got) == 12
    assert _plain(got) == _plain(want)
