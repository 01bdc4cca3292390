"""Both formulations detect and report the rope lifting off a sheave.

The built-in ``liftoff`` scenario hangs the rope 0.17 m above its second
sheave; an 800 kg weight pulls it down onto the sheave and lets it go again.
Where that happens follows from the exact static string (the rope touches
when its free deflection at the sheave reaches the sheave top).
"""

import math

import pytest
from scipy.optimize import brentq

from ropeway_spec.scenario import load_scenario
from validation import exact, metrics
from validation.cache import RunCache, RunSpec
from validation.runs import execute
from validation.sections import liftoff
from validation.sections.context import Context

#: The rope responds to a load moving at v = 0.11 c almost quasi-statically,
#: but touchdown and release are driven by the waves the load sends ahead: a
#: wave needs 0.11 s from the cabin to the sheave and back. 0.1 s (2 m of cabin
#: travel) bounds that lag; a detector off by one interval would miss by > 1 s.
LAG_S = 0.1


def _touch_times(s):
    """Quasi-static times when the free rope reaches the second sheave's top (touchdown, release)."""
    rope, sup, cab, g = s.rope, s.support, s.cabin, s.simulation.gravity

    def gap(xc):
        w, _ = exact.string_static(
            [sup.sheave_x[1]],
            rope.span,
            rope.tension,
            rope.mass_per_length,
            g,
            [(sup.sheave_x[0], sup.sheave_top[0], sup.contact_stiffness)],
            [(xc, cab.mass * g)],
        )
        return w[0] - sup.sheave_top[1]

    on, off = brentq(gap, cab.position + 0.1, sup.sheave_x[1]), brentq(gap, sup.sheave_x[1], rope.span - 0.1)
    return (on - cab.position) / cab.speed, (off - cab.position) / cab.speed


@pytest.fixture(scope="module")
def runs():
    s = load_scenario("liftoff")
    records = execute([RunSpec(m, "dynamic", s) for m in ("galerkin", "mbs")], RunCache(None), workers=1)
    assert all(r.result is not None for r in records.values()), [r.error for r in records.values()]
    return s, {r.spec.model: r.result for r in records.values()}


def test_both_formulations_find_the_lift_off_of_the_second_sheave(runs):
    s, results = runs
    t_on, t_off = _touch_times(s)
    for model, r in results.items():
        assert metrics.static_liftoff(r.static) == [2], model  # at rest the rope hangs clear of sheave 2
        first_sheave, second = metrics.liftoff_summary(r)
        assert first_sheave["intervals"] == [], model  # sheave 1 always carries the rope
        intervals = second["intervals"]
        assert intervals[0][0] == 0.0 and abs(intervals[0][1] - t_on) < LAG_S, (model, intervals, t_on)
        assert abs(intervals[-1][0] - t_off) < LAG_S and intervals[-1][1] == pytest.approx(s.simulation.duration)
        assert second["min_force"] < 1.0


def test_the_report_section_warns_for_each_formulation(runs, tmp_path):
    s, results = runs
    ctx = Context(s, False, tmp_path)
    ctx.records = execute([RunSpec(m, "dynamic", s) for m in ("galerkin", "mbs")], _Memory(results), workers=1)
    section = liftoff.build(ctx)
    for model in ("galerkin", "mbs"):
        assert any(w.startswith(f"LIFT-OFF (liftoff, {model}): sheave 2") for w in section.warnings)
    agreement = [c for c in section.checks if c.name == "sheave 2 lift-off"]
    assert agreement and agreement[0].passed, agreement
    assert math.isfinite(agreement[0].difference)


class _Memory(RunCache):
    """A cache already holding the module's runs (no second solve)."""

    def __init__(self, results):
        super().__init__(None)
        self.results = results

    def load(self, spec):
        return self.results.get(spec.model)
