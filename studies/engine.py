"""Running a study's runs on a Dask cluster, storing each row as it finishes.

Without an address a local cluster is started (one single-threaded worker
process per core, or ``workers``) and closed at the end; with
``tcp://HOST:PORT`` an existing cluster (``dask scheduler`` + ``dask worker``)
is used. Workers return rows (metrics only, see studies.task). The engine
raises :class:`ClusterError` when the cluster goes away (exit 1; the rows
stored so far stay) and :class:`ropeway_spec.errors.ScenarioError` for an
address it cannot use (exit 2, within CONNECT_TIMEOUT_S).
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import logging
import math
import os
import signal
import statistics
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ropeway_spec.errors import ScenarioError
from studies.design import Job
from studies.store import RowStore

#: Seconds to reach a scheduler and to see its first worker (bad input within 10 s).
CONNECT_TIMEOUT_S = 4.0
WORKER_WAIT_S = 4.0
#: Seconds of work a Dask task aims at: shorter runs go several to a task (a task costs the cluster about
#: 5-10 ms of CPU), longer ones alone. A row is stored when its task finishes, so a kill loses at most about
#: this much finished work per worker.
TASK_S = 1.0
#: Seconds to fetch a finished task's rows (a few kB) before the cluster counts as gone.
RESULT_TIMEOUT_S = 30.0
#: Most runs in one task.
TASK_RUNS = 64
#: Tasks kept submitted per worker thread (the estimate of a run's time is taken afresh for each task).
QUEUED = 3
#: Finished runs per model the run-time estimate is the median of.
RATE_RUNS = 50
#: Most memory of each local worker process, bytes (Dask pauses, then restarts a worker above it; a run that
#: kills its worker each time it is tried is a failed row). The size limits let a run estimate up to 2 GiB;
#: the multibody speed-response run at 2 m/s (34.5 s simulated) peaks at 1.9 GB resident in a plain process.
LOCAL_MEMORY_LIMIT = 4 * 2**30
#: Dask settings of the local cluster: no statistical profiler (it costs a run 40 % more CPU) and slower
#: housekeeping ticks (measured: a 64-mode run then costs 8 % more CPU on a worker than in a plain process);
#: two tasks queued per worker thread, so a worker never waits for the scheduler between runs.
#: An external cluster's workers take the same from DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED=False etc.
LOCAL_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.scheduler.worker-saturation": 2.0,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}


class ClusterError(RuntimeError):
    """The cluster went away or lost the study's work (exit 1; the stored rows stay)."""


@dataclass
class EngineStats:
    """What the engine measured: start-up, runs, wall and worker time, s."""

    startup_s: float = 0.0
    computed: int = 0
    reused: int = 0
    failed: int = 0
    wall_s: float = 0.0
    """Wall time from the first submission to the last row, summed over batches."""
    task_s: float = 0.0
    """Sum of the runs' wall times on the workers."""
    task_cpu_s: float = 0.0
    """Sum of the runs' CPU times on the workers."""
    tasks: int = 0
    """Dask tasks submitted (a task runs one or more runs)."""
    store_s: float = 0.0
    """Time spent storing rows and updating the progress bar in this process."""
    workers: int = 0
    cluster: dict[str, Any] = field(default_factory=dict)

    def overhead_per_run_s(self) -> float:
        """Engine overhead per computed run: wall x workers minus the worker time, over the runs."""
        if not self.computed or not self.workers:
            return math.nan
        return max(0.0, self.wall_s * self.workers - self.task_s) / self.computed

    def to_dict(self) -> dict[str, Any]:
        """For study.json."""
        return {
            "startup_s": self.startup_s,
            "runs_computed": self.computed,
            "runs_reused": self.reused,
            "runs_failed": self.failed,
            "wall_time_of_runs_s": self.wall_s,
            "sum_of_run_times_s": self.task_s,
            "sum_of_run_cpu_times_s": self.task_cpu_s,
            "tasks": self.tasks,
            "store_time_s": self.store_s,
            "overhead_per_run_s": self.overhead_per_run_s(),
            "workers": self.workers,
            **self.cluster,
        }


