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
    """The outcomes as Dask yields them (errored futures come as (type, exception, traceback) tuples)."""
    import dask
    from distributed import Client, LocalCluster, as_completed

    engine, chunk = Engine(RowStore(tmp_path / "rows")), [SimpleNamespace(key="k")]
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                outcomes = {}
                for name, function in (("raises", _raises), ("ok", lambda: [{"status": "ok"}]), ("dies", _dies)):
                    future = client.submit(function, pure=False)  # one at a time: the death kills what is queued
                    (done, result), *_ = as_completed([future], with_results=True, raise_errors=False)
                    outcomes[name] = task_outcome(done, result)
                cancelled = client.submit(time.sleep, 30, pure=False)
                cancelled.cancel()
                assert task_outcome(cancelled, None) is None
    assert type(outcomes["dies"]).__name__ == "KilledWorker"
    assert engine._results(chunk, outcomes["dies"])[0]["message"].startswith("the worker running it died")
    row = engine._results(chunk, outcomes["raises"])[0]
    assert row["status"] == "failed" and "ValueError: a model bug" in row["message"]
    assert engine._results(chunk, outcomes["ok"]) == [{"status": "ok"}]
    with pytest.raises(ClusterError, match="the cluster lost run k"):
        engine._results(chunk, None)
