"""The metric functions on results that differ by a known amount.

Synthetic results are a deflection and its copy scaled by (1 + e): every
relative measure then has a closed form (e / (1 + e) of the larger peak, or
-e / (1 + e) of the reference), so each expected number below is exact to
rounding (tolerances of 1e-12 on the measure itself).
"""

import dataclasses
import math

import numpy as np
import pytest
import synthetic

from validation import metrics, tolerances
from validation.compare import GridMismatch, common_dynamic, common_static

EXACT = 1e-12  # the measures are closed-form for scaled copies


def test_two_percent_scaled_sine_passes_three_percent_and_fails_one_percent():
    t = np.linspace(0, 1, 201)
    a = np.sin(2 * math.pi * t)
    check = metrics.curve_check("dynamic", "w", "m", a, 1.02 * a, tolerances.DYNAMIC_REL, "test")
    assert check.difference == pytest.approx(0.02 / 1.02, abs=EXACT)
    assert check.passed
    failing = metrics.curve_check("static", "w", "m", a, 1.02 * a, tolerances.STATIC_REL, "test")
    assert not failing.passed


def test_static_checks_of_a_two_percent_copy_fail_and_of_a_half_percent_copy_pass():
    a = synthetic.static(1.0, model="galerkin")
    bad = {
        c.name: c
        for c in metrics.static_checks("static", "x", a, synthetic.static(1.02, model="mbs"), with_rocker=True)
    }
    assert bad["max sag, x"].difference == pytest.approx(-0.02 / 1.02, abs=EXACT)
    assert bad["deflection line, x"].difference == pytest.approx(0.02 / 1.02, abs=1e-9)
    # each force is 4000 vs 4080, relative to that sheave's own (larger) load 4080 N: 2 % fails
    assert bad["sheave 1 force, x"].difference == pytest.approx(-80.0 / 4080.0, abs=EXACT)
    assert bad["rocker angle, x"].difference == pytest.approx(-0.02e-3 / 1.02e-3, abs=EXACT)
    assert not any(c.passed for c in bad.values())
    good = metrics.static_checks("static", "x", a, synthetic.static(1.005, model="mbs"), with_rocker=True)
    assert all(c.passed for c in good)


def test_a_sheave_force_is_relative_to_its_own_load_floored_for_a_lifted_sheave():
    a = synthetic.static(1.0, forces=(7000.0, 1000.0), model="galerkin")
    # sheave 1 off by 1.5 % of its own load (0.75 % of the total: passed when relative to the total)
    b = synthetic.static(1.0, forces=(7105.0, 1000.0), model="mbs")
    checks = {c.name: c for c in metrics.static_checks("static", "x", a, b)}
    assert checks["sheave 1 force, x"].difference == pytest.approx(-105.0 / 7105.0, abs=EXACT)
    assert not checks["sheave 1 force, x"].passed
    # a lifted sheave against one carrying 50 N: relative to the floor, a tenth of the total support load
    lifted = synthetic.static(1.0, forces=(7000.0, 0.0), model="mbs")
    near = synthetic.static(1.0, forces=(7000.0, 50.0), model="galerkin")
    c = {c.name: c for c in metrics.static_checks("static", "x", near, lifted)}["sheave 2 force, x"]
    assert c.difference == pytest.approx(50.0 / (tolerances.FORCE_FLOOR_SHARE * 7050.0), abs=EXACT)
    assert not c.passed  # 50 N is 7 % of the floor 705 N
    assert {c.name: c for c in metrics.static_checks("static", "x", lifted, lifted)}["sheave 2 force, x"].passed


def test_static_lines_on_different_grids_are_compared_on_their_union():
    a = synthetic.static(1.0, x=np.linspace(0, 100, 101))
    b = synthetic.static(1.0, x=np.sort(np.concatenate([np.linspace(0, 100, 201), [37.3]])))
    pair = common_static(a, b)
    assert 37.3 in pair.x and len(pair.x) == 202
    with pytest.raises(GridMismatch):
        common_static(a, synthetic.static(1.0, x=np.linspace(0, 90, 101)))


