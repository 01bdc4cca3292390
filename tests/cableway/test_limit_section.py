"""Section 8 of a carriage validation: both formulations' rigid-rope carriage against the cable way."""

from __future__ import annotations

import pytest

from cableway import limit_section as vehicle
from ropeway_spec.scenario import load_scenario
from validation.cache import RunCache
from validation.runs import execute
from validation.sections.context import MODELS, Context


@pytest.mark.slow  # two 8 s rigid-rope runs (10 s of CPU): with the slow tests
def test_only_carriage_scenarios_have_the_section_and_its_checks_pass(tmp_path):
    assert not vehicle.applies(load_scenario("reference"))
    ctx = Context(load_scenario("carriage"), False, tmp_path)
    assert vehicle.applies(ctx.scenario)
    assert vehicle.plan(Context(load_scenario("reference"), False, tmp_path)) == []
    specs = vehicle.plan(ctx)
    assert [s.model for s in specs] == list(MODELS)
    ctx.records = execute(specs, RunCache(None), workers=1)
    sec = vehicle.build(ctx)
    assert len(sec.checks) == 5 * len(MODELS) and all(c.passed for c in sec.checks), [
        (c.name, c.difference) for c in sec.checks
    ]
    assert all(abs(c.difference) > 0 for c in sec.checks)  # measured, not identical by construction
    (table,) = sec.tables
    assert len(table.rows) == 5
    (figure,) = sec.figures
    assert (tmp_path / figure.png).is_file() and (tmp_path / figure.csv).is_file()
