"""Building the report's sections in worker processes.

A section reads finished runs and draws its figures (matplotlib: about half a
second a figure, ~30 figures in a validation), so built one after the other
they leave all cores but one idle after the runs. With several workers one
pool of processes, started beside the runs, builds the sections that need no
run of the scenario (``SCENARIO_FREE``: the cable way) while the runs execute,
and every other section from its own runs once they are done, in parallel.
A section comes back as itself (pickled); its figures land in the report
folder as when built here. With one worker everything is built in this
process, in turn.
"""

from __future__ import annotations

import importlib
import multiprocessing
from collections.abc import Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

from ropeway_spec.scenario import Scenario
from validation.runs import RunRecord, stop_pool
from validation.sections import Section
from validation.sections.context import MODELS, Context


@contextmanager
def section_pool(n_workers: int) -> Iterator[ProcessPoolExecutor | None]:
    """A pool of ``n_workers`` spawned processes for the sections (None with one worker). Interrupted, its
    processes end at once."""
    if n_workers <= 1:
        yield None
        return
    pool = ProcessPoolExecutor(max_workers=n_workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        yield pool
    except BaseException:
        stop_pool(pool)
        raise
    pool.shutdown(wait=True)


def build_aside(
    pool: ProcessPoolExecutor | None, modules: Sequence[ModuleType], scenario: Scenario, is_quick: bool, out_dir: Path
) -> dict[str, Future[Section]]:
    """Start the sections that need no run of the scenario (``SCENARIO_FREE``) in ``pool`` now:
    {module name: future of its Section}; nothing without a pool (the caller builds them in turn)."""
    if pool is None:
        return {}
    free = [m for m in modules if getattr(m, "SCENARIO_FREE", False)]
    return {m.__name__: pool.submit(_build, m.__name__, scenario, is_quick, out_dir, {}) for m in free}


def build_sections(
    pool: ProcessPoolExecutor | None, modules: Sequence[ModuleType], ctx: Context, pending: Mapping[str, Future]
) -> list[Section]:
    """Every section of ``modules`` in their order: those in ``pending`` from their futures, the others
    built from ``ctx``'s runs (in ``pool``, each with the records it reads, or here in turn without one).
    A section that raised re-raises its error here."""
    if pool is None:  # then build_aside started nothing
        return [m.build(ctx) for m in modules]
    futures = dict(pending)
    for m in modules:
        if m.__name__ not in futures:
            futures[m.__name__] = pool.submit(_build, m.__name__, ctx.scenario, ctx.quick, ctx.out_dir, read_by(m, ctx))
    return [futures[m.__name__].result() for m in modules]


def read_by(module: ModuleType, ctx: Context) -> dict[str, RunRecord]:
    """The records a section reads: the runs of its own plan, of the sections it names in ``READS`` and
    both models' dynamic runs of the scenario (`tests/validation/test_building.py` holds that a section
    reads no other)."""
    planners = (module, *getattr(module, "READS", ()))
    keys = {spec.key() for m in planners for spec in m.plan(ctx)} | {ctx.dynamic_spec(m).key() for m in MODELS}
    return {key: ctx.records[key] for key in keys if key in ctx.records}


def _build(
    module_name: str, scenario: Scenario, is_quick: bool, out_dir: Path, records: dict[str, RunRecord]
) -> Section:
    """One section built in a worker process from ``records`` (its figures written into ``out_dir/figures``)."""
    section: Section = importlib.import_module(module_name).build(Context(scenario, is_quick, out_dir, records))
    return section
