"""Convergence studies of both formulations on the reference scenario (slow).

They call the same functions as section 5 of ``ropeway validate`` (which runs
them every time), so a test and the report cannot disagree. Deselected by
default; ``pytest -m slow`` runs them.
"""

import math

import pytest

from validation import convergence
from validation.cache import RunCache
from validation.runs import execute
from ropeway_spec.scenario import load_scenario

pytestmark = pytest.mark.slow

#: Point supports and a point load put kinks in the rope: a sine series
#: converges as 1/N there (order 1, modes); Hermite cable elements do better
#: than first order. Half an order below each is the floor asserted.
MIN_ORDER = {"galerkin.modes": 0.5, "mbs.elements": 0.5, "mbs.step": 0.5}
#: Relative changes below this carry no observable order: 100 times below the
#: 1 % static target. With the residual flexibility the Galerkin point forces
#: are exact and what is left (measured 1.4e-5 of the sheave force between 128
#: and 256 modes) is the self-weight series tail, which oscillates with N.
NOISE = 1.0e-4


def _runs(model, parameter):
    scenario = load_scenario("reference")
    specs = convergence.study_specs(model, parameter, scenario, convergence.levels(parameter, quick=False))
    records = execute(specs, RunCache(None), workers=2)
    runs = [records[s.key()].result for s in specs]
    assert all(r is not None for r in runs), [records[s.key()].error for s in specs]
    return scenario, runs


def _trends(model, parameter):
    scenario, runs = _runs(model, parameter)
    values = convergence.levels(parameter, quick=False)
    h = [convergence.resolution(parameter, v, scenario.rope.span) for v in values]
    trends = convergence.analyse(h, runs, with_rocker=True)
    for t in trends:
        print(f"{model} {parameter} {t.quantity}: values {t.values}, order {t.order:.2f}, estimate {t.estimate:.6g}")
    return {t.quantity: t for t in trends}


@pytest.mark.parametrize("model,parameter", convergence.STUDIES)
def test_statics_converge_with_an_observed_order_and_dynamics_settle(model, parameter):
    trends = _trends(model, parameter)
    for name in ("static sheave 1 force [N]", "static rocker angle [rad]"):
        t = trends[name]
        if parameter == "mbs.step":  # statics do not depend on the time step
            assert t.finest_change < 1e-9 or math.isnan(t.order), (name, t.values)
            continue
        if t.finest_change > NOISE:
            assert t.order >= MIN_ORDER[parameter], (name, t.order)
        assert t.finest_change <= convergence.CONVERGED_TOLERANCE["static"], (name, t.finest_change)
    # the deflection under the cabin: the finest two levels agree within a dynamic peak's converged tolerance
    t = trends["peak |w| under cabin [m]"]
    assert t.finest_change <= convergence.CONVERGED_TOLERANCE["dynamic"], t.finest_change


@pytest.mark.parametrize("model,parameter", convergence.STUDIES)
def test_the_two_finest_levels_agree_within_the_convergence_tolerance(model, parameter):
    """The finest level stands in for the converged history in section 5: the level before it must already be
    within the convergence tolerance of each kind, in section 2's measure (max difference over the larger peak)."""
    from validation import metrics, tolerances
    from validation.compare import common_dynamic

    scenario, runs = _runs(model, parameter)
    pair = common_dynamic(runs[-2], runs[-1], with_rocker=True)
    checks = metrics.dynamic_checks("convergence", pair, ("second finest", "finest"), scenario.rope.span,
                                    tolerance=tolerances.CONVERGED_TOLERANCE)
    assert all(c.passed for c in checks), [(c.name, c.difference) for c in checks if not c.passed]
