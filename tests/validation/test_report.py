"""The validation report from stand-in models with known solutions and known, injected errors.

The stand-ins (tests/validation/fake_models) return exact solutions (the exact string, the rocker
balanced, on a bare string the dynamic modal response) times 1 + C h^p of their discretisation, so the
convergence section sees real orders; tests inject a scale, a time shift, a local bump or a moved sheave
into the multibody stand-in and assert which checks catch it.
"""

import dataclasses
import json

import fake_core
import numpy as np
import pytest

from ropeway_spec.scenario import load_scenario
from validation import metrics, tolerances
from validation.api import validate
from validation.compare import common_dynamic

TITLES = [
    "1 Static equilibrium",
    "2 Dynamic run",
    "3 Lift-off",
    "4 Exact solutions",
    "5 Convergence",
    "6 Solvers",
    "7 Modelling differences that are not errors",
]


@pytest.fixture(scope="module")
def fakes():
    """Both families replaced by their stand-ins for this module; the multibody one's injections reset."""
    with fake_core.stand_in_families():
        import mbs_fake

        yield mbs_fake.INJECT


@pytest.fixture
def inject(fakes):
    yield fakes
    fakes.update(fake_core.NO_INJECTION)


def _cheap():
    return load_scenario("reference").with_values(**{"simulation.duration": 0.4})


@pytest.fixture(scope="module")
def baseline(fake_report):
    """The stand-ins' report of ``_cheap()`` (built once a session, shared with the browser tests)."""
    return fake_report


@pytest.fixture(scope="module")
def five_percent(fakes, tmp_path_factory):
    fakes["scale"] = 1.05
    try:
        out = tmp_path_factory.mktemp("five") / "out"
        return validate(_cheap(), out, True, "x", n_workers=1)
    finally:
        fakes.update(fake_core.NO_INJECTION)


def test_the_baseline_passes_every_check_and_renders_every_section(baseline):
    # Both stand-ins are exact up to their discretisation terms (2e-4 at the settings here, within every
    # tolerance): the verdict must be PASS, with nothing failed.
    report, out = baseline, baseline.out
    assert [s.title for s in report.sections] == TITLES
    assert report.passed, [(c.name, c.difference, c.tolerance) for c in report.failed]
    html = (out / "report.html").read_text()
    md = (out / "report.md").read_text()
    assert f"PASS: all {len(report.checks)} checks within tolerance" in html and "FAIL" not in md
    for title in TITLES + ["Summary of checks", "How it was produced"]:
        assert title in html and title in md
    assert "http" not in html.replace("http-equiv", "")  # self-contained: no external resources
    figures = [f for s in report.sections for f in s.figures]
    assert html.count("data:image/png;base64,") == len(figures) + sum(f.key for f in figures)  # key ones twice
    assert [f.png.name for f in figures if f.key][:2] == ["scenario.png", "dyn_w_under_cabin.png"]
    assert "All checks" in html and html.count("<details") == sum(bool(s.checks) for s in report.sections)
    for s in report.sections:
        for f in s.figures:
            assert (out / f.png).exists() and (out / f.csv).exists()
    data = json.loads((out / "metrics.json").read_text())
    assert data["passed"] is True and data["checks_total"] == len(report.checks) > 150
    assert {"value", "reference", "difference", "tolerance", "passed", "how"} <= set(data["checks"][0])
    _assert_fair_gates({s.key: s for s in report.sections})


def test_the_rocker_turns_in_the_stand_ins_and_balances(baseline):
    # The stand-ins balance the rocker exactly (the moment checks measure rounding and the 2e-4 terms),
    # and the sweep turns it both ways: the angle and moment checks compare real numbers.
    static = {s.key: s for s in baseline.sections}["static"]
    moments = [c for c in static.checks if "moment balance" in c.name]
    angles = [c for c in static.checks if c.name.startswith("rocker angle")]
    assert len(moments) == 2 * len(angles) == 2 * 4  # --quick: the scenario's position and three more
    assert all(abs(c.difference) < 1e-3 for c in moments)
    assert min(c.value for c in angles) < -1e-3 and max(c.value for c in angles) > 1e-3


