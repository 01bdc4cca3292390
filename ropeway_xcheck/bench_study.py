"""``ropeway bench --study``: the studies engine's overhead per run.

A batch of short runs (the reference at 4 modes, 0.02 s of motion: about
20 ms each, so the engine's own cost shows) goes through the engine on a
local cluster, ``--repeat`` times after a warm-up batch, each batch into a
fresh row store. Per batch it takes the engine's own figure, (wall time of
the batch x worker threads - sum of the runs' wall times) / runs, and the
CPU time outside the runs, (CPU of this process, which holds the client and
the scheduler, and of the worker processes - the runs' CPU) / runs, which
other load on the machine hardly moves. The medians are printed.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

#: The short run of the benchmark (dotted scenario keys).
SHORT = {"galerkin.modes": 4, "simulation.duration": 0.02}
#: Runs per batch and worker processes.
RUNS, WORKERS = 300, 2


def _cpu(processes: list[Any]) -> float:
    """User + system CPU time of the processes, s."""
    return sum(sum(p.cpu_times()[:2]) for p in processes)


def _batch(engine: Any, runs: list[Any], folder: Path, processes: list[Any]) -> tuple[float, float, int]:
    """One batch into a fresh store: (wall overhead per run, CPU outside the runs per run) in s, tasks."""
    from studies.store import RowStore

    s = engine.stats
    engine.store = RowStore(folder)
    before = (s.wall_s, s.task_s, s.task_cpu_s, s.tasks, _cpu(processes))
    engine.rows(runs)
    wall, task, task_cpu, tasks, cpu = (
        b - a for a, b in zip(before, (s.wall_s, s.task_s, s.task_cpu_s, s.tasks, _cpu(processes)))
    )
    return (wall * s.workers - task) / len(runs), (cpu - task_cpu) / len(runs), int(tasks)


def study_overhead(repeat: int, runs: int = RUNS, workers: int = WORKERS) -> None:
    """Print the engine's start-up and its median overhead per run over ``repeat`` batches of ``runs`` runs."""
    import psutil

    from ropeway_spec.scenario import load_scenario
    from studies.design import Run
    from studies.engine import Engine
    from studies.store import RowStore

    base = load_scenario("reference").with_values(**SHORT)
    batch = [
        Run(i, (("cabin.speed", v),), "galerkin", base.with_values(**{"cabin.speed": v}))
        for i, v in enumerate(5.0 + 1e-3 * k for k in range(runs))
    ]
    with tempfile.TemporaryDirectory() as tmp, Engine(RowStore(Path(tmp) / "warm"), workers=workers) as engine:
        start = time.perf_counter()
        engine.rows(batch[:workers])  # starts the cluster and warms the workers
        processes = [psutil.Process(), *(psutil.Process(p) for p in engine.client.run(os.getpid).values())]
        startup = time.perf_counter() - start
        figures = [_batch(engine, batch, Path(tmp) / f"batch{k}", processes) for k in range(repeat + 1)][1:]
    wall, cpu = (statistics.median(f[i] for f in figures) for i in range(2))
    print(
        f"study engine, {runs} runs of {SHORT['simulation.duration']} s at {SHORT['galerkin.modes']} modes, "
        f"{workers} workers: start-up {startup:.1f} s, {figures[-1][2]} tasks a batch; overhead per run "
        f"{wall * 1e3:.2f} ms (wall x workers - run times), CPU outside the runs {cpu * 1e3:.2f} ms "
        f"(medians of {repeat})",
        flush=True,
    )
