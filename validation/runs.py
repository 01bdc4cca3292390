"""Executing the runs of a validation: cached, on both cores, with progress bars.

Independent runs go to a pool of worker processes (one per core by
default); each dynamic run shows its own progress bar over simulated time,
the main process one bar over all runs. A run that fails is recorded with
its error (the report shows it as a failed check), never silently dropped.
"""

from __future__ import annotations

import multiprocessing
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING

from tqdm import tqdm

if TYPE_CHECKING:
    from multiprocessing.sharedctypes import Synchronized

from ropeway_spec.console import captured_stdout
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.family import family
from ropeway_spec.results import DynamicResult, StaticResult
from validation.cache import RunCache, RunSpec

_SLOT: dict[str, int] = {}


@dataclass(frozen=True)
class RunRecord:
    """The outcome of one run."""

    spec: RunSpec
    result: StaticResult | DynamicResult | None
    error: Exception | None
    """Why the run failed: a ScenarioError, a SolverError, or a ModelError (a bug)."""
    cached: bool
    wall_time_s: float
    """The model's reported solve time (0 when it failed), s."""


def solve(spec: RunSpec, position: int = 1, label: str | None = None) -> StaticResult | DynamicResult:
    """Run one spec in this process (the solver's console output is swallowed)."""
    module = family(spec.model).load()
    with captured_stdout():
        if spec.kind == "static":
            return module.solve_static(spec.scenario)
        duration = spec.scenario.simulation.duration
        with tqdm(
            total=round(duration, 6),
            desc=(label or spec.label)[:60],
            unit="s",
            disable=None,
            leave=False,
            position=position,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s",
        ) as bar:
            return module.simulate(spec.scenario, progress=lambda t: bar.update(max(0.0, min(t, duration) - bar.n)))


def _init_worker(counter: Synchronized[int]) -> None:
    with counter.get_lock():
        counter.value += 1
        _SLOT["position"] = counter.value


class ModelError(RuntimeError):
    """A model raised something other than its contract's errors (a bug); carries the traceback."""


def _solve_in_worker(spec: RunSpec, label: str) -> tuple[StaticResult | DynamicResult | None, Exception | None]:
    try:
        return solve(spec, _SLOT.get("position", 1), label), None
    except (SolverError, ScenarioError) as exc:  # picklable: they cross the process boundary as themselves
        return None, exc
    except Exception as exc:  # a model bug: recorded as a failed run with its traceback, not a crash
        return None, ModelError(f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-3)}")


def execute(
    specs: list[RunSpec], cache: RunCache, workers: int = 2, describe: Callable[[RunSpec], str] | None = None
) -> dict[str, RunRecord]:
    """Run every distinct spec (cache first); returns records by cache key.

    ``describe`` names a run for its progress bar (default: model, kind, scenario).
    """
    unique = {spec.key(): spec for spec in specs}
    records: dict[str, RunRecord] = {}
    todo = []
    for key, spec in unique.items():
        result = cache.load(spec)
        if result is None:
            todo.append(spec)
        else:
            records[key] = RunRecord(spec, result, None, True, result.wall_time_s)
    todo.sort(key=_cost, reverse=True)  # longest first: two workers then finish together
    with tqdm(
        total=len(unique), initial=len(records), desc="validation runs", unit="run", disable=None, position=0
    ) as overall:
        for spec, (result, error) in _run_all(todo, workers, describe or (lambda s: s.label)):
            if result is not None:
                cache.store(spec, result)
            records[spec.key()] = RunRecord(spec, result, error, False, result.wall_time_s if result else 0.0)
            overall.update(1)
    return records


#: CPU seconds per simulated second at 128 modes, per solver (measured on the
#: 2-core machine, the solve_ivp methods with the compiled right-hand side on
#: battery4; only their order matters: the pool starts the longest runs first
#: so the workers finish together). The implicit solve_ivp methods cost far
#: more than the explicit ones (dense Jacobians), and started last they would
#: leave one core idle.
GALERKIN_COST = {"modal": 0.15, "RK45": 1.5, "DOP853": 1.0, "LSODA": 5.0, "Radau": 20.0, "BDF": 20.0}
MBS_COST = 2.0
"""CPU seconds per simulated second of the 200-element, 1 ms multibody run."""


def _elements(s) -> float:
    """About how many cable elements a multibody run has: mbs.elements, and with a graded mesh the fine
    elements over each tower's zone (mbs.tower_element_length, mbs.tower_zone) on top."""
    m = s.mbs
    if m.tower_element_length <= 0:
        return float(m.elements)
    zones = (2 * m.tower_zone + 10.0) * len(s.towers)  # a tower's rollers span about 10 m at most
    return m.elements + zones / m.tower_element_length


def _cost(spec: RunSpec) -> float:
    """A rough cost of a run, CPU seconds (for ordering only)."""
    s = spec.scenario
    if spec.kind == "static":
        return 0.0
    duration = getattr(getattr(s, "simulation", None), "duration", 1.0)
    if spec.model == "mbs":
        return MBS_COST * duration * (_elements(s) / 200) ** 1.2 * (1e-3 / s.mbs.step)
    if spec.model == "galerkin":
        g = s.galerkin
        per_second = GALERKIN_COST.get(g.solver, 30.0) * g.modes / 128
        if g.solver != "modal":  # an explicit pair at rtol 1e-8 costs 2.5x that at 1e-6
            per_second *= (1e-6 / g.rtol) ** 0.2
        return per_second * duration
    return 1.0


def _run_all(todo: list[RunSpec], workers: int, describe: Callable[[RunSpec], str]):
    """Yield (spec, (result, error)) as runs finish."""
    if workers <= 1 or len(todo) <= 1 or all(spec.kind == "static" for spec in todo):
        # static solves take a fraction of a second: starting worker processes
        # (each imports numpy, scipy and Exudyn) would cost more than they save
        for spec in todo:
            yield spec, _solve_in_worker(spec, describe(spec))
        return
    context = multiprocessing.get_context("spawn")
    counter = context.Value("i", 0)
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=context, initializer=_init_worker, initargs=(counter,)
    ) as pool:
        futures = {pool.submit(_solve_in_worker, spec, describe(spec)): spec for spec in todo}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        except BaseException:  # interrupted (Ctrl-C, SIGTERM): do not wait for the running solves
            stop_pool(pool)
            raise


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued runs and end the worker processes now."""
    workers = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in workers:
        process.terminate()
