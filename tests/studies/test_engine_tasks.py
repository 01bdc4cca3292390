"""How the engine groups runs into Dask tasks, and what it makes of a task's outcome."""

from __future__ import annotations

import os
import time
from types import SimpleNamespace

import pytest

from studies.engine import TASK_RUNS, TASK_S, ClusterError, Engine, task_outcome
from studies.store import RowStore


def _runs(model: str, cost: float, count: int) -> list[SimpleNamespace]:
    return [SimpleNamespace(model=model, cost=cost) for _ in range(count)]


def test_short_runs_share_a_task_long_ones_and_unknown_models_go_alone(tmp_path):
    engine = Engine(RowStore(tmp_path / "rows"))
    engine.seconds = {"galerkin": [0.1]}  # s per cost unit of the finished galerkin runs
    quarter = TASK_S / 4 / 0.1  # the cost of a run expected to last TASK_S / 4
    waiting = [*_runs("galerkin", 100.0, 1), *_runs("mbs", 1.0, 2), *_runs("galerkin", quarter, 9)]
    waiting += _runs("galerkin", 1e-6, TASK_RUNS + 1)
    sizes = []
    while waiting:
        chunk = engine.next_chunk(waiting)
        assert len({r.model for r in chunk}) == 1
        sizes.append(len(chunk))
    # the long run alone, mbs (no run time known yet) run by run, four quarter runs a task, then the ninth
    # quarter run with the tiny ones up to TASK_RUNS a task, and the two left over
    assert sizes == [1, 1, 1, 4, 4, TASK_RUNS, 2]


def _dies() -> list:
    os._exit(3)  # the worker process dies, as when its memory passes the limit


def _raises() -> list:
    raise ValueError("a model bug outside the row's own handling")


def test_a_task_whose_worker_dies_is_a_failed_row_and_a_cancelled_one_a_lost_cluster(tmp_path):
    """The outcomes of tasks as Dask yields them."""
    import dask
    from distributed import Client, LocalCluster, as_completed

    engine, chunk = Engine(RowStore(tmp_path / "rows")), [SimpleNamespace(key="k")]
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                outcomes = {}
                for name, function in (("raises", _raises), ("ok", lambda: [{"status": "ok"}]), ("dies", _dies)):
                    future = client.submit(function, pure=False)  # one at a time: the death kills what is queued
                    (done,) = as_completed([future])
                    outcomes[name] = task_outcome(done)
                cancelled = client.submit(time.sleep, 30, pure=False)
                cancelled.cancel()
                assert task_outcome(cancelled) is None
    assert type(outcomes["dies"]).__name__ == "KilledWorker"
    assert engine._results(chunk, outcomes["dies"])[0]["message"].startswith("the worker running it died")
    row = engine._results(chunk, outcomes["raises"])[0]
    assert row["status"] == "failed" and "ValueError: a model bug" in row["message"]
    assert engine._results(chunk, outcomes["ok"]) == [{"status": "ok"}]
    with pytest.raises(ClusterError, match="the cluster lost run k"):
        engine._results(chunk, None)


def test_a_result_lost_on_its_way_is_a_lost_cluster_not_a_hang(tmp_path, monkeypatch):
    """The scheduler dies while a finished task's rows are fetched (CI saw a study wait forever for them)."""
    import threading

    from distributed import Client, LocalCluster
    from distributed.client import Client as DaskClient
    from distributed.comm.core import CommClosedError
    from tqdm import tqdm

    async def lost(self, direct, local_worker):
        raise CommClosedError("in <TCP (closed) ConnectionPool.gather>: Stream is closed")

    monkeypatch.setattr("studies.task.run_rows", lambda items, measured: [{"status": "ok"} for _ in items])
    runs = [SimpleNamespace(key=f"k{i}", model="galerkin", scenario=None, cost=1.0, index=i) for i in range(2)]
    raised: list[BaseException] = []
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster, set_as_default=False) as client:
            engine = Engine(RowStore(tmp_path / "rows"))
            engine.client, engine.stats.workers, engine.bar = client, 1, tqdm(disable=True)
            monkeypatch.setattr(DaskClient, "_gather_remote", lost)

            def compute() -> None:
                try:
                    engine._compute(runs, None, None)
                except BaseException as exc:  # noqa: BLE001  (handed to the test's thread)
                    raised.append(exc)

            worker = threading.Thread(target=compute, daemon=True)
            worker.start()
            worker.join(60)
            monkeypatch.undo()
    assert not worker.is_alive(), "the engine still waits for a result that cannot come"
    assert len(raised) == 1 and isinstance(raised[0], ClusterError), raised


def test_a_cluster_lost_while_the_workers_warm_up_is_a_lost_cluster(tmp_path):
    from distributed.comm.core import CommClosedError

    def closed(*args, **kwargs):
        raise CommClosedError("in <TCP (closed) ConnectionPool.broadcast>: Stream is closed")

    engine = Engine(RowStore(tmp_path / "rows"))
    engine.client = SimpleNamespace(run=closed)
    runs = [SimpleNamespace(key="k", model="galerkin", short=lambda: None)]
    with pytest.raises(ClusterError, match="went away while its workers loaded the models"):
        engine._warm(runs)
    assert engine._warmed == set()  # the next attempt warms them again
