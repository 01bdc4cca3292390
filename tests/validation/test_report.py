"""The validation report renders every section, from quasi-static stand-in models.

The stand-ins (tests/validation/fake_models) follow the result contract with
exact static strings; they exercise planning, caching, comparison and
rendering in seconds. One of them is scaled to make checks fail on purpose.
"""

import json

import pytest

from validation import models
from validation.scenario import load_scenario
from validation.sections import cableway
from validation.sections.context import variant
from validation.validate_cmd import validate_scenario

TITLES = ["1 Static equilibrium", "2 Dynamic run", "3 Lift-off", "4 Exact solutions", "5 Convergence",
          "6 Solvers", "7 Modelling differences that are not errors"]


@pytest.fixture
def fakes(monkeypatch):
    import mbs_fake

    monkeypatch.setitem(models.MODELS, "galerkin", "galerkin_fake")
    monkeypatch.setitem(models.MODELS, "mbs", "mbs_fake")
    monkeypatch.setattr(cableway, "available", lambda: False)  # section 8 has its own tests
    return mbs_fake.SCALE


def _cheap():
    return variant(load_scenario("reference"), **{"simulation.duration": 0.4})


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


def test_the_cableway_section_is_wrapped_with_its_checks_and_inline_figures(tmp_path, monkeypatch):
    import sys
    import types
    from dataclasses import dataclass
    from pathlib import Path

    from matplotlib.figure import Figure

    from validation import report
    from validation.checks import absolute
    from validation.sections.context import Context

    @dataclass(frozen=True)
    class Part:
        title: str
        checks: tuple
        figures: tuple
        markdown: str

    def cableway_section(out_dir, quick):
        (Path(out_dir) / "figures").mkdir(parents=True, exist_ok=True)
        for name in ("inline", "extra"):
            fig = Figure()
            fig.add_subplot().plot([0, 1])
            fig.savefig(Path(out_dir) / "figures" / f"{name}.png")
        check = absolute("cableway", "s agreement", "m", 1e-5, 0.0, 1e-4, "test")
        text = "### Part\n\nFinding next to its figure: ![inline](figures/inline.png)"
        return Part("Cable way", (check,), (Path(out_dir) / "figures/inline.png", Path(out_dir) / "figures/extra.png"),
                    text)

    module = types.ModuleType("validation.cableway_validate")
    module.cableway_section = cableway_section
    monkeypatch.setitem(sys.modules, "validation.cableway_validate", module)
    ctx = Context(load_scenario("reference"), True, tmp_path)
    section = cableway.build(ctx)
    assert section.title == "8 Cable way" and len(section.checks) == 1 and section.checks[0].passed
    assert [f.png.as_posix() for f in section.figures] == ["figures/extra.png"]  # the inline one stays inline
    html = report.html_report(tmp_path, [section], report.ReportMeta("t", "c", "now", {}, []))
    assert html.count("data:image/png;base64,") == 2 and "<h4>Part</h4>" in html


def test_a_scenario_the_models_refuse_is_bad_input_and_leaves_no_report(tmp_path, fakes, monkeypatch):
    import mbs_fake

    from validation.errors import ScenarioError

    def refuse(scenario):
        raise ScenarioError("support: the rocker has no stable equilibrium")

    monkeypatch.setattr(mbs_fake, "solve_static", refuse)
    with pytest.raises(ScenarioError, match="no stable equilibrium"):
        validate_scenario(_cheap(), tmp_path / "out", True, "x", n_workers=1)
    assert not (tmp_path / "out" / "report.html").exists()
