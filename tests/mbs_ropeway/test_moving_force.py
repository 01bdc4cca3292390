"""The moving constant force on a bare string with a counterweight anchor."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate
from validation.exact import first_reflection_time, moving_force_modal, moving_force_under_load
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
    # Against the undamped modal series at 25, 50, 75 m over the whole
    # crossing; 1 % of the peak (0.46 m): measured 0.32 %, from EI = 100 N m^2,
    # the C1 elements' smoothing of the kink under the load and the
    # integrator's numerical damping of the highest modes.
    s = load_scenario("bare-string")
    exact = moving_force_modal(run.probe_x, run.t, s.rope.span, s.rope.tension, s.rope.mass_per_length,
                               s.cabin.mass * G, s.cabin.speed)
    error = _dynamic_part(run, run.probe_x, run.probe_w) - exact
    assert np.max(np.abs(error)) < 1e-2 * np.max(np.abs(exact))


def test_deflection_under_the_load_before_the_first_reflection(run):
    # w(vt, t) = -P v t / (S (1 + v/c)) until the reflected front returns at
    # 2L/(c + v) = 1.02 s; 1 % of its value at that time (measured 0.5 %).
    s = load_scenario("bare-string")
    t_end = first_reflection_time(s.rope.span, s.rope.tension, s.rope.mass_per_length, s.cabin.speed)
    early = (run.t > 0.05) & (run.t < t_end)
    under = run.rope_w_at_cabin - np.interp(run.cabin_x, run.static.x, run.static.w)
    exact = moving_force_under_load(run.t, s.rope.tension, s.rope.mass_per_length, s.cabin.mass * G, s.cabin.speed)
    assert np.max(np.abs(under[early] - exact[early])) < 1e-2 * np.max(np.abs(exact[early]))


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
