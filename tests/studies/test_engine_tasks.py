"""How the engine groups runs into Dask tasks (no cluster needed)."""

from __future__ import annotations

from types import SimpleNamespace

from studies.engine import TASK_RUNS, TASK_S, Engine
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