def test_the_convergence_section_recovers_the_injected_orders(baseline):
    # Galerkin error C (L/N)^2, multibody C (L/N_e) and C dt^2: the observed orders of the static values
    # are these p (to rounding of the fit: 1e-6), and the Richardson estimate removes the error.
    sec = {s.key: s for s in baseline.sections}["convergence"]
    orders = {"galerkin.modes": 2.0, "mbs.elements": 1.0, "mbs.step": 2.0}
    scalar = [c for c in sec.checks if " against " not in c.name and "static sheave 1" in c.name]
    assert len(scalar) == 3
    for c in scalar:
        parameter = c.name.split(" ")[1].split("=")[0]
        assert f"observed order {orders[parameter]:.2f}" in c.how, c.how
        assert c.difference == pytest.approx(_term(parameter, c.name), rel=1e-3)


def _term(parameter, name):
    """The stand-in's discretisation term of ``parameter`` at the default, relative to the value converged in
    that parameter (the other terms stay in it): the distance from the Richardson estimate."""
    from validation.sections.context import quick

    family = "galerkin" if parameter.startswith("galerkin") else "mbs"
    s = quick(_cheap())  # the settings the validation ran at
    for table_name, key, c, p in fake_core.DISCRETISATION[family]:
        if f"{table_name}.{key}" == parameter:
            value = getattr(getattr(s, table_name), key)
            h = value if key == "step" else s.rope.span / value
            term = c * h**p
            return term / (fake_core.discretisation_factor(s, family) - term)  # relative to the converged value
    raise KeyError(parameter)


def _kind(name):
    return "angle" if name.startswith("rocker") else "filtered force" if "filtered" in name else "deflection"


def _assert_fair_gates(by_key):
    """Which comparisons are gated, and at which tolerance (reasons in validation/tolerances.py)."""
    solver = by_key["solvers"].checks
    assert not any("newmark" in c.name for c in solver)  # first order, dissipative: information only
    scheme = [c for c in solver if "spectral radius" in c.name]  # two second-order schemes at one step
    assert scheme and all(c.tolerance == tolerances.SCHEME_TOLERANCE[_kind(c.name)] for c in scheme)
    assert all(c.tolerance == tolerances.SOLVER_REL for c in solver if "spectral radius" not in c.name)
    history = [c for c in by_key["convergence"].checks if " against " in c.name]
    assert len(history) == 3 * 7  # three studies; w under cabin, three probes, rocker, two filtered forces
    assert all(c.tolerance == tolerances.CONVERGED_TOLERANCE[_kind(c.name)] for c in history)
    modelling = {c.name for c in by_key["modelling"].checks}
    # the mass load is gated at the scenario's own modes (it converges there: galerkin.cabin's tail) and
    # elements (the multibody mass on its tie, mbs.kink_compliance)
    assert any(n.endswith("cabin load mass") for n in modelling) and not any("modes" in n for n in modelling)
    assert not any("elements)" in n for n in modelling)
    assert any(n.endswith("cabin load force") for n in modelling)


SCALED = 0.05 / 1.05  # a 5 % scale of one side is 4.76 % of the larger peak


