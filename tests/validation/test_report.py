"""The validation report renders every section, from quasi-static stand-in models.

The stand-ins (tests/validation/fake_models) follow the result contract with
exact static strings; they exercise planning, caching, comparison and
rendering in seconds. One of them is scaled to make checks fail on purpose.
"""

import json

import pytest

import dataclasses

from ropeway_spec.family import table
from ropeway_spec.scenario import load_scenario
from validation.api import validate


def validate_scenario(*args, **kwargs):
    """The sections of a validation (section 8, the cable way, has its own tests)."""
    return validate(*args, **kwargs).sections

TITLES = ["1 Static equilibrium", "2 Dynamic run", "3 Lift-off", "4 Exact solutions", "5 Convergence",
          "6 Solvers", "7 Modelling differences that are not errors"]


@pytest.fixture
def fakes(monkeypatch):
    import mbs_fake

    for name in ("galerkin", "mbs"):
        monkeypatch.setitem(table(), name, dataclasses.replace(table()[name], module=f"{name}_fake"))
    return mbs_fake.SCALE


def _cheap():
    return load_scenario("reference").with_values(**{"simulation.duration": 0.4})


def test_report_has_every_section_figure_and_metric(tmp_path, fakes):
    sections = validate_scenario(_cheap(), tmp_path / "out", True, "ropeway validate --quick", n_workers=1)
    assert [s.title for s in sections] == TITLES
    html = (tmp_path / "out" / "report.html").read_text()
    md = (tmp_path / "out" / "report.md").read_text()
    for title in TITLES + ["Summary of checks", "How it was produced"]:
        assert title in html and title in md
    assert "http" not in html.replace("http-equiv", "")  # self-contained: no external resources
    assert html.count("data:image/png;base64,") == sum(len(s.figures) for s in sections)
    for s in sections:
        for f in s.figures:
            assert (tmp_path / "out" / f.png).exists() and (tmp_path / "out" / f.csv).exists()
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["checks_total"] == sum(len(s.checks) for s in sections) > 50
    row = metrics["checks"][0]
    assert {"value", "reference", "difference", "tolerance", "passed", "how"} <= set(row)
    _assert_fair_gates({s.key: s for s in sections})


def _kind(name):
    return "angle" if name.startswith("rocker") else "filtered force" if "filtered" in name else "deflection"


def _assert_fair_gates(by_key):
    """Which comparisons are gated, and at which tolerance (reasons in validation/tolerances.py)."""
    from validation import tolerances

    solver = by_key["solvers"].checks
    assert not any("newmark" in c.name for c in solver)  # first order, dissipative: information only
    scheme = [c for c in solver if "spectral radius" in c.name]  # two second-order schemes at one step
    assert scheme and all(c.tolerance == tolerances.SCHEME_TOLERANCE[_kind(c.name)] for c in scheme)
    assert all(c.tolerance == tolerances.SOLVER_REL for c in solver if "spectral radius" not in c.name)
    history = [c for c in by_key["convergence"].checks if " against " in c.name]
    assert len(history) == 3 * 7  # three studies; w under cabin, three probes, rocker, two filtered forces
    assert all(c.tolerance == tolerances.CONVERGED_TOLERANCE[_kind(c.name)] for c in history)
    modelling = {c.name for c in by_key["modelling"].checks}
    assert any(n.endswith("cabin load mass, galerkin 256 modes") for n in modelling)  # at converged modes
    assert any(n.endswith("cabin load force") for n in modelling)


def test_a_second_validation_reuses_the_cached_runs(tmp_path, fakes):
    from validation.cache import RunCache
    from validation.runs import execute
    from validation.sections import static
    from validation.sections.context import Context

    ctx = Context(_cheap(), True, tmp_path)
    first = execute(static.plan(ctx), RunCache(tmp_path / "cache"), workers=1)
    second = execute(static.plan(ctx), RunCache(tmp_path / "cache"), workers=1)
    assert not any(r.cached for r in first.values()) and all(r.cached for r in second.values())
    assert set(first) == set(second)


def test_a_formulation_off_by_five_percent_fails_the_static_and_dynamic_checks(tmp_path, fakes):
    fakes["value"] = 1.05
    sections = validate_scenario(_cheap(), tmp_path / "out", True, "x", n_workers=1)
    by_key = {s.key: s for s in sections}
    failed_static = [c for c in by_key["static"].checks if not c.passed and "moment" not in c.name]
    assert any(c.name.startswith("max sag") for c in failed_static)
    assert any(not c.passed for c in by_key["dynamic"].checks)
    assert "FAIL" in (tmp_path / "out" / "report.html").read_text()


def test_a_scenario_the_models_refuse_is_bad_input_and_leaves_no_report(tmp_path, fakes, monkeypatch):
    import mbs_fake

    from ropeway_spec.errors import ScenarioError

    def refuse(scenario):
        raise ScenarioError("support: the rocker has no stable equilibrium")

    monkeypatch.setattr(mbs_fake, "solve_static", refuse)
    with pytest.raises(ScenarioError, match="no stable equilibrium"):
        validate_scenario(_cheap(), tmp_path / "out", True, "x", n_workers=1)
    assert not (tmp_path / "out" / "report.html").exists()