class Engine:
    """A Dask client with its progress bar and the study's row store.

    The cluster is reached (or started) when the first run is missing from the store: a study whose
    rows are all stored needs no cluster.
    """

    def __init__(
        self, store: RowStore, address: str | None = None, workers: int | None = None, label: str = "study runs"
    ):
        self.store = store
        self.address = address
        self.n_workers = workers or max(1, os.cpu_count() or 1)
        self.stats = EngineStats(cluster={"address": address or "local", "scheduler": None, "dashboard": None})
        self.label = label
        self.client: Any = None
        self.cluster: Any = None
        self.bar: tqdm | None = None
        self._warmed: set[str] = set()
        self.seconds: dict[str, list[float]] = {}
        """Per model: wall time over the cost of its last finished runs, s per cost unit."""

    def __enter__(self) -> Engine:
        self.bar = tqdm(total=0, desc=self.label, unit="run", disable=None, file=sys.stderr, dynamic_ncols=True)
        return self

    def _start(self) -> None:
        """Connect to the cluster at the address or start the local one; print the scheduler and dashboard."""
        start = time.perf_counter()
        _quiet_dask()
        self.client, self.cluster = _connect(self.address) if self.address else _local(self.n_workers)
        workers = self.client.scheduler_info().get("workers", {})
        self.stats.workers = sum(w.get("nthreads", 1) for w in workers.values())
        self.stats.cluster = {
            "address": self.address or "local",
            "scheduler": self.client.scheduler.address,
            "dashboard": _dashboard(self.client),
            "worker_threads": self.stats.workers,
        }
        self.stats.startup_s += time.perf_counter() - start
        tqdm.write(
            f"dask: scheduler {self.client.scheduler.address}, {self.stats.workers} worker thread(s); "
            f"dashboard: {self.stats.cluster['dashboard'] or 'none (install bokeh for it)'}",
            file=sys.stderr,
        )

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.client is None:
            return
        if not isinstance(exc[1], ClusterError):  # a lost cluster has no workers to ask
            self.stats.cluster["worker_memory_MiB"] = self.worker_memory()
        with contextlib.suppress(Exception):
            self.client.close(timeout=5)
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close(timeout=10)

    def worker_memory(self) -> dict[str, float]:
        """Resident memory of each worker process, MiB (empty when the cluster is gone)."""
        try:
            return {k: round(v / 2**20, 1) for k, v in self.client.run(_rss, wait=True).items()}
        except Exception:
            return {}

    def rows(
        self, runs: Sequence[Job], series_root: Path | None = None, measured: dict[str, Any] | None = None
    ) -> dict[str, dict[str, Any]]:
        """The row of every run: stored ones reused, the missing ones computed (and stored as they finish)."""
        unique = {r.key: r for r in runs}
        rows: dict[str, dict[str, Any]] = {}
        todo = []
        for key, run in unique.items():
            row = self.store.load(key)
            if row is None:
                todo.append(run)
            else:
                rows[key] = row
        self.stats.reused += len(rows)
        assert self.bar is not None
        self.bar.total += len(unique)
        self.bar.update(len(rows))
        if todo:
            if self.client is None:
                self._start()
            self._warm(todo)
            rows |= self._compute(sorted(todo, key=lambda r: r.cost, reverse=True), series_root, measured)
        return rows

    def _warm(self, todo: list[Job]) -> None:
        """Import the task and the models on every worker and load their compiled code once, by a short run of
        each new model (counted in the start-up, not in the runs)."""
        samples = {}
        for run in todo:
            if run.model not in self._warmed and run.model not in samples:
                samples[run.model] = run.short()
        if samples:
            start = time.perf_counter()
            try:
                self.client.run(_warm_worker, list(samples.items()), wait=True)
            except OSError as exc:  # the connection to the scheduler or a worker closed under it
                raise ClusterError(
                    f"the cluster went away while its workers loaded the models ({type(exc).__name__}); "
                    "run the same command again"
                ) from None
            self._warmed |= set(samples)
            self.stats.startup_s += time.perf_counter() - start

    def _compute(
        self, todo: list[Job], series_root: Path | None, measured: dict[str, Any] | None
    ) -> dict[str, dict[str, Any]]:
        """Submit the runs a few tasks ahead of the workers (alone until a model's run time is known, then
        grouped into tasks of about TASK_S), store every row as its task finishes."""
        from distributed import as_completed

        from studies.task import run_rows  # the models and metrics: imported once work is submitted

        start = time.perf_counter()
        waiting = list(todo)  # longest first
        tasks: dict[Any, list[Job]] = {}
        # Futures only, their results fetched here: as_completed's own fetch loses a task whose result is in
        # flight when the scheduler dies (its error is not passed on), and the loop would wait for it forever.
        finished = as_completed(loop=self.client.loop)

        def submit(chunk: list[Job]) -> None:
            items = [(r.model, r.scenario, _series(series_root, r)) for r in chunk]
            future = self.client.submit(run_rows, items, measured, key=_task_key(chunk), pure=False)
            tasks[future] = chunk
            finished.add(future)
            self.stats.tasks += 1

        rows: dict[str, dict[str, Any]] = {}
        try:
            self._top_up(waiting, submit, len(tasks))
            for batch in finished.batches():
                for future in batch:
                    chunk = tasks.pop(future)
                    outcome = task_outcome(future)
                    if isinstance(outcome, BaseException) and len(chunk) > 1:
                        for run in chunk:  # a lost worker: each run alone again, so only the culprit fails
                            submit([run])
                        continue
                    for run, row in zip(chunk, self._results(chunk, outcome)):
                        rows[run.key] = self._finish(run, row)
                self._top_up(waiting, submit, len(tasks))
        except ClusterError:
            raise  # nothing left to cancel: the scheduler is gone
        except BaseException:
            with contextlib.suppress(Exception):
                self.client.cancel(list(tasks))
            raise
        finally:
            self.stats.wall_s += time.perf_counter() - start
        return rows

    def _top_up(self, waiting: list[Job], submit: Any, queued: int) -> None:
        """Keep QUEUED tasks per worker submitted, taking the next runs off the front of ``waiting``."""
        while waiting and queued < QUEUED * max(1, self.stats.workers):
            submit(self.next_chunk(waiting))
            queued += 1

    def next_chunk(self, waiting: list[Job]) -> list[Job]:
        """The runs of the next task, taken off the front of ``waiting``: consecutive runs whose expected times
        add up to TASK_S (at most TASK_RUNS), or one run alone while its model's run time is unknown."""
        chunk: list[Job] = []
        total = 0.0
        while waiting and len(chunk) < TASK_RUNS and total < TASK_S:
            if waiting[0].model not in self.seconds:
                return chunk or [waiting.pop(0)]
            run = waiting.pop(0)
            chunk.append(run)
            total += self._estimate(run)
        return chunk

    def _estimate(self, run: Job) -> float:
        """Expected wall time of a run from the finished ones of its model (median s per cost unit), s."""
        return statistics.median(self.seconds[run.model]) * run.cost

    def _results(self, chunk: list[Job], outcome: list[dict[str, Any]] | BaseException | None) -> list[dict[str, Any]]:
        """The rows of a finished task (a task error, such as a worker that died running it, is a failed row;
        a cancelled task means a lost cluster)."""
        if outcome is None:
            raise ClusterError(
                f"the cluster lost run {chunk[0].key} (scheduler gone?); finished runs are kept, "
                "run the same command again to resume"
            )
        if isinstance(outcome, BaseException):
            return [{"status": "failed", "wall_time_s": 0.0, "message": _task_error(outcome)}]
        return outcome

    def _finish(self, run: Job, row: dict[str, Any]) -> dict[str, Any]:
        """Store a finished run's row, count it, learn its model's run time, move the progress bar."""
        t0 = time.perf_counter()
        stored = self.store.store(run, row)
        self.stats.computed += 1
        self.stats.task_s += row["wall_time_s"]
        self.stats.task_cpu_s += row.get("cpu_time_s", 0.0)
        if row["status"] != "ok":
            self.stats.failed += 1
        elif row["wall_time_s"] > 0:
            times = self.seconds.setdefault(run.model, [])
            times.append(row["wall_time_s"] / run.cost)
            del times[:-RATE_RUNS]
        assert self.bar is not None
        self.bar.set_postfix_str(f"failed {self.stats.failed}", refresh=False)
        self.bar.update(1)
        self.stats.store_s += time.perf_counter() - t0
        return stored


