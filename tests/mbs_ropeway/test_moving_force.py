"""The moving constant force on a bare string with a counterweight anchor."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario

G = 9.81


@pytest.fixture(scope="module")
def run():
    # The built-in bare-string: 3924 N entering at x = 0 at 20 m/s, 5 s, the
    # counterweight keeps the tension constant as the exact solution assumes.
    return simulate(load_scenario("bare-string"))


def _dynamic_part(run, x, w):
    """Deflection minus the static self-weight sag at the same points."""
    return w - np.interp(x, run.static.x, run.static.w)


def test_probes_follow_the_modal_series(run):
    # Against the undamped modal series at 25, 50, 75 m over the whole crossing, each probe on its own
    # (max difference over its larger peak, section 4's check) at tolerances.MOVING_FORCE_REL = 0.5 %
    # (the issue's target). The rest is EI = 100 N m^2, the C1 elements' smoothing of the kink under the
    # load and the integrator's numerical damping of the highest modes.
    from validation import metrics, tolerances

    checks = metrics.modal_series_checks("exact", load_scenario("bare-string"), run)
    print([f"{c.name}: {c.difference:.3%}" for c in checks])
    assert len(checks) == 3
    assert all(c.tolerance == tolerances.MOVING_FORCE_REL and c.passed for c in checks), [
        (c.name, c.difference) for c in checks
    ]


def test_deflection_under_the_load_before_the_first_reflection(run):
    # w(vt, t) = -P v t / (S (1 + v/c)) until the reflected front returns at 2L/(c + v) = 1.02 s; section
    # 4's check, at tolerances.MOVING_FORCE_REL = 0.5 % of its peak (the report measured 0.46 %).
    from validation import metrics, tolerances

    c = metrics.under_load_check("exact", load_scenario("bare-string"), run)
    print(f"{c.name}: {c.difference:.3%}")
    assert c.tolerance == tolerances.MOVING_FORCE_REL and c.passed, c.difference


def test_cabin_moves_at_speed_and_weighs_m_g(run):
    # The drive holds dx/dt = v exactly; the "force" model's carriage (1 g)
    # adds its inertia to m g: 0.1 % (3.9 N) covers its start jolt of
    # ~500 m/s^2 (0.5 N measured).
    s = load_scenario("bare-string")
    np.testing.assert_allclose(run.cabin_x, s.cabin.speed * run.t, atol=1e-6)
    assert np.all(np.abs(run.cabin_force[:-1] - s.cabin.mass * G) < 1e-3 * s.cabin.mass * G)
    np.testing.assert_allclose(run.cabin_y, run.rope_w_at_cabin)


def test_cabin_leaves_at_the_right_anchor():
    # Level 1 from 80 m at 20 m/s: on the rope until t = 1 s, then the
    # contract's after-values (x = L, no force, the sprung mass at rest
    # m g / k below the anchor line) while the rope rings on.
    s = load_scenario("level1", ["cabin.position=80", "simulation.duration=1.5"])
    run = simulate(s)
    on, off = run.t <= 1.0 + 1e-9, run.t > 1.0 + 1e-9
    np.testing.assert_allclose(run.cabin_x[on], 80.0 + 20.0 * run.t[on], atol=1e-6)
    assert np.all(run.cabin_x[off] == 100.0) and np.all(run.cabin_force[off] == 0.0)
    assert np.all(run.rope_w_at_cabin[off] == 0.0)
    np.testing.assert_allclose(run.cabin_y[off], -s.cabin.mass * G / s.cabin.suspension_stiffness)
    assert len(run.solver["segments"]) == 2
    assert np.ptp(run.probe_w[off, 2]) > 1e-3  # the rope still moves after the cabin left
