"""A "mass" cabin at the rope's ends: it leaves 5 cm before the right one (mbs_ropeway.dynamics.MASS_LEAVE_MARGIN),
and its first steps from the left anchor get up to 50 Newton iterations (mbs_ropeway.integrators).

Its carriage carries the cabin's mass onto a rope piece whose stiffness grows without bound at the anchor:
battery4's mass variant at 0.5 ms failed Newton on the step after the carriage left 8 mm before the end
(`ropeway validate battery4`, the modelling section), and from 90 m the same failed in 4 of 6 starts within
the last centimetre; with the margin 12 of 12 ran.
"""

import numpy as np
import pytest

from mbs_ropeway import integrators
from mbs_ropeway.dynamics import MASS_LEAVE_MARGIN, _leave_step_time, simulate
from ropeway_spec.scenario import load_scenario


def test_a_mass_cabin_leaves_the_margin_before_a_force_cabin():
    s = load_scenario("battery4")
    h, v = s.mbs.step, s.cabins[0].speed
    force = _leave_step_time(s, s.rope.span)
    mass = _leave_step_time(s.with_values(**{"cabin.load": "mass"}), s.rope.span)
    assert force - mass == pytest.approx(MASS_LEAVE_MARGIN / v, abs=h + 1e-12)
    assert s.cabins[0].position + v * mass <= s.rope.span - MASS_LEAVE_MARGIN + 1e-9


@pytest.mark.parametrize("position", [90.0005, 90.0027])
def test_a_mass_cabin_runs_onto_the_anchor_end(position):
    # both starts failed before the margin ("convergence failed after 25 iterations" on the step after leaving)
    s = load_scenario("battery4", ["cabin.load=mass", f"cabin.position={position}", "simulation.duration=0.5"])
    r = simulate(s)
    assert r.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(r.sheave_forces))


def test_a_mass_cabin_starts_from_the_left_anchor_at_a_strict_newton():
    # battery4's mass variant at Newton 1e-5 failed its first step: 1.5e-5 after Exudyn's default 25 iterations
    s = load_scenario("battery4", ["cabin.load=mass", "simulation.duration=0.05"])
    assert s.cabins[0].position == 0.0 and s.mbs.newton_rtol == 1e-5
    r = simulate(s)
    assert r.t[-1] == pytest.approx(0.05) and np.all(np.isfinite(r.sheave_forces))


def test_the_iteration_cap_leaves_a_converging_run_bit_for_bit(monkeypatch):
    s = load_scenario("reference", ["simulation.duration=0.3"])
    capped = simulate(s)
    monkeypatch.setattr(integrators, "NEWTON_MAX_ITERATIONS", 25)
    default = simulate(s)
    assert np.array_equal(capped.sheave_forces, default.sheave_forces)
    assert np.array_equal(capped.rope_w_at_cabin, default.rope_w_at_cabin)