def task_outcome(future: Any, timeout: float = RESULT_TIMEOUT_S) -> list[dict[str, Any]] | BaseException | None:
    """What a task that as_completed yielded means: its rows, the exception it ended with, or None when it was
    cancelled or its result cannot be fetched within ``timeout`` s (the cluster went away)."""
    if future.status == "error":
        return future.exception(timeout=timeout)
    if future.status != "finished":
        return None
    try:
        result = future.result(timeout=timeout)
    except (Exception, asyncio.CancelledError):  # the scheduler's connection or the result lost on the way
        return None
    return result if isinstance(result, list) else None


def _task_error(exc: BaseException) -> str:
    """One line for a task that raised outside the run's own error handling, such as a killed worker."""
    if type(exc).__name__ == "KilledWorker":
        text = "the worker running it died each time it was tried (a crash, or its memory above the worker's limit)"
    else:
        text = f"worker lost while running it: {type(exc).__name__}: {exc}"
    return _one_line(text)[:400]


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _series(root: Path | None, run: Job) -> str | None:
    return None if root is None else str(root / f"{run.index:05d}-{run.model}")


def _task_key(chunk: list[Job]) -> str:
    """The Dask key of a task: its runs' keys (a re-submitted run alone gets another key)."""
    if len(chunk) == 1:
        return f"run-{chunk[0].key}"
    return "runs-" + hashlib.sha256("".join(r.key for r in chunk).encode()).hexdigest()[:24]


