"""The sections are built in worker processes: the cable way beside the runs, the others from their runs."""

import os
import re
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import fake_core
import numpy as np
import pytest

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation.api import SECTIONS
from validation.building import build_aside, build_sections, read_by, section_pool
from validation.cache import RunCache
from validation.runs import execute
from validation.sections.context import Context, quick

PROBE = """
import os
from ropeway_spec.errors import ScenarioError
from validation.sections import Section

SCENARIO_FREE = True

def build(ctx):
    if ctx.quick:
        raise ScenarioError("probe: refused")
    (ctx.fig_dir).mkdir(parents=True, exist_ok=True)
    (ctx.fig_dir / "probe.txt").write_text("written")
    return Section("probe", "probe", intro=str(os.getpid()))
"""


@pytest.fixture
def probe(tmp_path, monkeypatch):
    folder = tmp_path / "modules"
    folder.mkdir()
    (folder / "aside_probe.py").write_text(PROBE)
    monkeypatch.syspath_prepend(str(folder))  # the spawned process starts with this sys.path
    import aside_probe

    return aside_probe


def test_a_scenario_free_section_is_built_in_another_process(probe, tmp_path):
    out = tmp_path / "out"
    with section_pool(2) as pool:
        pending = build_aside(pool, [probe], load_scenario("reference"), False, out)
        section = pending["aside_probe"].result()
    assert int(section.intro) != os.getpid()
    assert (out / "figures" / "probe.txt").read_text() == "written"  # its files land in the report folder


def test_its_error_comes_back_as_itself_and_one_worker_builds_nothing_aside(probe, tmp_path):
    with section_pool(2) as pool:
        pending = build_aside(pool, [probe], load_scenario("reference"), True, tmp_path)
        with pytest.raises(ScenarioError, match="probe: refused"):
            build_sections(pool, [probe], Context(load_scenario("reference"), True, tmp_path), pending)
    with section_pool(1) as pool:
        assert pool is None and build_aside(pool, [probe], load_scenario("reference"), False, tmp_path) == {}


_HELD: list = []


NUMBER = re.compile(r"-?\d+\.\d+(?:e[-+]?\d+)?")


def _same(a, b) -> bool:
    """Two sections alike: the same text, each number within 1e-9 of the other (the exact solutions' sums
    round differently from one process to the next, by about 3e-16 of a value, 2e-12 of a difference of
    two; a section short of a run shows it failed, other text)."""
    x, y = repr(a), repr(b)
    if NUMBER.sub("#", x) != NUMBER.sub("#", y):
        return False
    u, v = (np.array([float(n) for n in NUMBER.findall(t)]) for t in (x, y))
    return bool(np.allclose(u, v, rtol=1e-9, atol=0.0, equal_nan=True))


def _enter_stand_ins() -> None:
    """Pool initializer: the stand-in families (and their modelling gap) in the worker too, for the
    worker's life (held: a dropped context manager would restore the real ones)."""
    _HELD.append(fake_core.stand_in_families())
    _HELD[-1].__enter__()


def test_sections_built_in_workers_from_their_own_runs_equal_those_built_in_turn(fake_report, tmp_path):
    # fake_report is the stand-ins' whole validation with one worker (every section built here, in
    # turn). The same runs, each section built in a worker from only the records read_by gives it: a
    # section reading a run outside them would show it as failed, and the report would differ.
    scenario = load_scenario("reference").with_values(**{"simulation.duration": 0.4})
    with fake_core.stand_in_families():
        ctx = Context(quick(scenario), True, tmp_path)  # as validate(..., is_quick=True) settles it
        ctx.records = execute([s for m in SECTIONS for s in m.plan(ctx)], RunCache(None), 1)
        assert all(len(read_by(m, ctx)) < len(ctx.records) for m in SECTIONS)
        context = get_context("spawn")  # run keys name the family's code: the stand-ins here and there
        with ProcessPoolExecutor(max_workers=2, mp_context=context, initializer=_enter_stand_ins) as pool:
            built = build_sections(pool, SECTIONS, ctx, {})
    assert len(built) == len(fake_report.sections)
    assert all(_same(a, b) for a, b in zip(built, fake_report.sections, strict=True))
    figures = sorted(p.name for p in (tmp_path / "figures").iterdir())
    assert figures == sorted(p.name for p in (fake_report.out / "figures").iterdir() if p.is_file())