def test_dynamic_checks_pass_within_and_fail_beyond_the_tolerance():
    a, b = synthetic.dynamic(1.0, model="galerkin"), synthetic.dynamic(1.02, model="mbs")
    pair = common_dynamic(a, b, with_rocker=True)
    checks = {c.name: c for c in metrics.dynamic_checks("dynamic", pair, ("galerkin", "mbs"), synthetic.SPAN)}
    assert set(checks) == {
        "w under cabin",
        "w at 25 m",
        "w at 75 m",
        "rocker angle",
        "sheave 1 force, filtered",
        "sheave 2 force, filtered",
    }  # raw forces: reported only
    assert checks["w under cabin"].difference == pytest.approx(0.02 / 1.02, abs=EXACT)
    assert all(c.passed for c in checks.values())
    worse = common_dynamic(a, synthetic.dynamic(1.04, model="mbs"), with_rocker=True)
    failed = [c for c in metrics.dynamic_checks("dynamic", worse, ("galerkin", "mbs"), synthetic.SPAN) if not c.passed]
    assert {c.name for c in failed} == {"w under cabin", "w at 25 m", "w at 75 m", "rocker angle"}


def test_peak_rows_give_peaks_times_and_differences():
    a, b = synthetic.dynamic(1.0), synthetic.dynamic(1.02)
    rows = {r["signal"]: r for r in metrics.peak_rows(common_dynamic(a, b, with_rocker=True))}
    row = rows["w under cabin"]
    assert row["peak_a"] == pytest.approx(-0.4, abs=1e-6) and row["t_peak_a"] == pytest.approx(2.5)
    assert row["max_diff"] == pytest.approx(0.008, abs=1e-6)
    assert row["rms_diff"] == pytest.approx(0.02 * np.sqrt(np.mean(a.rope_w_at_cabin**2)), rel=1e-9)


def test_mismatched_time_grids_are_refused_not_resampled():
    with pytest.raises(GridMismatch):
        common_dynamic(synthetic.dynamic(nt=501), synthetic.dynamic(nt=500), with_rocker=True)
    with pytest.raises(GridMismatch):
        common_dynamic(synthetic.dynamic(dt=0.01), synthetic.dynamic(dt=0.0101), with_rocker=True)


def test_liftoff_intervals_minimum_and_agreement():
    t = np.arange(501) * 0.01
    force = np.column_stack([np.full(501, 3000.0), np.clip(2000 * np.cos(2 * math.pi * 0.5 * t), 0, None)])
    a = synthetic.dynamic(force=force, model="galerkin")
    rows = metrics.liftoff_summary(a)
    assert rows[0]["intervals"] == []
    # cos(pi t) < 0 for 0.5 < t < 1.5 and 2.5 < t < 3.5, 4.5 < t; 1 N threshold moves the edges by < 1 sample
    assert [[round(x, 2) for x in iv] for iv in rows[1]["intervals"]] == [[0.5, 1.5], [2.5, 3.5], [4.5, 5.0]]
    assert rows[1]["min_force"] == 0.0 and rows[1]["cabin_x_min"] == pytest.approx(20 * rows[1]["t_min"])
    same = metrics.liftoff_agreement("liftoff", a, synthetic.dynamic(force=force, model="mbs"))
    assert all(c.passed for c in same)
    delayed = np.concatenate([np.full(10, force[0, 1]), force[:-10, 1]])  # 0.1 s later: beyond 0.05 s
    shifted = np.column_stack([force[:, 0], delayed])
    late = metrics.liftoff_agreement("liftoff", a, synthetic.dynamic(force=shifted, model="mbs"))
    assert late[0].passed and not late[1].passed
    assert late[1].difference == pytest.approx(0.1, abs=1e-9)
    never = np.column_stack([force[:, 0], force[:, 0]])  # the other run keeps the sheave loaded
    one_sided = metrics.liftoff_agreement("liftoff", a, synthetic.dynamic(force=never, model="mbs"))
    assert one_sided[1].difference == math.inf and not one_sided[1].passed