def check_address(address: str) -> None:
    """A ScenarioError unless a Dask scheduler answers at ``address`` (tcp://HOST:PORT) within CONNECT_TIMEOUT_S.

    The scheduler is asked for its identity over Dask's own protocol (an open
    port that is not a scheduler does not pass); the command checks the
    address before anything else is done.
    """
    host, sep, port = address.removeprefix("tcp://").rpartition(":")
    if not address.startswith("tcp://") or not sep or not host or not port.isdigit():
        raise ScenarioError(f"--address {address!r}: expected tcp://HOST:PORT")
    try:
        reply = asyncio.run(asyncio.wait_for(_identity(address), CONNECT_TIMEOUT_S + 0.5))
        kind = reply.get("type") if isinstance(reply, dict) else None
    except BaseException as exc:  # noqa: BLE001  (garbage from a non-Dask port may raise anything)
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise ScenarioError(
            f"--address {address!r}: cannot reach a Dask scheduler there ({type(exc).__name__})"
        ) from None
    if kind != "Scheduler":
        raise ScenarioError(f"--address {address!r}: the server there is not a Dask scheduler ({kind!r})")


async def _identity(address: str) -> Any:
    from distributed.comm import connect

    comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
    try:
        await comm.write({"op": "identity", "reply": True})
        return await comm.read()
    finally:
        comm.abort()


def _connect(address: str) -> tuple[Any, None]:
    """A client of an existing cluster, or a ScenarioError naming the address within the timeouts."""
    from distributed import Client

    check_address(address)
    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ScenarioError(
            f"--address {address!r}: cannot reach a Dask scheduler there ({type(exc).__name__})"
        ) from None
    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT_S)
    except (TimeoutError, OSError) as exc:
        client.close(timeout=2)
        raise ScenarioError(f"--address {address!r}: the scheduler has no worker ({type(exc).__name__})") from None
    return client, None


def _local(workers: int) -> tuple[Any, Any]:
    """A local cluster of ``workers`` single-threaded processes that ignore Ctrl-C (this process handles it)."""
    import dask
    from distributed import Client, LocalCluster

    dask.config.set(LOCAL_CONFIG)
    with _sigint_ignored():
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            memory_limit=local_memory_limit(workers),
            silence_logs=logging.ERROR,
        )
    return Client(cluster, set_as_default=False), cluster


def local_memory_limit(workers: int) -> int:
    """Memory limit of each of ``workers`` local worker processes: LOCAL_MEMORY_LIMIT, or an equal share of
    this machine's memory when that is smaller, bytes."""
    import psutil

    return int(min(LOCAL_MEMORY_LIMIT, psutil.virtual_memory().total / max(1, workers)))


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Child processes started inside inherit SIGINT ignored: Ctrl-C reaches this process only."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _dashboard(client: Any) -> str | None:
    try:
        import bokeh  # noqa: F401  (without it Dask serves no dashboard pages)
    except ImportError:
        return None
    return client.dashboard_link


def _warm_worker(samples: list[tuple[str, Any]]) -> None:
    """On a worker: import the row code and the models' packages, run each model briefly (its failure is
    the real runs' to report)."""
    from ropeway_spec.family import family
    from studies import task

    for model, scenario in samples:
        family(model).load()
        task.run_row(model, scenario)


def _rss() -> int:
    import psutil

    return psutil.Process().memory_info().rss


def _quiet_dask() -> None:
    for name in (
        "distributed",
        "distributed.client",
        "distributed.scheduler",
        "distributed.nanny",
        "distributed.worker",
        "distributed.core",
        "distributed.comm",
        "tornado",
    ):
        logging.getLogger(name).setLevel(logging.CRITICAL)