def _predicted(c, checks):
    """The difference a 5 % scale of every multibody amplitude makes in this check, 0 where it makes none.

    None: the multibody convergence and solver checks (multibody against multibody), the moment balance
    and the frequencies (scale-free), lift-off (no lift-off on the reference). SCALED of the check's own
    scale for every other comparison of a multibody amplitude (with galerkin or an exact solution); the
    max sag is relative to the larger |w| of its deflection lines (the rope rises over the tower), the
    rocker angle to the largest angle of the sweep; 5 % where the exact value itself is the scale.
    """
    if c.section in ("convergence", "solvers", "liftoff") or "moment balance" in c.name:
        return 0.0
    if c.section == "exact" and ("(mbs)" not in c.name or c.name.startswith("frequency")):
        return 0.0
    if c.section == "exact" and c.name.startswith(("max sag", "w under cabin")):
        return 0.05  # relative to the exact value itself
    if c.section == "static" and c.name.startswith(("max sag", "rocker angle")):
        label = c.name.split(", ", 1)[1]
        if c.name.startswith("max sag"):
            line = next(d for d in checks if d.name == f"deflection line, {label}")
            scale = max(abs(line.value), abs(line.reference))
        else:
            scale = max(max(abs(d.value), abs(d.reference)) for d in checks if d.name.startswith("rocker angle"))
        return SCALED * max(abs(c.value), abs(c.reference)) / scale
    return SCALED


def test_a_formulation_off_by_five_percent_fails_exactly_the_checks_it_must(five_percent):
    # Every check whose predicted difference is clearly above its tolerance fails, every one clearly below
    # passes; within 3 % of the tolerance (a max sag at one position: 4.76 % of 0.12 m over 0.58 m) the
    # discretisation terms of the stand-ins decide, and such checks are only listed.
    from ropeway_xcheck.validate_cmd import _finish

    report = five_percent
    predicted = {c.name: _predicted(c, report.checks) for c in report.checks}
    tol = {c.name: c.tolerance for c in report.checks}
    must_fail = sorted(n for n, d in predicted.items() if d > 1.03 * tol[n])
    must_pass = {n for n, d in predicted.items() if d < 0.97 * tol[n]}
    failed = sorted(c.name for c in report.failed)
    assert len(must_fail) + len(must_pass) >= len(report.checks) - 2, "more than two borderline checks"
    assert set(must_fail) <= set(failed) and not (set(failed) & must_pass), (
        sorted(set(must_fail) - set(failed)),
        sorted(set(failed) & must_pass),
    )
    for c in report.failed:  # each failed check measured the injected 4.76 % (of its own scale)
        assert abs(c.difference) == pytest.approx(predicted[c.name], rel=0.05), (c.name, c.difference)
    assert {c.section for c in report.failed} == {"static", "dynamic", "exact", "modelling"}
    # the filtered sheave forces have a 5 % budget (4.76 % passes); the moving mass's filtered force has 2 %
    assert any(n.startswith("max sag") for n in failed)
    assert not any("filtered" in n and "moving mass" not in n for n in failed)
    assert any(n.startswith("filtered force of a moving mass") for n in failed)
    assert _finish(report) == 1  # the exit status of ``ropeway validate``
    html = (report.out / "report.html").read_text()
    assert f"FAIL: {len(failed)} of {len(report.checks)} checks" in html
    for c in report.failed[:5]:
        assert c.name in html


# --- injected differences, measured by the comparison functions directly (no report) ----------------


def _pair(s, inject, **what):
    """The multibody stand-in without and with an injected difference (so only the injection differs)."""
    import mbs_fake

    inject.update(fake_core.NO_INJECTION)
    a = dataclasses.replace(mbs_fake.simulate(s), model="clean")
    inject.update(what)
    b = mbs_fake.simulate(s)
    return common_dynamic(a, b, s.support.type == "rocker"), a, b


def _by_name(checks):
    return {c.name.split(",")[0]: c for c in checks}