def test_lowpass_keeps_the_slow_signal_and_removes_penalty_ringing():
    t = np.arange(2501) * 0.002
    slow, ringing = 1000 * np.sin(2 * math.pi * 2 * t), 300 * np.sin(2 * math.pi * 150 * t)
    from validation.filters import lowpass

    filtered = lowpass(t, slow + ringing)
    inner = slice(250, -250)  # away from the ends, where the padding acts
    # 2 Hz is 1/10 of the cut-off: Butterworth gain there is 1 - 1e-8; 150 Hz is damped by (20/150)^16
    assert np.max(np.abs(filtered[inner] - slow[inner])) < 1.0


def test_observed_order_and_richardson_recover_a_known_expansion():
    from validation.convergence import observed_order, richardson

    h = np.array([1.0, 0.5, 0.25, 0.125])
    q = 2.0 + 0.3 * h**2
    p = observed_order(h, q)
    assert p == pytest.approx(2.0, abs=1e-9)
    assert richardson(h, q, p) == pytest.approx(2.0, abs=1e-12)
    assert math.isnan(observed_order(h, np.array([1.0, 2.0, 3.0, 4.0]) * 0 + 1.0))  # no change: undefined


def test_fit_frequencies_recovers_a_sum_of_sinusoids():
    t = np.arange(3000) * 0.002
    f = np.arange(1, 9) * 0.875
    y = sum(np.cos(2 * math.pi * fi * t + n) / (n + 1) ** 2 for n, fi in enumerate(f))
    fitted = metrics.fit_frequencies(t, y, f * 1.01)
    # All modes present are fitted, so the fit is exact to the optimiser's tolerance.
    assert np.max(np.abs(fitted / f - 1)) < 1e-8


def test_the_convergence_tolerance_is_half_the_cross_model_budget_per_kind():
    # a 2 % copy (difference 0.02 / 1.02 = 1.96 % of the peak, filtering is linear): over the 1.5 % allowed for
    # deflections and the rocker angle, within the 2.5 % allowed for filtered forces; a 1 % copy passes all
    a = synthetic.dynamic(1.0, model="galerkin")
    for scale, failing in ((1.02, {"w under cabin", "w at 25 m", "w at 75 m", "rocker angle"}), (1.01, set())):
        pair = common_dynamic(a, synthetic.dynamic(scale, model="galerkin"), with_rocker=True)
        checks = metrics.dynamic_checks(
            "convergence", pair, ("default", "finest"), synthetic.SPAN, tolerance=tolerances.CONVERGED_TOLERANCE
        )
        assert {c.name for c in checks if not c.passed} == failing
        for c in checks:
            assert c.difference == pytest.approx((scale - 1) / scale, abs=1e-9)
    assert tolerances.CONVERGED_TOLERANCE["deflection"] == tolerances.DYNAMIC_REL / 2
    assert tolerances.CONVERGED_TOLERANCE["filtered force"] == tolerances.FILTERED_FORCE_REL / 2


def _with_vehicle(r, scale: float = 1.0, keys=("cabin_swing_angle", "cabin_bearing_deflection")):
    """The run with the carriage's swing angle and bearing deflection (ropeway_spec.results.CARRIAGE_SIGNALS)."""
    signals = {"cabin_swing_angle": 0.05 * np.sin(3.0 * r.t), "cabin_bearing_deflection": 0.04 + 0.01 * np.cos(r.t)}
    return dataclasses.replace(r, extra={k: scale * signals[k] for k in keys})


def test_the_carriage_swing_and_bearing_are_checked_and_both_runs_must_carry_them():
    a = _with_vehicle(synthetic.dynamic(1.0, model="galerkin"))
    b = _with_vehicle(synthetic.dynamic(1.0, model="mbs"), scale=1.04)
    checks = {c.name: c for c in metrics.dynamic_checks("dynamic", common_dynamic(a, b, True), ("g", "m"), 100.0)}
    assert checks["cabin swing angle"].difference == pytest.approx(0.04 / 1.04, rel=1e-6)
    assert not checks["cabin swing angle"].passed and not checks["bearing deflection"].passed
    with pytest.raises(GridMismatch, match="signals"):
        common_dynamic(a, _with_vehicle(synthetic.dynamic(1.0), keys=("cabin_swing_angle",)), True)