def test_a_time_shift_fails_the_signals_it_moves_by_more_than_their_tolerance(inject):
    # The multibody stand-in lags by 0.05 s (1 m of cabin travel). Each signal's difference is then the
    # lag times its largest rate, and fails exactly where that exceeds its tolerance; a lag of one output
    # step (2 ms) stays within every tolerance.
    s = load_scenario("reference").with_values(**{"simulation.duration": 1.0})
    span = s.rope.span
    pair, a, _ = _pair(s, inject, time_shift=0.05)
    checks = metrics.dynamic_checks("dynamic", pair, ("g", "m"), span)
    for c, sig in zip(checks, [sig for sig in pair.signals if sig.kind in metrics.DYNAMIC_TOLERANCE]):
        keep = metrics.checked_window(pair, span)
        rate = np.max(np.abs(np.gradient(sig.a[keep], pair.t[keep])))
        predicted = 0.05 * rate / metrics.larger_peak(sig.a[keep], sig.b[keep])
        assert c.difference == pytest.approx(predicted, rel=0.1), c.name
        if abs(predicted - c.tolerance) > 0.2 * c.tolerance:
            assert c.passed == (predicted < c.tolerance), (c.name, predicted)
    assert not all(c.passed for c in checks)
    pair, _, _ = _pair(s, inject, time_shift=s.simulation.output_step)
    assert all(c.passed for c in metrics.dynamic_checks("dynamic", pair, ("g", "m"), span))


def test_a_local_difference_fails_only_the_signal_it_is_on(inject):
    # A bump of 5 % of the peak on the 50 m probe for about 0.1 s: that check fails with the bump's size
    # as its difference, every other signal passes.
    s = load_scenario("reference").with_values(**{"simulation.duration": 1.0})
    pair, a, _ = _pair(s, inject)
    peak = np.max(np.abs(a.probe_w[:, 1]))
    pair, _, _ = _pair(s, inject, bump=(1, 0.05 * peak, 0.5, 0.05))
    checks = metrics.dynamic_checks("dynamic", pair, ("g", "m"), s.rope.span)
    failed = [c for c in checks if not c.passed]
    assert [c.name for c in failed] == ["w at 50 m"]
    assert all(c.difference < 1e-12 for c in checks if c.passed)
    signal = next(sig for sig in pair.signals if sig.name == "w at 50 m")
    assert failed[0].difference == pytest.approx(0.05 * peak / metrics.larger_peak(signal.a, signal.b), rel=1e-3)


def test_a_lift_off_shift_fails_the_lift_off_check_of_that_sheave_only(inject):
    # The lift-off scenario's second sheave (0.3 m below the first) is off the rope until the cabin is near
    # 46 m (t = 0.31 s) and again from 2.37 s. Moved down by 5 cm in the multibody stand-in it lands 0.09 s
    # later and lifts 0.19 s earlier, more than LIFTOFF_TIME_S; by 5 mm, 0.01-0.02 s, within it. Sheave 1 is
    # not moved (it never lifts): its check passes.
    s = load_scenario("liftoff")
    _, a, b = _pair(s, inject)
    assert len(metrics.liftoff_summary(a)[1]["intervals"]) == 2
    assert all(c.passed and c.difference == 0.0 for c in metrics.liftoff_agreement("liftoff", a, b))
    _, a, b = _pair(s, inject, sheave_drop=(1, 0.05))
    moved = metrics.liftoff_agreement("liftoff", a, b)
    assert [c.passed for c in moved] == [True, False]
    (_, end_a), (_, end_b) = (metrics.liftoff_summary(r)[1]["intervals"][0] for r in (a, b))
    assert moved[1].difference >= end_b - end_a > tolerances.LIFTOFF_TIME_S
    assert moved[1].difference < 0.3
    _, a, b = _pair(s, inject, sheave_drop=(1, 0.005))
    assert all(c.passed for c in metrics.liftoff_agreement("liftoff", a, b))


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


def test_a_scenario_the_models_refuse_is_bad_input_and_leaves_no_report(tmp_path, fakes, monkeypatch):
    import mbs_fake

    from ropeway_spec.errors import ScenarioError

    def refuse(scenario):
        raise ScenarioError("support: the rocker has no stable equilibrium")

    monkeypatch.setattr(mbs_fake, "solve_static", refuse)
    with pytest.raises(ScenarioError, match="no stable equilibrium"):
        validate(_cheap(), tmp_path / "out", True, "x", n_workers=1)
    assert not (tmp_path / "out" / "report.html").exists()
